#include "core/lammps_dump.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "core/units.h"

namespace chute {

LammpsDumpWriter::LammpsDumpWriter(const std::string& path, bool append) : path_(path) {
  file_ = std::fopen(path.c_str(), append ? "ab" : "wb");
  if (!file_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
}

LammpsDumpWriter::~LammpsDumpWriter() {
  if (file_) std::fclose(file_);
}

void LammpsDumpWriter::write(std::int64_t step, const Box& box, const Particles& particles,
                             int flowing_type, int frozen_type) {
  const Particles& p = particles;
  const std::size_t n = p.size();
  double zlo = -units::kRadius, zhi = units::kRadius;
  if (n > 0) {
    const auto [lo, hi] = std::minmax_element(
        p.x.begin(), p.x.end(), [](const Vec3& a, const Vec3& b) { return a.z < b.z; });
    zlo = lo->z - units::kRadius;
    zhi = hi->z + units::kRadius;
  }
  std::FILE* f = file_;
  bool ok = std::fprintf(f,
                         "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\n"
                         "ITEM: BOX BOUNDS pp pp ff\n0 %.17g\n0 %.17g\n%.17g %.17g\n"
                         "ITEM: ATOMS id type x y z vx vy vz wx wy wz\n",
                         static_cast<long long>(step), n, box.lx, box.ly, zlo, zhi) > 0;
  for (std::size_t i = 0; ok && i < n; ++i) {
    const Vec3 &x = p.x[i], &v = p.v[i], &w = p.omega[i];
    ok = std::fprintf(f, "%lld %d %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                      static_cast<long long>(p.id[i]), p.frozen[i] ? frozen_type : flowing_type,
                      x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z) > 0;
  }
  if (!ok || std::fflush(f) != 0)
    throw std::runtime_error(path_ + ": write error: " + std::strerror(errno));
  ++snapshots_;
}

}  // namespace chute
