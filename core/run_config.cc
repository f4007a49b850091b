#include "core/run_config.h"

#include "core/validation_error.h"

namespace chute {

void RunConfig::validate() const {
  geometry.validate();
  if (!initial_state_path.empty() && frozen_type < 1)
    throw ValidationError("geometry.lammps_frozen_type", std::to_string(frozen_type), "[1, inf)");
  contact.validate();
  require_in_range("angle_deg", angle_deg, 0.0, false, 90.0, true);
  require_non_negative("run.dt_tau", dt);
  if (dt > 0.0 && dt > 0.5 * contact.collision_time())
    throw ValidationError("run.dt_tau", format_number(dt),
                          "[0, " + format_number(0.5 * contact.collision_time()) +
                              "] (0 = automatic; at most t_col/2 to resolve a collision)");
  require_non_negative("run.equilibrate_tau", equilibrate_time);
  require_positive("run.sample_tau", sample_time);
  require_in_range("run.skin_d", skin, 0.0, true, 0.5, false);
  require_in_range("run.threads", threads, 1, 1024);
  require_positive("output.timeseries_interval_tau", timeseries_interval);
  require_positive("output.profile_interval_tau", profile_interval);
  require_in_range("output.slab_thickness_d", slab_thickness, 0.0, true, 100.0, false);
  require_positive("run.steady_window_tau", steady_window);
  require_non_negative("run.checkpoint_interval_tau", checkpoint_interval);
  require_non_negative("output.dump_interval_tau", dump_interval);
  require_in_range("run.steady_tolerance", steady_tolerance, 0.0, true, 1.0, false);
  require_in_range("run.steady_windows", steady_windows, 2, 64);
  require_in_range("output.bulk_lo_fraction", bulk_lo, 0.0, false, 1.0, true);
  require_in_range("output.bulk_hi_fraction", bulk_hi, bulk_lo, true, 1.0, false);  // > bulk_lo
  require_in_range("output.lifetime_bin_width", lifetime_bin_width, 0.0, true, 10.0, false);
  require_in_range("output.lifetime_linear_max", lifetime_linear_max, 10.0 * lifetime_bin_width,
                   false, 1e5, false);
  require_in_range("output.tau_l_density_threshold", tau_l_threshold, 0.0, true, 1.0, true);
  require_in_range("output.rheology_stretches", rheology_stretches, 2, 64);
}

}  // namespace chute
