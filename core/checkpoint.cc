#include "core/checkpoint.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/hdf5_file.h"

namespace chute {

namespace {

using namespace h5;

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& a : v) out.insert(out.end(), {a.x, a.y, a.z});
  return out;
}

std::vector<Vec3> unflatten(const std::vector<double>& d, std::size_t n, const char* what) {
  if (d.size() != 3 * n) throw std::runtime_error(std::string("dataset ") + what + " has the wrong size");
  std::vector<Vec3> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return out;
}

template <class T>
std::vector<double> as_doubles(const std::vector<T>& v) {
  return std::vector<double>(v.begin(), v.end());
}

template <std::size_t N>
std::vector<double> flatten_arrays(const std::vector<std::array<double, N>>& v) {
  std::vector<double> out;
  for (const auto& a : v) out.insert(out.end(), a.begin(), a.end());
  return out;
}

template <std::size_t N>
std::vector<std::array<double, N>> unflatten_arrays(const std::vector<double>& d) {
  std::vector<std::array<double, N>> out(d.size() / N);
  for (std::size_t k = 0; k < out.size(); ++k)
    for (std::size_t c = 0; c < N; ++c) out[k][c] = d[N * k + c];
  return out;
}

std::vector<double> concat(const std::vector<std::vector<double>>& rows) {
  std::vector<double> out;
  for (const auto& r : rows) out.insert(out.end(), r.begin(), r.end());
  return out;
}

std::vector<std::vector<double>> split(const std::vector<double>& d, std::size_t rows) {
  std::vector<std::vector<double>> out(rows);
  if (rows == 0) return out;
  const std::size_t width = d.size() / rows;
  for (std::size_t k = 0; k < rows; ++k)
    out[k].assign(d.begin() + static_cast<std::ptrdiff_t>(k * width),
                  d.begin() + static_cast<std::ptrdiff_t>((k + 1) * width));
  return out;
}

// A profile accumulator's sums, as datasets of group g.
void write_profile_sums(hid_t g, const ProfileAccumulator::Sums& s) {
  write_dataset(g, "volume", s.volume, "d^3");
  write_dataset(g, "count", s.count, "1");
  write_dataset(g, "contacts", s.contacts, "1");
  write_dataset(g, "v", flatten_arrays(s.v), "sqrt(g d)");
  write_dataset(g, "vv", flatten_arrays(s.vv), "g d");
  write_dataset(g, "virial", flatten_arrays(s.virial), "m g d");
}

ProfileAccumulator::Sums read_profile_sums(hid_t g) {
  ProfileAccumulator::Sums s;
  s.volume = read_dataset(g, "volume");
  s.count = read_dataset(g, "count");
  s.contacts = read_dataset(g, "contacts");
  s.v = unflatten_arrays<3>(read_dataset(g, "v"));
  s.vv = unflatten_arrays<3>(read_dataset(g, "vv"));
  s.virial = unflatten_arrays<9>(read_dataset(g, "virial"));
  return s;
}

double scalar(hid_t g, const char* name) { return read_attribute<double>(g, name, H5T_NATIVE_DOUBLE); }
std::int64_t integer(hid_t g, const char* name) {
  return read_attribute<std::int64_t>(g, name, H5T_NATIVE_INT64);
}

