#include "jobs/spec_convert.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

#include "core/lammps_data.h"
#include "core/validation_error.h"
#include "jobs/spec_error.h"

namespace chute::job {

namespace {

using chute::v1::JobSpec;

void require_present(bool present, const char* field) {
  if (!present) throw MissingFieldError(field);
}

// protobuf JSON accepts "NaN" and "Infinity" for doubles; no field of the
// spec means anything by them.
double finite(const char* field, double value) {
  require_finite(field, value);
  return value;
}

void check_required(const JobSpec& spec) {
  // A LAMMPS initial state says how many spheres there are.
  if (!spec.geometry().has_initial_state_lammps_data())
    require_present(spec.geometry().has_flowing_particles(), "geometry.flowing_particles");
  require_present(spec.contact().has_kn_mg_per_d(), "contact.kn_mg_per_d");
  require_present(spec.contact().damping_case() != JobSpec::Contact::DAMPING_NOT_SET,
                  "contact.restitution or contact.gamma_n_per_tau");
  require_present(spec.has_angle_deg(), "angle_deg");
  require_present(spec.run().has_sample_tau(), "run.sample_tau");
}

void convert_geometry(const JobSpec::Geometry& g, RunConfig& config) {
  ChuteGeometry& out = config.geometry;
  if (g.has_base_length_d()) out.base_length = finite("geometry.base_length_d", g.base_length_d());
  if (g.has_base_width_d()) out.base_width = finite("geometry.base_width_d", g.base_width_d());
  out.flowing_particles = g.flowing_particles();
  if (g.has_seed()) out.seed = g.seed();
  if (!g.has_initial_state_lammps_data()) return;

  // The file decides the geometry; what the spec says of it must agree.
  config.initial_state_path = g.initial_state_lammps_data();
  if (g.has_lammps_frozen_type()) {
    if (g.lammps_frozen_type() < 1)
      throw ValidationError("geometry.lammps_frozen_type", std::to_string(g.lammps_frozen_type()),
                            "[1, number of atom types]");
    config.frozen_type = g.lammps_frozen_type();
  }
  // Only a regular file: a device such as /dev/zero never ends and a FIFO
  // blocks, and the daemon reads this path while it answers a submit.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config.initial_state_path, ec))
    throw ValidationError("geometry.initial_state_lammps_data", config.initial_state_path,
                          "a regular file holding a LAMMPS data file");
  LammpsData data;
  try {
    data = read_lammps_data(config.initial_state_path, config.frozen_type);
  } catch (const std::exception& e) {
    throw ValidationError("geometry.initial_state_lammps_data", config.initial_state_path,
                          std::string("a readable LAMMPS data file (") + e.what() + ")");
  }
  const auto flowing = static_cast<std::int64_t>(data.particles.flowing_count());
  auto agree = [&](bool given, double spec_value, double file_value, const char* field) {
    if (given && spec_value != file_value)
      throw ValidationError(field, format_number(spec_value),
                            format_number(file_value) + " (as in " + config.initial_state_path + ")");
  };
  agree(g.has_base_length_d(), out.base_length, data.box.lx, "geometry.base_length_d");
  agree(g.has_base_width_d(), out.base_width, data.box.ly, "geometry.base_width_d");
  agree(g.has_flowing_particles(), static_cast<double>(out.flowing_particles),
        static_cast<double>(flowing), "geometry.flowing_particles");
  out.base_length = data.box.lx;
  out.base_width = data.box.ly;
  out.flowing_particles = flowing;
}

// A proto enum against the core's, one table for both directions. The
// proto's 0 (unset) means the first row; a number no row has (JSON may
// carry any) is rejected, naming the allowed values by their proto names.
template <class Proto, class Core, std::size_t N>
struct EnumMap {
  const char* field;
  std::array<std::pair<Proto, Core>, N> rows;

