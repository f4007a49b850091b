#include "client/sweep_view.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "client/exit_status.h"
#include "client/progress_bar.h"
#include "client/stop_signal.h"
#include "client/terminal_text.h"
#include "proto/chute/v1/job_state.h"

namespace chute::cli {

namespace {

std::string pct(const v1::JobProgress& p) {
  if (p.total_steps() <= 0) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%3.0f%%", 100.0 * static_cast<double>(p.step()) / static_cast<double>(p.total_steps()));
  return b;
}

double eta_of(const v1::Job& j) {
  if (j.eta_seconds() > 0) return j.eta_seconds();
  if (j.state() == v1::Job::RUNNING) return j.live().progress().eta_seconds();
  return 0;
}

bool all_terminal(const v1::Sweep& s) {
  for (const auto& j : s.jobs())
    if (!is_terminal(j.state())) return false;
  return true;
}

}  // namespace

bool is_sweep_id(const std::string& id) { return id.rfind("sw-", 0) == 0; }

grpc::Status get_sweep(Remote& remote, const std::string& id, v1::Sweep& sweep) {
  v1::GetSweepRequest req;
  req.set_sweep_id(id);
  auto ctx = remote.context();
  return remote.stub().GetSweep(ctx.get(), req, &sweep);
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const unsigned char c : text) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      out += b;
    } else out += static_cast<char>(c);
  }
  return out + "\"";
}

std::string sweep_summary(const v1::Sweep& s) {
  const auto& c = s.counts();
  return std::to_string(s.jobs_size() > 0 ? s.jobs_size()
                                          : c.queued() + c.running() + c.succeeded() + c.failed() + c.cancelled()) +
         " jobs: " + std::to_string(c.succeeded()) + " done, " + std::to_string(c.running()) + " running, " +
         std::to_string(c.queued()) + " queued, " + std::to_string(c.failed()) + " failed, " +
         std::to_string(c.cancelled()) + " cancelled";
}

std::string sweep_grid_text(const v1::Sweep& s) {
  std::string text;
  if (s.axes_size() > 0) {
    for (const auto& a : s.axes()) {
      std::string values;
      for (const auto& v : a.values()) values += (values.empty() ? "" : ",") + v;
      text += (text.empty() ? "" : " x ") + a.field() + "=" + values;
    }
  } else {
    for (const auto& f : s.point_fields()) text += (text.empty() ? "" : ",") + f;
    // A listed sweep comes without its points.
    text = (s.points_size() > 0 ? std::to_string(s.points_size()) + " points of " : "points of ") + text;
  }
  return printable(text);
}