void write_contents(const std::string& file_path, const RunCheckpoint& c) {
  Handle file(check(H5Fcreate(file_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create"),
              H5Fclose);
  const hid_t root = file.get();
  write_attribute(root, "chute_version", std::string(CHUTE_VERSION));
  write_attribute(root, "spec_json", c.spec_json);
  write_attribute(root, "lx", c.box.lx);
  write_attribute(root, "ly", c.box.ly);
  write_attribute(root, "step", c.sim.step);
  write_attribute(root, "flowing_contacts", c.sim.contacts.flowing_contacts);
  write_attribute(root, "base_contacts", c.sim.contacts.base_contacts);
  write_attribute(root, "base_particles", c.base_particles);
  write_attribute(root, "sample_begin", c.sample_begin);
  {
    const Particles& p = c.sim.particles;
    const Handle g = create_group(root, "particles");
    write_attribute(g.get(), "count", static_cast<std::int64_t>(p.size()));
    write_matrix(g.get(), "x", flatten(p.x), p.size(), 3, "d");
    write_matrix(g.get(), "v", flatten(p.v), p.size(), 3, "sqrt(g d)");
    write_matrix(g.get(), "omega", flatten(p.omega), p.size(), 3, "1/tau");
    write_matrix(g.get(), "force", flatten(p.force), p.size(), 3, "m g");
    write_matrix(g.get(), "torque", flatten(p.torque), p.size(), 3, "m g d");
    write_dataset(g.get(), "frozen", as_doubles(p.frozen), "1");
    write_dataset(g.get(), "id", as_doubles(p.id), "1");
  }
  {
    const auto& oc = c.sim.open_contacts;
    std::vector<double> pairs, springs, birth;
    for (const auto& k : oc) {
      pairs.insert(pairs.end(), {static_cast<double>(k.i), static_cast<double>(k.j)});
      springs.insert(springs.end(), {k.history.spring.x, k.history.spring.y, k.history.spring.z});
      birth.insert(birth.end(), {static_cast<double>(k.history.birth_step), k.history.birth_z});
    }
    const Handle g = create_group(root, "contacts");
    write_matrix(g.get(), "pairs", pairs, oc.size(), 2, "particle indices i < j");
    write_matrix(g.get(), "spring", springs, oc.size(), 3, "d");
    write_matrix(g.get(), "birth", birth, oc.size(), 2, "step, midpoint z at birth (d)");
  }
  {
    const Handle g = create_group(root, "timeseries");
    write_dataset(g.get(), "t", c.timeseries.t, "tau");
    write_dataset(g.get(), "ke_per_particle", c.timeseries.ke_per_particle, "m g d");
    write_dataset(g.get(), "vx_mean", c.timeseries.vx_mean, "sqrt(g d)");
    write_dataset(g.get(), "n_c", c.timeseries.n_c, "1");
  }
  {
    const Handle g = create_group(root, "steady");
    write_attribute(g.get(), "in_window", c.steady.in_window);
    write_attribute(g.get(), "sum", c.steady.sum);
    write_dataset(g.get(), "recent_means", c.steady.recent, "m g d");
    write_attribute(g.get(), "steady_time", c.steady.steady_time);
    write_attribute(g.get(), "last_change", c.steady.last_change);
    write_attribute(g.get(), "steady", c.steady.steady ? 1 : 0);
  }
  {
    const ChuteObservers::State& o = c.observers;
    const Handle g = create_group(root, "observers");
    write_attribute(g.get(), "start_step", o.start_step);
    write_attribute(g.get(), "profile_samples", o.profile_samples);
    write_attribute(g.get(), "n_c_sum", o.n_c_sum);
    write_attribute(g.get(), "n_c_samples", o.n_c_samples);
    write_profile_sums(g.get(), o.profile_sums);
    write_attribute(g.get(), "blocks", static_cast<std::int64_t>(o.block_sums.size()));
    for (std::size_t b = 0; b < o.block_sums.size(); ++b) {
      const std::string name = "block" + std::to_string(b);
      const Handle bg = create_group(g.get(), name.c_str());
      write_attribute(bg.get(), "samples", o.block_samples[b]);
      write_profile_sums(bg.get(), o.block_sums[b]);
    }
    write_attribute(g.get(), "stretch_start", o.stretch_start);
    write_attribute(g.get(), "stretch_steps", o.stretch_steps);
    const auto& l = o.lifetimes;
    write_attribute(g.get(), "lifetime_start_step", l.start_step);
    write_attribute(g.get(), "lifetime_base_count", l.base_count);
    write_attribute(g.get(), "lifetime_base_sum", l.base_sum);
    write_attribute(g.get(), "lifetime_slabs", static_cast<std::int64_t>(l.linear_raw.size()));
    write_dataset(g.get(), "lifetime_linear_raw", concat(l.linear_raw), "counts");
    write_dataset(g.get(), "lifetime_log_raw", concat(l.log_raw), "counts");
    write_dataset(g.get(), "lifetime_sum", l.sum_tau_star, "t_col");
    write_dataset(g.get(), "lifetime_max", l.max_tau_star, "t_col");
  }
  file.close("close");
}

RunCheckpoint read_contents(const std::string& path) {
  const Handle file = open_file(path);
  const hid_t root = file.get();
  RunCheckpoint c;
  c.spec_json = read_string_attribute(root, "spec_json");
  c.box.lx = scalar(root, "lx");
  c.box.ly = scalar(root, "ly");
  c.sim.step = integer(root, "step");
  c.sim.contacts.flowing_contacts = integer(root, "flowing_contacts");
  c.sim.contacts.base_contacts = integer(root, "base_contacts");
  c.base_particles = integer(root, "base_particles");
  c.sample_begin = integer(root, "sample_begin");
  {
    const Handle g = open_group(root, "particles");
    const auto n = static_cast<std::size_t>(integer(g.get(), "count"));
    Particles& p = c.sim.particles;
    p.x = unflatten(read_dataset(g.get(), "x"), n, "x");
    p.v = unflatten(read_dataset(g.get(), "v"), n, "v");
    p.omega = unflatten(read_dataset(g.get(), "omega"), n, "omega");
    p.force = unflatten(read_dataset(g.get(), "force"), n, "force");
    p.torque = unflatten(read_dataset(g.get(), "torque"), n, "torque");
    const auto frozen = read_dataset(g.get(), "frozen");
    const auto id = read_dataset(g.get(), "id");
    if (frozen.size() != n || id.size() != n) throw std::runtime_error("particle arrays differ in size");
    p.frozen.assign(frozen.begin(), frozen.end());
    for (double v : id) p.id.push_back(static_cast<std::int64_t>(v));
  }
  {
    const Handle g = open_group(root, "contacts");
    const auto pairs = read_dataset(g.get(), "pairs");
    const auto springs = read_dataset(g.get(), "spring");
    const auto birth = read_dataset(g.get(), "birth");
    const std::size_t m = pairs.size() / 2;
    if (springs.size() != 3 * m || birth.size() != 2 * m) throw std::runtime_error("contact arrays differ in size");
    for (std::size_t k = 0; k < m; ++k) {
      Simulation::State::Contact oc;
      oc.i = static_cast<std::uint32_t>(pairs[2 * k]);
      oc.j = static_cast<std::uint32_t>(pairs[2 * k + 1]);
      oc.history.spring = {springs[3 * k], springs[3 * k + 1], springs[3 * k + 2]};
      oc.history.birth_step = static_cast<std::int64_t>(birth[2 * k]);
      oc.history.birth_z = birth[2 * k + 1];
      c.sim.open_contacts.push_back(oc);
    }
  }
  {
    const Handle g = open_group(root, "timeseries");
    c.timeseries.t = read_dataset(g.get(), "t");
    c.timeseries.ke_per_particle = read_dataset(g.get(), "ke_per_particle");
    c.timeseries.vx_mean = read_dataset(g.get(), "vx_mean");
    c.timeseries.n_c = read_dataset(g.get(), "n_c");
  }
  {
    const Handle g = open_group(root, "steady");
    c.steady.in_window = integer(g.get(), "in_window");
    c.steady.sum = scalar(g.get(), "sum");
    c.steady.steady_time = scalar(g.get(), "steady_time");
    c.steady.last_change = scalar(g.get(), "last_change");
    c.steady.steady = read_attribute<int>(g.get(), "steady", H5T_NATIVE_INT) != 0;
    if (H5Lexists(g.get(), "recent_means", H5P_DEFAULT) > 0) {
      c.steady.recent = read_dataset(g.get(), "recent_means");
    } else if (const double previous = scalar(g.get(), "previous_mean"); previous > 0.0) {
      // A checkpoint of a chute that kept only the last window's mean: the
      // span starts again from it.
      c.steady.recent = {previous};
    }
  }
  {
    const Handle g = open_group(root, "observers");
    ChuteObservers::State& o = c.observers;
    o.start_step = integer(g.get(), "start_step");
    o.profile_samples = integer(g.get(), "profile_samples");
    o.n_c_sum = scalar(g.get(), "n_c_sum");
    o.n_c_samples = integer(g.get(), "n_c_samples");
    o.profile_sums = read_profile_sums(g.get());
    // Checkpoints from before the sampling's stretches have none.
    const std::int64_t blocks =
        H5Aexists(g.get(), "blocks") > 0 ? integer(g.get(), "blocks") : 0;
    for (std::int64_t b = 0; b < blocks; ++b) {
      const std::string name = "block" + std::to_string(b);
      const Handle bg = open_group(g.get(), name.c_str());
      o.block_samples.push_back(integer(bg.get(), "samples"));
      o.block_sums.push_back(read_profile_sums(bg.get()));
    }
    // Checkpoints from before extended runs: stretches over the whole sampling.
    if (H5Aexists(g.get(), "stretch_start") > 0) {
      o.stretch_start = integer(g.get(), "stretch_start");
      o.stretch_steps = integer(g.get(), "stretch_steps");
    }
    auto& l = o.lifetimes;
    l.start_step = integer(g.get(), "lifetime_start_step");
    l.base_count = integer(g.get(), "lifetime_base_count");
    l.base_sum = scalar(g.get(), "lifetime_base_sum");
    const auto slabs = static_cast<std::size_t>(integer(g.get(), "lifetime_slabs"));
    l.linear_raw = split(read_dataset(g.get(), "lifetime_linear_raw"), slabs);
    l.log_raw = split(read_dataset(g.get(), "lifetime_log_raw"), slabs);
    l.sum_tau_star = read_dataset(g.get(), "lifetime_sum");
    l.max_tau_star = read_dataset(g.get(), "lifetime_max");
  }
  return c;
}

}  // namespace

void write_checkpoint(const std::string& path, const RunCheckpoint& checkpoint) {
  h5::write_atomically(path, "checkpoint", [&](const std::string& tmp) { write_contents(tmp, checkpoint); });
}

RunCheckpoint read_checkpoint(const std::string& path) {
  try {
    const QuietHdf5Errors quiet;
    return read_contents(path);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw CheckpointError("cannot read checkpoint " + path + ": " + e.what());
  }
}

}  // namespace chute
