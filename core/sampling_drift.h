// How much the flow still drifted while it was sampled. The steady-state
// test compares the means of a few windows of the kinetic energy, so a
// flow that creeps by less than the tolerance over that span passes it and
// may still change by several times the tolerance over a long sampling
// (seen in the 37 d chutes: kinetic energy +3 to +13% over 100 tau).
// Averages over such a sampling mix flows; this says by how much.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace chute {

struct SamplingDrift {
  // Relative change over the sampling along the least-squares line through
  // the time series: slope * (t_last - t_first) / mean. NaN with fewer than
  // three samples or a zero mean.
  double ke_change = std::numeric_limits<double>::quiet_NaN();
  double vx_mean_change = std::numeric_limits<double>::quiet_NaN();
  std::int64_t samples = 0;  // time-series samples in the sampling
};

// The relative change of y over the points with t >= t_from (as above).
double relative_drift(const std::vector<double>& t, const std::vector<double>& y, double t_from);

SamplingDrift sampling_drift(const std::vector<double>& t, const std::vector<double>& ke,
                             const std::vector<double>& vx_mean, double t_from);

}  // namespace chute
