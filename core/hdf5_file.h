// Small RAII helpers over the HDF5 C API shared by the results and
// checkpoint files: identifiers closed on scope exit, errors turned into
// exceptions carrying HDF5's own innermost message (and never printed).
#pragma once

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace chute::h5 {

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
inline std::string hdf5_error_detail() {
  std::string detail;
  auto first_with_text = [](unsigned, const H5E_error2_t* err, void* out) -> herr_t {
    auto& text = *static_cast<std::string*>(out);
    if (text.empty() && err->desc && *err->desc) text = err->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, first_with_text, &detail);
  return detail.empty() ? "unknown HDF5 error" : detail;
}

[[noreturn]] inline void fail(const std::string& what) {
  throw std::runtime_error(what + ": " + hdf5_error_detail());
}

inline hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

inline void check(herr_t status, const std::string& what) {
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

inline Handle string_type() {
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  check(H5Tset_size(type.get(), H5T_VARIABLE), "string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "string type");
  return type;
}

inline void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const std::string what = std::string("attribute ") + name;
  Handle space(check(H5Screate(H5S_SCALAR), what), H5Sclose);
  Handle attr(check(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), what),
              H5Aclose);
  check(H5Awrite(attr.get(), memory_type, value), what);
}

inline void write_attribute(hid_t object, const char* name, double value) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}
inline void write_attribute(hid_t object, const char* name, std::int64_t value) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}
inline void write_attribute(hid_t object, const char* name, int value) {
  write_attribute(object, name, H5T_STD_I32LE, H5T_NATIVE_INT, &value);
}
inline void write_attribute(hid_t object, const char* name, const std::string& value) {
  const Handle type = string_type();
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), type.get(), &text);
}

// A float64 dataset of rank 1 or 2 (row-major values) with a `units` attribute.
inline void write_array(hid_t group, const char* name, const std::vector<double>& values,
                        int rank, const hsize_t* dims, const char* units) {
  const std::string what = std::string("dataset ") + name;
  Handle space(check(H5Screate_simple(rank, dims, nullptr), what), H5Sclose);
  Handle set(check(H5Dcreate2(group, name, H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                              H5P_DEFAULT),
                   what),
             H5Dclose);
  // HDF5 refuses a null buffer even for zero elements.
  if (!values.empty())
    check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), what);
  write_attribute(set.get(), "units", std::string(units));
}

inline void write_dataset(hid_t group, const char* name, const std::vector<double>& values,
                          const char* units) {
  const hsize_t dims[1] = {values.size()};
  write_array(group, name, values, 1, dims, units);
}

// A 2-D float64 dataset (rows x cols, row-major values).
inline void write_matrix(hid_t group, const char* name, const std::vector<double>& values,
                         std::size_t rows, std::size_t cols, const char* units) {
  const hsize_t dims[2] = {rows, cols};
  write_array(group, name, values, 2, dims, units);
}

inline Handle create_group(hid_t file, const char* name) {
  return Handle(check(H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("group ") + name),
                H5Gclose);
}

// HDF5 closes without fsync; without it a crash soon after the rename could
// leave a complete name over incomplete data.
inline void sync_file(const std::string& file_path) {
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

inline std::string read_string_attribute(hid_t object, const char* name) {
  const std::string what = std::string("attribute ") + name;
  Handle attr(check(H5Aopen(object, name, H5P_DEFAULT), what), H5Aclose);
  const Handle type = string_type();
  char* text = nullptr;
  check(H5Aread(attr.get(), type.get(), &text), what);
  std::string value = text ? text : "";
  H5free_memory(text);
  return value;
}

inline std::vector<double> read_dataset(hid_t group, const char* name) {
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

inline Handle open_file(const std::string& path) {
  return Handle(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
}

inline Handle open_group(hid_t parent, const char* name) {
  return Handle(check(H5Gopen2(parent, name, H5P_DEFAULT), std::string("group ") + name), H5Gclose);
}

// Writes a file whole or not at all: `write` fills `path + ".tmp"`, which
// is fsynced and renamed onto `path`; on any failure the temporary file is
// removed and std::runtime_error says "cannot write <what> <path>: cause".
template <class Write>
void write_atomically(const std::string& path, const char* what, Write write) {
  const std::string tmp = path + ".tmp";
  try {
    const QuietHdf5Errors quiet;
    write(tmp);
    sync_file(tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw std::runtime_error("rename " + tmp + ": " + std::strerror(errno));
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error(std::string("cannot write ") + what + " " + path + ": " + e.what());
  }
}

}  // namespace chute::h5
