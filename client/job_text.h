// Jobs and their live statistics as text for people.
#pragma once

#include <string>

#include "chute/v1/chute_service.pb.h"

namespace chute::cli {

// "j1a2b3c4d5e  RUNNING    sample 40%  tiny  (owner alice)"
std::string job_line(const v1::Job& job);
// Several lines: state and reason, progress, Omega(h/2), <tau_c*>, tau_l.
std::string job_details(const v1::Job& job);
// "sample 1200/5000 steps (24%)  t = 0.12 tau  8.1k steps/s  ETA 0:04"
std::string progress_text(const v1::JobProgress& p);
// "Omega(h/2) = 0.31 (kappa 1.2 +- 0.1, beta 3.4 +- 0.2, h = 12.0 d)"
std::string omega_text(const v1::OmegaEstimate& o);
// "<tau_c*> = 2.31  tau_l* = 41.2  n_c = 2.9  (1234 contacts)"
std::string lifetimes_text(const v1::LifetimeHistogram& h);
// P(tau_c*) as rows of '#' bars on a log scale (at most `rows` rows,
// merged bins), empty when the histogram has no bins.
std::string histogram_plot(const v1::LifetimeHistogram& h, int rows = 10, int width = 40);

}  // namespace chute::cli
