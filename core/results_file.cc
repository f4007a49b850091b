#include "core/results_file.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace chute {

namespace {

// HDF5 prints its error stack to stderr unless told not to, and the core
// never prints: for as long as one of these lives, errors are only recorded,
// and fail() turns the record into the exception's message.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// The innermost entry of HDF5's error stack says what actually went wrong
// ("unable to open file: name = ..., errno = 13, ..."); the outer ones only
// repeat the call chain.
std::string hdf5_error_detail() {
  std::string detail;
  auto first_with_text = [](unsigned, const H5E_error2_t* err, void* out) -> herr_t {
    auto& text = *static_cast<std::string*>(out);
    if (text.empty() && err->desc && *err->desc) text = err->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, first_with_text, &detail);
  return detail.empty() ? "unknown HDF5 error" : detail;
}

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error(what + ": " + hdf5_error_detail());
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

void check(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)), closer_(other.closer_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  hid_t get() const { return id_; }
  // For the file: closing is where HDF5 flushes, so its failure must be seen.
  void close(const std::string& what) {
    const herr_t status = closer_(id_);
    id_ = -1;
    check(status, what);
  }

 private:
  hid_t id_;
  Closer closer_;
};

Handle string_type() {
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  check(H5Tset_size(type.get(), H5T_VARIABLE), "string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "string type");
  return type;
}

void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const std::string what = std::string("attribute ") + name;
  Handle space(check(H5Screate(H5S_SCALAR), what), H5Sclose);
  Handle attr(check(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), what),
              H5Aclose);
  check(H5Awrite(attr.get(), memory_type, value), what);
}

void write_attribute(hid_t object, const char* name, double value) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}
void write_attribute(hid_t object, const char* name, std::int64_t value) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}
void write_attribute(hid_t object, const char* name, int value) {
  write_attribute(object, name, H5T_STD_I32LE, H5T_NATIVE_INT, &value);
}
void write_attribute(hid_t object, const char* name, const std::string& value) {
  const Handle type = string_type();
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), type.get(), &text);
}

void write_dataset(hid_t group, const char* name, const std::vector<double>& values,
                   const char* units) {
  const std::string what = std::string("dataset ") + name;
  const hsize_t dims[1] = {values.size()};
  Handle space(check(H5Screate_simple(1, dims, nullptr), what), H5Sclose);
  Handle set(check(H5Dcreate2(group, name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                              H5P_DEFAULT),
                   what),
             H5Dclose);
  // HDF5 refuses a null buffer even for zero elements.
  if (!values.empty())
    check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), what);
  write_attribute(set.get(), "units", std::string(units));
}

Handle create_group(hid_t file, const char* name) {
  return Handle(check(H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("group ") + name),
                H5Gclose);
}

