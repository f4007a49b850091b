// Fixed-bin histograms with under/overflow, normalised to densities on
// request. Linear bins resolve the peak of P(tau_c*) near 1; logarithmic
// bins follow its tail over decades.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace chute {

class Histogram {
 public:
  static Histogram linear(double lo, double hi, int bins);
  static Histogram logarithmic(double lo, double hi, int bins_per_decade);

  void add(double x, double weight = 1.0);
  void merge(const Histogram& other);  // same edges

  const std::vector<double>& edges() const { return *edges_; }
  const std::vector<double>& counts() const { return counts_; }
  double underflow() const { return under_; }
  double overflow() const { return over_; }
  double total() const;  // including under- and overflow
  // count / (total * width): integrates to the fraction inside the range.
  std::vector<double> density() const;
  // Upper edge of the last bin whose density is at least `threshold`
  // (0 when none is).
  double last_edge_above(double threshold) const;

  // For checkpoints: counts, under- and overflow in one array.
  std::vector<double> raw() const;
  void set_raw(const std::vector<double>& raw);

 private:
  bool log_ = false;
  double lo_ = 0.0, hi_ = 1.0, scale_ = 1.0;  // bin = (x - lo) * scale, or log10 for log bins
  // Shared by copies (the lifetime observer keeps one histogram per slab,
  // all with the same edges).
  std::shared_ptr<const std::vector<double>> edges_ = std::make_shared<const std::vector<double>>();
  std::vector<double> counts_;
  double under_ = 0.0, over_ = 0.0;
};

}  // namespace chute
