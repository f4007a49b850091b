// Who is calling: the one place where chuted turns a call's
// `authorization: Bearer <token>` metadata into a user, and decides
// whether that user may act on a job. With --insecure-no-auth every caller
// is the one local user (the daemon's own user name), with the admin role.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/options.h"
#include "server/token_file.h"

namespace grpc {
class ServerContext;
}

namespace chute::server {

struct Caller {
  std::string user;
  bool admin = false;
};

class Authenticator {
 public:
  // Reads --token-file (throws TokenFileError naming the line), or, with
  // --insecure-no-auth, lets everybody in. Throws std::runtime_error when
  // neither is given.
  explicit Authenticator(const Options& options);

  bool enabled() const { return !insecure_; }

  // Throws UnauthenticatedError: no or a malformed authorization header, or
  // a token the file does not hold.
  Caller authenticate(const grpc::ServerContext& context) const;
  // The same from the header's value (nullopt: no header).
  Caller authenticate_header(std::optional<std::string_view> authorization) const;

  // Whether the token file has a line for `user` (as last read). With
  // --insecure-no-auth there is no list of users: every name is known (an
  // owner is then only a label for the fair share).
  bool knows_user(const std::string& user) const;

  // Re-reads the token file (SIGHUP). A malformed file leaves the table as
  // it was and returns false (and logs why); a token no longer in the file
  // is refused from the next call on.
  bool reload();

 private:
  std::shared_ptr<const std::vector<TokenEntry>> table() const;

  bool insecure_ = false;
  std::string token_file_;
  std::string local_user_;
  mutable std::mutex mutex_;
  std::shared_ptr<const std::vector<TokenEntry>> table_;
};

// Throws NotFoundError unless `caller` owns the thing or is an admin:
// another user's job (or sweep) is answered exactly as one that does not
// exist, so that a user cannot tell which ids exist. `what` names it ("job
// j1a2b3"); the message is not_found_message(what).
void require_access(const Caller& caller, const std::string& owner, const std::string& what);
// "no job j1a2b3": the one message for a missing and a hidden `what`.
std::string not_found_message(const std::string& what);

// The owner a submitted job gets: the caller, or, when an admin asks, the
// requested one. A user naming someone else gets PermissionError (so
// nobody can submit in another's name and spend their share).
std::string owner_for_submit(const Caller& caller, const std::string& requested);

// The owner filter a listing uses: a user sees only their own jobs (asking
// for another user's is PermissionError); an admin sees everybody's, or
// those of `requested`.
std::string owner_for_list(const Caller& caller, const std::string& requested);

}  // namespace chute::server
