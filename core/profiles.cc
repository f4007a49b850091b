#include "core/profiles.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/units.h"

namespace chute {

double sphere_slab_volume(double zc, double r, double z_lo, double z_hi) {
  const double a = std::max(z_lo - zc, -r);
  const double b = std::min(z_hi - zc, r);
  if (b <= a) return 0.0;
  // Integral of pi (r^2 - u^2) du over [a, b].
  auto primitive = [r](double u) { return r * r * u - u * u * u / 3.0; };
  return std::numbers::pi * (primitive(b) - primitive(a));
}

ProfileAccumulator::ProfileAccumulator(const Box& box, double slab_thickness, double z_origin)
    : box_(box), dz_(slab_thickness), z0_(z_origin) {}

std::size_t ProfileAccumulator::slab_of(double z) const {
  return static_cast<std::size_t>(std::max(0.0, std::floor((z - z0_) / dz_)));
}

void ProfileAccumulator::grow(std::size_t lo, std::size_t hi) {
  const std::size_t size = sums_.volume.size();
  if (size == 0 && partial_) first_ = lo;
  if (lo < first_) {
    // Downward: only a partial accumulator (first_ > 0) does this.
    const std::size_t more = first_ - lo;
    sums_.volume.insert(sums_.volume.begin(), more, 0.0);
    sums_.count.insert(sums_.count.begin(), more, 0.0);
    sums_.contacts.insert(sums_.contacts.begin(), more, 0.0);
    sums_.v.insert(sums_.v.begin(), more, {0.0, 0.0, 0.0});
    sums_.vv.insert(sums_.vv.begin(), more, {0.0, 0.0, 0.0});
    sums_.virial.insert(sums_.virial.begin(), more, {});
    first_ = lo;
  }
  const std::size_t slabs = hi - first_;
  if (slabs <= sums_.volume.size()) return;
  sums_.volume.resize(slabs, 0.0);
  sums_.count.resize(slabs, 0.0);
  sums_.contacts.resize(slabs, 0.0);
  sums_.v.resize(slabs, {0.0, 0.0, 0.0});
  sums_.vv.resize(slabs, {0.0, 0.0, 0.0});
  sums_.virial.resize(slabs, {});
}

// The branch vector from x_j to x_i crosses slabs; each gets the share of
// r_ij (x) F_ij in proportion to the part of the segment inside it, so the
// slab sums add up to the whole virial and a plane's traction is exact.
void ProfileAccumulator::add_contact_virial(double z_i, double z_j, const Vec3& r, const Vec3& f) {
  const double comps[3] = {r.x, r.y, r.z};
  const double forces[3] = {f.x, f.y, f.z};
  std::array<double, 9> rf;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) rf[static_cast<std::size_t>(3 * a + b)] = comps[a] * forces[b];
  const double lo = std::min(z_i, z_j), hi = std::max(z_i, z_j);
  if (hi - lo < 1e-12) {
    if (lo < z0_) return;
    const std::size_t k = slab_of(lo);
    grow(k, k + 1);
    for (std::size_t c = 0; c < 9; ++c) sums_.virial[k - first_][c] += rf[c];
    return;
  }
  const double lo_clip = std::max(lo, z0_);
  if (hi <= lo_clip) return;
  const std::size_t first = slab_of(lo_clip), last = slab_of(hi);
  grow(first, last + 1);
  for (std::size_t k = first; k <= last; ++k) {
    const double s_lo = z0_ + static_cast<double>(k) * dz_;
    const double share = (std::min(hi, s_lo + dz_) - std::max(lo_clip, s_lo)) / (hi - lo);
    if (share <= 0.0) continue;
    for (std::size_t c = 0; c < 9; ++c) sums_.virial[k - first_][c] += share * rf[c];
  }
}

void ProfileAccumulator::sample(const Particles& p,
                                const std::vector<PairForces::ContactForce>& contacts) {
  sample_particles(p);
  for (const auto& c : contacts) add_contact(p, c);
  end_sample();
}

