#include "server/authenticator.h"

#include <pwd.h>
#include <unistd.h>

#include <grpcpp/server_context.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "server/service_errors.h"

namespace chute::server {

namespace {

std::string local_user_name() {
  if (const passwd* pw = getpwuid(geteuid()); pw && pw->pw_name && *pw->pw_name) return pw->pw_name;
  return "local";
}

constexpr std::string_view kBearer = "Bearer ";

}  // namespace

Authenticator::Authenticator(const Options& options)
    : insecure_(options.insecure_no_auth), token_file_(options.token_file), local_user_(local_user_name()) {
  if (insecure_) {
    spdlog::warn("*** --insecure-no-auth: NO AUTHENTICATION. Every caller is the local user '{}' with the admin "
                 "role and may see, cancel and fetch every job. Use this only on a single-user machine. ***",
                 local_user_);
    return;
  }
  if (token_file_.empty())
    throw std::runtime_error(
        "no --token-file: chuted needs one to know its users (see chuted --help), or --insecure-no-auth on a "
        "single-user machine");
  table_ = std::make_shared<const std::vector<TokenEntry>>(read_token_file(token_file_));
  spdlog::info("token file {}: {} token(s)", token_file_, table_->size());
}

std::shared_ptr<const std::vector<TokenEntry>> Authenticator::table() const {
  std::lock_guard lock(mutex_);
  return table_;
}

Caller Authenticator::authenticate(const grpc::ServerContext& context) const {
  if (insecure_) return {local_user_, true};
  const auto& md = context.client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) return authenticate_header(std::nullopt);
  return authenticate_header(std::string_view(it->second.data(), it->second.size()));
}

Caller Authenticator::authenticate_header(std::optional<std::string_view> authorization) const {
  if (insecure_) return {local_user_, true};
  if (!authorization)
    throw UnauthenticatedError("no token: the call carries no 'authorization: Bearer <token>' metadata");
  if (authorization->substr(0, kBearer.size()) != kBearer || authorization->size() == kBearer.size())
    throw UnauthenticatedError("the authorization metadata is not 'Bearer <token>'");
  const auto entry = find_token(*table(), authorization->substr(kBearer.size()));
  if (!entry) throw UnauthenticatedError("the token is not known to this chuted (mistyped, or revoked)");
  return {entry->user, entry->admin};
}

bool Authenticator::knows_user(const std::string& user) const {
  if (insecure_) return true;
  const auto t = table();
  return std::any_of(t->begin(), t->end(), [&](const TokenEntry& e) { return e.user == user; });
}

bool Authenticator::reload() {
  if (insecure_) {
    spdlog::info("SIGHUP: --insecure-no-auth, no token file to reload");
    return true;
  }
  try {
    auto fresh = std::make_shared<const std::vector<TokenEntry>>(read_token_file(token_file_));
    const auto n = fresh->size();
    {
      std::lock_guard lock(mutex_);
      table_ = std::move(fresh);
    }
    spdlog::info("token file {} reloaded: {} token(s)", token_file_, n);
    return true;
  } catch (const std::exception& e) {
    spdlog::error("token file not reloaded, the previous tokens stay in force: {}", e.what());
    return false;
  }
}

void require_access(const Caller& caller, const std::string& owner, const std::string& what) {
  if (caller.admin || caller.user == owner) return;
  // Word for word what a missing one gets, so that ids cannot be probed.
  throw NotFoundError(not_found_message(what));
}

std::string not_found_message(const std::string& what) { return "no " + what; }

std::string owner_for_submit(const Caller& caller, const std::string& requested) {
  if (requested.empty() || requested == caller.user) return caller.user;
  if (caller.admin) return requested;
  throw PermissionError("owner '" + requested + "' is not you ('" + caller.user +
                        "'): leave owner empty; only an admin may submit for another user");
}

std::string owner_for_list(const Caller& caller, const std::string& requested) {
  if (caller.admin) return requested;
  if (requested.empty() || requested == caller.user) return caller.user;
  throw PermissionError("'" + caller.user + "' may list only their own jobs, not those of '" + requested +
                        "' (an admin token lists everybody's)");
}

}  // namespace chute::server