  Core to_core(Proto value) const {
    if (static_cast<int>(value) == 0) return rows.front().second;
    for (const auto& [p, c] : rows)
      if (p == value) return c;
    std::string allowed;
    for (std::size_t k = 0; k < N; ++k)
      allowed += (k == 0 ? "" : k + 1 == N ? " or " : ", ") +
                 google::protobuf::GetEnumDescriptor<Proto>()->FindValueByNumber(rows[k].first)->name();
    throw ValidationError(field, std::to_string(static_cast<int>(value)), allowed);
  }
  Proto to_proto(Core value) const {
    for (const auto& [p, c] : rows)
      if (c == value) return p;
    return rows.front().first;
  }
};

constexpr EnumMap<JobSpec::Contact::Model, ContactModel, 2> kModels{
    "contact.model", {{{JobSpec::Contact::HOOKE, ContactModel::kHooke}, {JobSpec::Contact::HERTZ, ContactModel::kHertz}}}};
// PROJECT first: it is what SPRING_FRAME_UNSPECIFIED means (docs/model.md).
constexpr EnumMap<JobSpec::Contact::SpringFrame, SpringFrame, 2> kSpringFrames{
    "contact.spring_frame",
    {{{JobSpec::Contact::PROJECT, SpringFrame::kProject}, {JobSpec::Contact::ROTATE, SpringFrame::kRotate}}}};

void convert_contact(const JobSpec::Contact& c, ContactParams& out) {
  out.model = kModels.to_core(c.model());
  out.spring_frame = kSpringFrames.to_core(c.spring_frame());
  // A kn <= 0 gives a gamma_n of no meaning, which validate() never sees:
  // it refuses the kn first.
  out.kn = finite("contact.kn_mg_per_d", c.kn_mg_per_d());
  if (c.has_restitution())
    out.gamma_n = ContactParams::gamma_n_for_restitution(out.kn, c.restitution());
  else
    out.gamma_n = finite("contact.gamma_n_per_tau", c.gamma_n_per_tau());
  if (c.has_kt_over_kn()) out.kt_over_kn = finite("contact.kt_over_kn", c.kt_over_kn());
  if (c.has_gamma_t_per_tau()) out.gamma_t = finite("contact.gamma_t_per_tau", c.gamma_t_per_tau());
  if (c.has_friction()) out.mu = finite("contact.friction", c.friction());
}

void convert_run(const JobSpec::Run& r, RunConfig& out) {
  if (r.has_dt_tau()) out.dt = finite("run.dt_tau", r.dt_tau());
  if (r.has_equilibrate_tau()) out.equilibrate_time = finite("run.equilibrate_tau", r.equilibrate_tau());
  out.sample_time = finite("run.sample_tau", r.sample_tau());
  if (r.has_threads()) out.threads = r.threads();
  if (r.has_skin_d()) out.skin = finite("run.skin_d", r.skin_d());
  if (r.has_equilibrate_until_steady()) out.equilibrate_until_steady = r.equilibrate_until_steady();
  if (r.has_steady_window_tau()) out.steady_window = finite("run.steady_window_tau", r.steady_window_tau());
  if (r.has_steady_tolerance()) out.steady_tolerance = finite("run.steady_tolerance", r.steady_tolerance());
  if (r.has_steady_windows()) out.steady_windows = r.steady_windows();
  if (r.has_checkpoint_interval_tau())
    out.checkpoint_interval = finite("run.checkpoint_interval_tau", r.checkpoint_interval_tau());
}

void convert_output(const JobSpec::Output& o, RunConfig& out) {
  if (o.has_timeseries_interval_tau())
    out.timeseries_interval = finite("output.timeseries_interval_tau", o.timeseries_interval_tau());
  if (o.has_profile_interval_tau())
    out.profile_interval = finite("output.profile_interval_tau", o.profile_interval_tau());
  if (o.has_slab_thickness_d())
    out.slab_thickness = finite("output.slab_thickness_d", o.slab_thickness_d());
  if (o.has_bulk_lo_fraction()) out.bulk_lo = finite("output.bulk_lo_fraction", o.bulk_lo_fraction());
  if (o.has_bulk_hi_fraction()) out.bulk_hi = finite("output.bulk_hi_fraction", o.bulk_hi_fraction());
  if (o.has_lifetime_bin_width())
    out.lifetime_bin_width = finite("output.lifetime_bin_width", o.lifetime_bin_width());
  if (o.has_lifetime_linear_max())
    out.lifetime_linear_max = finite("output.lifetime_linear_max", o.lifetime_linear_max());
  if (o.has_dump_interval_tau()) out.dump_interval = finite("output.dump_interval_tau", o.dump_interval_tau());
  if (o.has_write_final_lammps_data()) out.write_final_data = o.write_final_lammps_data();
  if (o.has_tau_l_density_threshold())
    out.tau_l_threshold = finite("output.tau_l_density_threshold", o.tau_l_density_threshold());
  if (o.has_rheology_stretches()) out.rheology_stretches = o.rheology_stretches();
}

}  // namespace

RunConfig to_run_config(const JobSpec& spec) {
  check_required(spec);
  RunConfig config;  // its defaults are the spec's (README.md's table)
  convert_geometry(spec.geometry(), config);
  convert_contact(spec.contact(), config.contact);
  config.angle_deg = spec.angle_deg();  // [0, 90) is checked by validate()
  convert_run(spec.run(), config);
  convert_output(spec.output(), config);
  config.validate();
  return config;
}

JobSpec initial_state_in(JobSpec spec, const std::filesystem::path& dir) {
  if (auto& g = *spec.mutable_geometry();
      g.has_initial_state_lammps_data() && std::filesystem::path(g.initial_state_lammps_data()).is_relative())
    g.set_initial_state_lammps_data((dir / g.initial_state_lammps_data()).string());
  return spec;
}

JobSpec filled_spec(const JobSpec& spec) { return fill_job(spec).spec; }

FilledJob fill_job(const JobSpec& spec) {
  FilledJob filled{spec, to_run_config(spec)};
  const RunConfig& c = filled.config;
  JobSpec& out = filled.spec;

  JobSpec::Geometry& g = *out.mutable_geometry();
  g.set_base_length_d(c.geometry.base_length);
  g.set_base_width_d(c.geometry.base_width);
  g.set_flowing_particles(static_cast<std::int32_t>(c.geometry.flowing_particles));
  g.set_seed(static_cast<std::uint32_t>(c.geometry.seed));
  if (!c.initial_state_path.empty()) g.set_lammps_frozen_type(c.frozen_type);

  // The damping stays as the user gave it (restitution or gamma_n), so that
  // the stored spec converts to the same gamma_n; `derived` has both.
  JobSpec::Contact& k = *out.mutable_contact();
  k.set_model(kModels.to_proto(c.contact.model));
  k.set_kn_mg_per_d(c.contact.kn);
  k.set_kt_over_kn(c.contact.kt_over_kn);
  k.set_gamma_t_per_tau(c.contact.gamma_t);
  k.set_friction(c.contact.mu);
  k.set_spring_frame(kSpringFrames.to_proto(c.contact.spring_frame));

  out.set_angle_deg(c.angle_deg);

  // dt_tau keeps 0 = automatic; the step actually used is derived.dt_tau.
  JobSpec::Run& r = *out.mutable_run();
  r.set_dt_tau(c.dt);
  r.set_equilibrate_tau(c.equilibrate_time);
  r.set_sample_tau(c.sample_time);
  r.set_threads(c.threads);
  r.set_skin_d(c.skin);
  r.set_equilibrate_until_steady(c.equilibrate_until_steady);
  r.set_steady_window_tau(c.steady_window);
  r.set_steady_tolerance(c.steady_tolerance);
  r.set_steady_windows(c.steady_windows);
  r.set_checkpoint_interval_tau(c.checkpoint_interval);

  JobSpec::Output& o = *out.mutable_output();
  o.set_timeseries_interval_tau(c.timeseries_interval);
  o.set_profile_interval_tau(c.profile_interval);
  o.set_slab_thickness_d(c.slab_thickness);
  o.set_bulk_lo_fraction(c.bulk_lo);
  o.set_bulk_hi_fraction(c.bulk_hi);
  o.set_lifetime_bin_width(c.lifetime_bin_width);
  o.set_lifetime_linear_max(c.lifetime_linear_max);
  o.set_tau_l_density_threshold(c.tau_l_threshold);
  o.set_dump_interval_tau(c.dump_interval);
  o.set_write_final_lammps_data(c.write_final_data);
  o.set_rheology_stretches(c.rheology_stretches);

  JobSpec::Derived& d = *out.mutable_derived();
  d.set_t_col_tau(c.contact.collision_time());
  d.set_dt_tau(c.effective_dt());
  d.set_gamma_n_per_tau(c.contact.gamma_n);
  d.set_restitution(c.contact.restitution());
  d.set_kt_mg_per_d(c.contact.kt());
  d.set_chute_version(CHUTE_VERSION);
  return filled;
}

}  // namespace chute::job
