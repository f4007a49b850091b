// The core's plain progress and results as the service's messages.
#pragma once

#include "chute/v1/chute_service.pb.h"
#include "core/chute_run.h"

namespace chute::server {

v1::JobProgress to_proto(const Progress& p);
// From the live statistics of the sampling so far.
v1::OmegaEstimate live_omega(const Progress& p);
v1::LifetimeHistogram live_histogram(const Progress& p);
// From a finished run: with the fit errors, and with the bins of P(tau_c*)
// (the logarithmic bins from the first to the last non-empty one).
v1::OmegaEstimate final_omega(const RunResults& r);
v1::LifetimeHistogram final_histogram(const RunResults& r);

}  // namespace chute::server
