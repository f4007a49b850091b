// The one way chute writes a small text file that readers must see whole or
// not at all (a spec, a cursor, an address file): write PATH.tmp, then
// rename it over PATH. HDF5 files have their own (core/hdf5_file.h).
#pragma once

#include <filesystem>
#include <string_view>

namespace chute::job {

// Throws std::runtime_error naming the file and the system's reason; the
// temporary file is removed on failure and PATH is left as it was.
void write_file_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace chute::job