void ProfileAccumulator::clear_sums() {
  // Emptied, capacity kept: the next grow() sets the first slab.
  sums_.volume.clear();
  sums_.count.clear();
  sums_.contacts.clear();
  sums_.v.clear();
  sums_.vv.clear();
  sums_.virial.clear();
  first_ = 0;
  partial_ = true;
}

void ProfileAccumulator::add_slabs(const ProfileAccumulator& part, std::size_t k_begin,
                                   std::size_t k_end) {
  const Sums& o = part.sums_;
  const std::size_t o0 = part.first_;
  k_begin = std::max(k_begin, o0);
  k_end = std::min({k_end, o0 + o.volume.size(), first_ + sums_.volume.size()});
  for (std::size_t k = k_begin; k < k_end; ++k) {
    const std::size_t a = k - first_, b = k - o0;
    sums_.volume[a] += o.volume[b];
    sums_.count[a] += o.count[b];
    sums_.contacts[a] += o.contacts[b];
    for (std::size_t c = 0; c < 3; ++c) {
      sums_.v[a][c] += o.v[b][c];
      sums_.vv[a][c] += o.vv[b][c];
    }
    for (std::size_t c = 0; c < 9; ++c) sums_.virial[a][c] += o.virial[b][c];
  }
}

void ProfileAccumulator::sample_particles(const Particles& p, std::size_t begin, std::size_t end) {
  constexpr double r = units::kRadius;
  for (std::size_t i = begin; i < end; ++i) {
    if (p.frozen[i]) continue;
    const double z = p.x[i].z;
    if (z + r <= z0_) continue;
    const std::size_t first = slab_of(z - r), last = slab_of(z + r);
    grow(first, last + 1);
    for (std::size_t k = first; k <= last; ++k) {
      const double lo = z0_ + static_cast<double>(k) * dz_;
      sums_.volume[k - first_] += sphere_slab_volume(z, r, lo, lo + dz_);
    }
    if (z < z0_) continue;
    const std::size_t k = slab_of(z) - first_;
    const Vec3& v = p.v[i];
    sums_.count[k] += 1.0;
    sums_.v[k][0] += v.x;
    sums_.v[k][1] += v.y;
    sums_.v[k][2] += v.z;
    sums_.vv[k][0] += v.x * v.x;
    sums_.vv[k][1] += v.y * v.y;
    sums_.vv[k][2] += v.z * v.z;
    const double vs[3] = {v.x, v.y, v.z};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) sums_.virial[k][static_cast<std::size_t>(3 * a + b)] += units::kMass * vs[a] * vs[b];
  }
}

void ProfileAccumulator::add_contact(const Particles& p, const PairForces::ContactForce& c) {
  for (const std::uint32_t s : {c.i, c.j}) {
    if (p.frozen[s] || p.x[s].z < z0_) continue;
    const std::size_t k = slab_of(p.x[s].z);
    grow(k, k + 1);
    sums_.contacts[k - first_] += 1.0;
  }
  // Split along the segment from x_j to x_i = x_j + r_ij.
  add_contact_virial(p.x[c.j].z + c.r_ij.z, p.x[c.j].z, c.r_ij, c.force_i);
}

