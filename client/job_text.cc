#include "client/job_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "client/progress_bar.h"
#include "client/terminal_text.h"

namespace chute::cli {

namespace {

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

}  // namespace

ProgressFigures figures_of(const v1::JobProgress& p) {
  ProgressFigures f;
  f.phase = printable(p.phase(), 40);
  f.step = p.step();
  f.total_steps = p.total_steps();
  f.time_tau = p.time_tau();
  f.steps_per_second = p.steps_per_second();
  f.eta_seconds = p.eta_seconds();
  f.steady = p.steady();
  return f;
}

std::string progress_text(const v1::JobProgress& p, bool with_eta) { return progress_text(figures_of(p), with_eta); }

std::string omega_text(const v1::OmegaEstimate& o) {
  if (o.h_d() <= 0.0) return "Omega(h/2): not yet";
  if (!o.fit_ok())
    return "Omega(h/2): no fit (kappa and beta not separable yet), h = " + fmt("%.1f", o.h_d()) + " d";
  std::string s = "Omega(h/2) = " + fmt("%.3g", o.omega_mid());
  if (o.omega_mid_block_err() > 0) s += " +- " + fmt("%.2g", o.omega_mid_block_err()) + " (stretches)";
  s += " (kappa " + fmt("%.4g", o.kappa());
  if (o.kappa_err() > 0) s += " +- " + fmt("%.2g", o.kappa_err());
  s += ", beta " + fmt("%.4g", o.beta());
  if (o.beta_err() > 0) s += " +- " + fmt("%.2g", o.beta_err());
  s += ", h = " + fmt("%.1f", o.h_d()) + " d" + (o.final() ? ", final)" : ", live)");
  return s;
}

std::string lifetimes_text(const v1::LifetimeHistogram& h) {
  if (h.count() == 0) return "<tau_c*>: no completed contacts yet";
  return "<tau_c*> = " + fmt("%.3g", h.mean_tau_star()) + "  tau_l* = " + fmt("%.3g", h.tau_l_star()) +
         "  n_c = " + fmt("%.2f", h.n_c()) + "  (" + std::to_string(h.count()) + " contacts)";
}

std::string histogram_plot(const v1::LifetimeHistogram& h, int rows, int width) {
  const int bins = h.density_size();
  if (bins == 0 || h.edges_size() != bins + 1 || rows <= 0) return "";
  // Merge neighbouring bins into at most `rows` rows (bin-width weighted),
  // and draw log10 of the density over four decades below the peak, so that
  // the tail shows.
  const int per_row = (bins + rows - 1) / rows;
  std::vector<double> value;
  std::vector<std::pair<double, double>> range;
  for (int i = 0; i < bins; i += per_row) {
    const int end = std::min(bins, i + per_row);
    double mass = 0;
    for (int j = i; j < end; ++j) mass += h.density(j) * (h.edges(j + 1) - h.edges(j));
    value.push_back(mass / (h.edges(end) - h.edges(i)));
    range.emplace_back(h.edges(i), h.edges(end));
  }
  const double top = *std::max_element(value.begin(), value.end());
  if (!(top > 0)) return "";
  constexpr double kDecades = 4.0;
  std::string out = "P(tau_c*), log scale over 4 decades:\n";
  for (std::size_t r = 0; r < value.size(); ++r) {
    const double level = value[r] > 0 ? 1.0 + std::log10(value[r] / top) / kDecades : 0.0;
    const int n = static_cast<int>(std::lround(width * std::clamp(level, 0.0, 1.0)));
    char label[64];
    std::snprintf(label, sizeof label, "%8.3g-%-8.3g ", range[r].first, range[r].second);
    out += label + std::string(static_cast<std::size_t>(n), '#') + fmt(" %.3g", value[r]) + "\n";
  }
  return out;
}

std::string job_name_text(const v1::Job& job) {
  return job.name().empty() ? "(unnamed)" : printable(job.name(), kMaxNameEcho);
}

std::string queue_text(const v1::Job& job) {
  if (job.state() != v1::Job::QUEUED || job.queue_position() <= 0) return "";
  std::string s = "#" + std::to_string(job.queue_position());
  if (job.eta_seconds() > 0) s += " in ~" + format_duration(job.eta_seconds());
  return s;
}

std::string time_text(std::int64_t unix_ms) {
  if (unix_ms <= 0) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M", &tm);
  return b;
}

double run_seconds(const v1::Job& job, std::int64_t now_ms) {
  if (job.start_time_unix_ms() <= 0) return -1;
  const std::int64_t end = job.end_time_unix_ms() > 0 ? job.end_time_unix_ms() : now_ms;
  return std::max<double>(0.0, static_cast<double>(end - job.start_time_unix_ms()) / 1e3);
}

std::string job_line(const v1::Job& job, std::int64_t now_ms) {
  std::string progress = "-";
  if (job.live().has_progress() && job.state() == v1::Job::RUNNING) {
    const auto& p = job.live().progress();
    progress = printable(p.phase(), 12) + " " +
               fmt("%.0f%%", p.total_steps() ? 100.0 * static_cast<double>(p.step()) / static_cast<double>(p.total_steps()) : 0.0);
  } else if (job.state() == v1::Job::QUEUED) {
    const std::string q = queue_text(job);
    if (!q.empty()) progress = q;
  }
  const double ran = run_seconds(job, now_ms);
  const std::string duration = ran < 0 ? "-" : format_duration(ran);
  char b[160];
  std::snprintf(b, sizeof b, "%-12s %-10s %-16s %-16s %-9s ", printable(job.id(), 40).c_str(),
                v1::Job::State_Name(job.state()).c_str(), progress.c_str(), time_text(job.create_time_unix_ms()).c_str(),
                duration.c_str());
  std::string line = b + job_name_text(job);
  if (!job.owner().empty()) line += "  (owner " + printable(job.owner(), 64) + ")";
  if (waits_outside_queue(job.state(), job.queue_position()) && !job.reason().empty())
    line += "  (" + printable(job.reason(), 80) + ")";
  return line;
}

std::string job_line_header() {
  char b[160];
  std::snprintf(b, sizeof b, "%-12s %-10s %-16s %-16s %-9s %s", "ID", "STATE", "PROGRESS/QUEUE", "SUBMITTED",
                "DURATION", "NAME");
  return b;
}

std::string job_details(const v1::Job& job, std::int64_t now_ms) {
  std::string s = "job " + printable(job.id(), 40) + "  " + job_name_text(job) + "\n";
  s += "state: " + v1::Job::State_Name(job.state()) +
       (job.reason().empty() ? "" : " (" + printable(job.reason(), kMaxReasonEcho) + ")") + "\n";
  if (!job.owner().empty()) s += "owner: " + printable(job.owner(), 64) + "\n";
  if (job.priority() != 0) s += "priority: " + std::to_string(job.priority()) + "\n";
  if (job.state() == v1::Job::QUEUED && job.queue_position() > 0) {
    s += "queue: position " + std::to_string(job.queue_position());
    s += job.eta_seconds() > 0 ? ", starts in about " + format_duration(job.eta_seconds()) : ", start time not known yet";
    s += "\n";
  }
  s += "submitted: " + time_text(job.create_time_unix_ms());
  if (job.start_time_unix_ms() > 0) s += "  started: " + time_text(job.start_time_unix_ms());
  if (job.end_time_unix_ms() > 0) s += "  ended: " + time_text(job.end_time_unix_ms());
  if (const double ran = run_seconds(job, now_ms); ran >= 0)
    s += std::string(job.end_time_unix_ms() > 0 ? "  ran " : "  running for ") + format_duration(ran);
  s += "\n";
  if (job.removed_time_unix_ms() > 0) s += "files: removed after the retention time\n";
  // A finished job has nothing left to wait for: its last report's ETA is stale.
  if (job.live().has_progress())
    s += "progress: " + progress_text(job.live().progress(), job.state() == v1::Job::RUNNING) + "\n";
  if (job.live().has_omega()) s += omega_text(job.live().omega()) + "\n";
  if (job.live().has_histogram()) s += lifetimes_text(job.live().histogram()) + "\n";
  return s;
}

std::string server_status_text(const v1::ServerStatus& st) {
  std::string s = "chuted " + printable(st.version(), 40) + ": " + std::to_string(st.workers()) +
                  (st.workers() == 1 ? " worker, " : " workers, ") + std::to_string(st.running()) + " running, " +
                  std::to_string(st.queued()) + " queued";
  if (st.owners_size() > 0) {
    s += " (";
    for (int i = 0; i < st.owners_size(); ++i) {
      const auto& o = st.owners(i);
      if (i > 0) s += "; ";
      if (i == 8) {
        s += "and " + std::to_string(st.owners_size() - 8) + " more";
        break;
      }
      s += printable(o.owner(), 64) + " " + std::to_string(o.running()) + " running " + std::to_string(o.queued()) +
           " queued";
    }
    s += ")";
  }
  return s;
}

}  // namespace chute::cli