std::string sweep_job_line(const v1::Job& j) {
  std::string detail;
  if (j.state() == v1::Job::RUNNING) detail = j.live().progress().phase() + " " + pct(j.live().progress());
  else if (j.state() == v1::Job::QUEUED && j.queue_position() > 0) detail = "#" + std::to_string(j.queue_position()) + " in queue";
  else if (j.state() == v1::Job::FAILED) detail = printable(j.reason(), 60);
  const double eta = eta_of(j);
  const std::string eta_text = (!is_terminal(j.state()) && eta > 0) ? "ETA " + format_duration(eta) : "";
  char line[512];
  std::snprintf(line, sizeof line, "%-13s %-10s %-24s %-10s %s", printable(j.id(), 20).c_str(),
                state_text(j.state()).c_str(), detail.c_str(), eta_text.c_str(), printable(j.name(), 120).c_str());
  std::string out = line;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

int sweep_status(Remote& remote, const std::string& id) {
  v1::Sweep s;
  if (const auto st = get_sweep(remote, id, s); !st.ok()) return remote.fail(st, "status " + printable(id));
  if (remote.options().json) {
    std::printf("%s\n", to_json(s).c_str());
    return kExitOk;
  }
  std::printf("sweep %s  %s  (owner %s)\n", printable(s.id()).c_str(), printable(s.name()).c_str(),
              printable(s.owner()).c_str());
  std::printf("  %s\n", sweep_grid_text(s).c_str());
  for (const auto& j : s.jobs()) std::printf("  %s\n", sweep_job_line(j).c_str());
  std::printf("%s\n", sweep_summary(s).c_str());
  return kExitOk;
}

int sweep_watch(Remote& remote, const std::string& id, double poll_seconds) {
  const bool json = remote.options().json;
  std::FILE* out = json ? stdout : stderr;
  const bool terminal = !json && isatty(fileno(out));
  const auto& stop = install_stop_handlers();
  int drawn = 0;
  std::vector<std::string> last;  // each job's line as last printed (plain output)
  v1::Sweep s;
  for (;;) {
    const auto st = get_sweep(remote, id, s);
    if (!st.ok()) {
      if (st.error_code() == grpc::StatusCode::UNAVAILABLE || st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
        // The daemon restarting: keep watching.
        if (terminal) std::fprintf(out, "\r\x1b[Kreconnecting...");
        std::this_thread::sleep_for(std::chrono::duration<double>(poll_seconds));
        if (stop.load()) return kExitInterrupted;
        continue;
      }
      return remote.fail(st, "watch " + printable(id));
    }
    const bool done = all_terminal(s);
    if (json) {
      std::fprintf(out, "%s\n", to_json(s).c_str());
    } else if (terminal) {
      if (drawn > 0) std::fprintf(out, "\r\x1b[%dA", drawn);
      std::fprintf(out, "\r\x1b[Ksweep %s  %s\n", printable(s.id()).c_str(), printable(s.name()).c_str());
      for (const auto& j : s.jobs()) std::fprintf(out, "\x1b[K%s\n", sweep_job_line(j).c_str());
      std::fprintf(out, "\x1b[K%s\n", sweep_summary(s).c_str());
      drawn = s.jobs_size() + 2;
    } else {
      // Plain output: a job's line when it changes state, the summary then.
      last.resize(static_cast<std::size_t>(s.jobs_size()));
      bool changed = false;
      for (int k = 0; k < s.jobs_size(); ++k) {
        const auto& j = s.jobs(k);
        const std::string key = state_text(j.state());
        if (last[static_cast<std::size_t>(k)] != key) {
          last[static_cast<std::size_t>(k)] = key;
          std::fprintf(out, "%s\n", sweep_job_line(j).c_str());
          changed = true;
        }
      }
      if (changed) std::fprintf(out, "%s\n", sweep_summary(s).c_str());
    }
    std::fflush(out);
    if (done) break;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(poll_seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (stop.load()) return kExitInterrupted;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  return s.counts().succeeded() == s.jobs_size() ? kExitOk : kExitFailure;
}

int sweep_cancel(Remote& remote, const std::string& id) {
  v1::CancelSweepRequest req;
  req.set_sweep_id(id);
  v1::Sweep s;
  auto ctx = remote.context();
  if (const auto st = remote.stub().CancelSweep(ctx.get(), req, &s); !st.ok())
    return remote.fail(st, "cancel " + printable(id));
  if (remote.options().json) std::printf("%s\n", to_json(s).c_str());
  else std::printf("%s %s\n", printable(s.id()).c_str(), sweep_summary(s).c_str());
  return kExitOk;
}

int list_sweeps(Remote& remote, const std::string& owner) {
  v1::ListSweepsRequest req;
  req.set_owner(owner);
  v1::ListSweepsResponse resp;
  auto ctx = remote.context();
  if (const auto st = remote.stub().ListSweeps(ctx.get(), req, &resp); !st.ok()) return remote.fail(st, "ls --sweeps");
  for (const auto& s : resp.sweeps()) {
    if (remote.options().json) std::printf("%s\n", to_json(s).c_str());
    else
      std::printf("%-13s %-20s %s  (%s)\n", printable(s.id(), 20).c_str(), printable(s.name(), 60).c_str(),
                  sweep_summary(s).c_str(), sweep_grid_text(s).c_str());
  }
  return kExitOk;
}

}  // namespace chute::cli