DepthProfiles ProfileAccumulator::result(double angle_deg, double t_col) const {
  DepthProfiles out;
  out.slab_thickness = dz_;
  out.samples = samples_;
  const double slab_volume = box_.lx * box_.ly * dz_;
  const double per_sample = samples_ > 0 ? 1.0 / static_cast<double>(samples_) : 0.0;
  const std::size_t n = sums_.volume.size();
  out.stress_measured.assign(9 * n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double cnt = sums_.count[k];
    out.z.push_back(z0_ + (static_cast<double>(k) + 0.5) * dz_);
    out.phi.push_back(sums_.volume[k] * per_sample / slab_volume);
    double mean[3] = {0.0, 0.0, 0.0}, temp = 0.0;
    if (cnt > 0.0) {
      for (int a = 0; a < 3; ++a) {
        mean[a] = sums_.v[k][static_cast<std::size_t>(a)] / cnt;
        temp += sums_.vv[k][static_cast<std::size_t>(a)] / cnt - mean[a] * mean[a];
      }
    }
    out.vx.push_back(mean[0]);
    out.granular_temperature.push_back(std::max(0.0, temp / 3.0));
    out.n_c.push_back(cnt > 0.0 ? sums_.contacts[k] / cnt : 0.0);
    // Kinetic part about the slab's mean velocity: sum m v v - N m <v><v>.
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const std::size_t c = static_cast<std::size_t>(3 * a + b);
        const double w = sums_.virial[k][c] - units::kMass * cnt * mean[a] * mean[b];
        out.stress_measured[9 * k + c] = w * per_sample / slab_volume;
      }
  }
  // Keep the slabs from the lowest to the highest that held a sphere
  // centre: empty slabs have no velocity, and differences across them
  // would be meaningless.
  std::size_t first = 0, last = n;
  while (first < n && sums_.count[first] == 0.0) ++first;
  while (last > first && sums_.count[last - 1] == 0.0) --last;
  out.first_slab = first;
  auto trim = [&](std::vector<double>& v, std::size_t width) {
    v = std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(first * width),
                            v.begin() + static_cast<std::ptrdiff_t>(last * width));
  };
  for (auto* v : {&out.z, &out.phi, &out.vx, &out.granular_temperature, &out.n_c}) trim(*v, 1);
  trim(out.stress_measured, 9);
  finish_profiles(out, angle_deg, t_col);
  return out;
}

void finish_profiles(DepthProfiles& prof, double angle_deg, double t_col) {
  const std::size_t n = prof.z.size();
  const double dz = prof.slab_thickness;
  prof.shear_rate.assign(n, 0.0);
  prof.inv_shear_time_star.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < n ? k + 1 : k;
    if (b > a) prof.shear_rate[k] = (prof.vx[b] - prof.vx[a]) / (static_cast<double>(b - a) * dz);
    const double g = prof.shear_rate[k];
    prof.inv_shear_time_star[k] = g != 0.0 ? 1.0 / (std::abs(g) * t_col) : 0.0;
  }
  // Weight of the material above each slab centre: the slab's upper half
  // plus every slab above it.
  const double theta = angle_deg * std::numbers::pi / 180.0;
  prof.sigma_xz.assign(n, 0.0);
  prof.sigma_zz.assign(n, 0.0);
  double above = 0.0;
  for (std::size_t k = n; k-- > 0;) {
    const double column = (above + 0.5 * prof.phi[k] * dz) * units::kSolidDensity;
    prof.sigma_xz[k] = column * std::sin(theta);
    prof.sigma_zz[k] = column * std::cos(theta);
    above += prof.phi[k] * dz;
  }
  prof.tau_c_mean_star.resize(n, 0.0);
  prof.omega.resize(n, 0.0);
}

double pile_height(const DepthProfiles& prof) {
  const std::size_t n = prof.z.size();
  if (n == 0) return 0.0;
  // Top of the material: the highest slab with any appreciable filling.
  const double peak = *std::max_element(prof.phi.begin(), prof.phi.end());
  if (peak <= 0.0) return 0.0;
  std::size_t top = n - 1;
  while (top > 0 && prof.phi[top] < 0.01 * peak) --top;
  // Bulk value: mean over the middle of [0, top]; then where phi falls to
  // half of it, interpolated between slab centres, from the top down.
  const double z_top = prof.z[top];
  double sum = 0.0;
  int cnt = 0;
  for (std::size_t k = 0; k <= top; ++k)
    if (prof.z[k] >= 0.2 * z_top && prof.z[k] <= 0.8 * z_top) {
      sum += prof.phi[k];
      ++cnt;
    }
  const double half = 0.5 * (cnt > 0 ? sum / cnt : peak);
  for (std::size_t k = top; k > 0; --k) {
    if (prof.phi[k - 1] >= half && prof.phi[k] < half) {
      const double f = (prof.phi[k - 1] - half) / (prof.phi[k - 1] - prof.phi[k]);
      return prof.z[k - 1] + f * (prof.z[k] - prof.z[k - 1]);
    }
  }
  return prof.z[top];
}

}  // namespace chute