void write_contents(const std::string& file_path, const RunResults& r, const std::string& spec_json) {
  Handle file(check(H5Fcreate(file_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create"),
              H5Fclose);
  const hid_t root = file.get();
  write_attribute(root, "chute_version", std::string(CHUTE_VERSION));
  write_attribute(root, "spec_json", spec_json);
  write_attribute(root, "t_col", r.t_col);
  write_attribute(root, "dt", r.dt);
  write_attribute(root, "gamma_n", r.gamma_n);
  write_attribute(root, "steps_equilibrate", r.steps_equilibrate);
  write_attribute(root, "steps_sample", r.steps_sample);
  write_attribute(root, "interrupted", r.interrupted ? 1 : 0);
  write_attribute(root, "base_particles", r.base_particles);
  write_attribute(root, "wall_seconds", r.wall_seconds);
  write_attribute(root, "particle_steps_per_second", r.particle_steps_per_second);
  {
    const Handle ts = create_group(root, "timeseries");
    write_dataset(ts.get(), "t", r.timeseries.t, "tau");
    write_dataset(ts.get(), "ke_per_particle", r.timeseries.ke_per_particle, "m g d");
    write_dataset(ts.get(), "vx_mean", r.timeseries.vx_mean, "sqrt(g d)");
    write_dataset(ts.get(), "n_c", r.timeseries.n_c, "contacts per flowing sphere");
  }
  {
    const Handle prof = create_group(root, "profiles");
    write_attribute(prof.get(), "slab_thickness", r.profiles.slab_thickness);
    write_attribute(prof.get(), "samples", r.profiles.samples);
    write_dataset(prof.get(), "z", r.profiles.z, "d");
    write_dataset(prof.get(), "phi", r.profiles.phi, "1");
    write_dataset(prof.get(), "vx", r.profiles.vx, "sqrt(g d)");
  }
  file.close("close");
}

// HDF5 closes without fsync; without it a crash soon after the rename could
// leave a complete name over incomplete data.
void sync_file(const std::string& file_path) {
  const int fd = ::open(file_path.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("fsync: " + std::string(std::strerror(err)));
  }
  ::close(fd);
}

template <typename T>
T read_attribute(hid_t object, const char* name, hid_t memory_type) {
  const std::string what = std::string("attribute ") + name;
  Handle attr(check(H5Aopen(object, name, H5P_DEFAULT), what), H5Aclose);
  T value{};
  check(H5Aread(attr.get(), memory_type, &value), what);
  return value;
}

std::string read_string_attribute(hid_t object, const char* name) {
  const std::string what = std::string("attribute ") + name;
  Handle attr(check(H5Aopen(object, name, H5P_DEFAULT), what), H5Aclose);
  const Handle type = string_type();
  char* text = nullptr;
  check(H5Aread(attr.get(), type.get(), &text), what);
  std::string value = text ? text : "";
  H5free_memory(text);
  return value;
}

std::vector<double> read_dataset(hid_t group, const char* name) {
  const std::string what = std::string("dataset ") + name;
  Handle set(check(H5Dopen2(group, name, H5P_DEFAULT), what), H5Dclose);
  Handle space(check(H5Dget_space(set.get()), what), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail(what);
  std::vector<double> values(static_cast<std::size_t>(n));
  if (!values.empty())
    check(H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), what);
  return values;
}

Handle open_file(const std::string& path) {
  return Handle(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
}

RunResults read_contents(const std::string& path) {
  const Handle file = open_file(path);
  const hid_t root = file.get();
  RunResults r;
  r.t_col = read_attribute<double>(root, "t_col", H5T_NATIVE_DOUBLE);
  r.dt = read_attribute<double>(root, "dt", H5T_NATIVE_DOUBLE);
  r.gamma_n = read_attribute<double>(root, "gamma_n", H5T_NATIVE_DOUBLE);
  r.steps_equilibrate = read_attribute<std::int64_t>(root, "steps_equilibrate", H5T_NATIVE_INT64);
  r.steps_sample = read_attribute<std::int64_t>(root, "steps_sample", H5T_NATIVE_INT64);
  r.interrupted = read_attribute<int>(root, "interrupted", H5T_NATIVE_INT) != 0;
  r.base_particles = read_attribute<std::int64_t>(root, "base_particles", H5T_NATIVE_INT64);
  r.wall_seconds = read_attribute<double>(root, "wall_seconds", H5T_NATIVE_DOUBLE);
  r.particle_steps_per_second =
      read_attribute<double>(root, "particle_steps_per_second", H5T_NATIVE_DOUBLE);
  {
    Handle ts(check(H5Gopen2(root, "timeseries", H5P_DEFAULT), "group timeseries"), H5Gclose);
    r.timeseries.t = read_dataset(ts.get(), "t");
    r.timeseries.ke_per_particle = read_dataset(ts.get(), "ke_per_particle");
    r.timeseries.vx_mean = read_dataset(ts.get(), "vx_mean");
    r.timeseries.n_c = read_dataset(ts.get(), "n_c");
  }
  {
    Handle prof(check(H5Gopen2(root, "profiles", H5P_DEFAULT), "group profiles"), H5Gclose);
    r.profiles.slab_thickness = read_attribute<double>(prof.get(), "slab_thickness", H5T_NATIVE_DOUBLE);
    r.profiles.samples = read_attribute<std::int64_t>(prof.get(), "samples", H5T_NATIVE_INT64);
    r.profiles.z = read_dataset(prof.get(), "z");
    r.profiles.phi = read_dataset(prof.get(), "phi");
    r.profiles.vx = read_dataset(prof.get(), "vx");
  }
  return r;
}

}  // namespace

void write_results_file(const std::string& path, const RunResults& results,
                        const std::string& spec_json) {
  const std::string tmp = path + ".tmp";
  try {
    const QuietHdf5Errors quiet;
    write_contents(tmp, results, spec_json);
    sync_file(tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw std::runtime_error("rename " + tmp + ": " + std::strerror(errno));
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write results file " + path + ": " + e.what());
  }
}

RunResults read_results_file(const std::string& path) {
  try {
    const QuietHdf5Errors quiet;
    return read_contents(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read results file " + path + ": " + e.what());
  }
}

std::string read_results_spec_json(const std::string& path) {
  try {
    const QuietHdf5Errors quiet;
    const Handle file = open_file(path);
    return read_string_attribute(file.get(), "spec_json");
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read results file " + path + ": " + e.what());
  }
}

}  // namespace chute
