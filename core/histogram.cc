#include "core/histogram.h"

#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>

namespace chute {

Histogram Histogram::linear(double lo, double hi, int bins) {
  Histogram h;
  h.lo_ = lo;
  h.hi_ = hi;
  h.scale_ = bins / (hi - lo);
  auto edges = std::make_shared<std::vector<double>>();
  for (int k = 0; k <= bins; ++k) edges->push_back(lo + (hi - lo) * k / bins);
  h.edges_ = std::move(edges);
  h.counts_.assign(static_cast<std::size_t>(bins), 0.0);
  return h;
}

Histogram Histogram::logarithmic(double lo, double hi, int bins_per_decade) {
  Histogram h;
  h.log_ = true;
  h.lo_ = std::log10(lo);
  h.hi_ = std::log10(hi);
  h.scale_ = bins_per_decade;
  const int bins = static_cast<int>(std::lround((h.hi_ - h.lo_) * bins_per_decade));
  auto edges = std::make_shared<std::vector<double>>();
  for (int k = 0; k <= bins; ++k) edges->push_back(std::pow(10.0, h.lo_ + static_cast<double>(k) / bins_per_decade));
  h.edges_ = std::move(edges);
  h.counts_.assign(static_cast<std::size_t>(bins), 0.0);
  return h;
}

void Histogram::add(double x, double weight) {
  const double u = log_ ? (x > 0.0 ? std::log10(x) : -INFINITY) : x;
  if (u < lo_) {
    under_ += weight;
    return;
  }
  const auto k = static_cast<std::size_t>((u - lo_) * scale_);
  if (k >= counts_.size()) {
    over_ += weight;
    return;
  }
  counts_[k] += weight;
}

void Histogram::merge(const Histogram& other) {
  if (other.counts_.size() != counts_.size()) throw std::invalid_argument("Histogram::merge: bins differ");
  for (std::size_t k = 0; k < counts_.size(); ++k) counts_[k] += other.counts_[k];
  under_ += other.under_;
  over_ += other.over_;
}

double Histogram::total() const {
  return std::accumulate(counts_.begin(), counts_.end(), 0.0) + under_ + over_;
}

std::vector<double> Histogram::density() const {
  const double n = total();
  std::vector<double> d(counts_.size(), 0.0);
  if (n <= 0.0) return d;
  for (std::size_t k = 0; k < counts_.size(); ++k) d[k] = counts_[k] / (n * ((*edges_)[k + 1] - (*edges_)[k]));
  return d;
}

double Histogram::last_edge_above(double threshold) const {
  const std::vector<double> d = density();
  for (std::size_t k = d.size(); k-- > 0;)
    if (d[k] >= threshold) return (*edges_)[k + 1];
  return 0.0;
}

std::vector<double> Histogram::raw() const {
  std::vector<double> r = counts_;
  r.push_back(under_);
  r.push_back(over_);
  return r;
}

void Histogram::set_raw(const std::vector<double>& raw) {
  if (raw.size() != counts_.size() + 2) throw std::invalid_argument("Histogram::set_raw: size mismatch");
  counts_.assign(raw.begin(), raw.end() - 2);
  under_ = raw[raw.size() - 2];
  over_ = raw.back();
}

}  // namespace chute
