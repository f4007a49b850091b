#include "core/sampling_drift.h"

#include <cmath>
#include <cstddef>

namespace chute {

double relative_drift(const std::vector<double>& t, const std::vector<double>& y, double t_from) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::size_t first = 0;
  while (first < t.size() && t[first] < t_from) ++first;
  const std::size_t n = t.size() - first;
  if (n < 3 || y.size() != t.size()) return nan;
  // Centred sums (two passes): the times are large next to their spread.
  double t_mean = 0.0, y_mean = 0.0;
  for (std::size_t i = first; i < t.size(); ++i) {
    t_mean += t[i];
    y_mean += y[i];
  }
  t_mean /= static_cast<double>(n);
  y_mean /= static_cast<double>(n);
  double stt = 0.0, sty = 0.0;
  for (std::size_t i = first; i < t.size(); ++i) {
    stt += (t[i] - t_mean) * (t[i] - t_mean);
    sty += (t[i] - t_mean) * (y[i] - y_mean);
  }
  if (!(stt > 0.0) || y_mean == 0.0) return nan;
  return sty / stt * (t.back() - t[first]) / y_mean;
}

SamplingDrift sampling_drift(const std::vector<double>& t, const std::vector<double>& ke,
                             const std::vector<double>& vx_mean, double t_from) {
  SamplingDrift d;
  for (double ti : t) d.samples += ti >= t_from ? 1 : 0;
  d.ke_change = relative_drift(t, ke, t_from);
  d.vx_mean_change = relative_drift(t, vx_mean, t_from);
  return d;
}

}  // namespace chute
