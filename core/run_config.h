// What a chute run computes: the pile, the numerics, the schedule of the
// two phases, what is measured and what is written. Filled from a job spec
// by the front ends (jobs/spec_convert.cc); validate() states every
// range once, naming the job-spec field. How a run is driven (stop flag,
// checkpoint and output paths) is RunControl's, in core/chute_run.h.
#pragma once

#include <string>

#include "core/chute_builder.h"
#include "core/contact_params.h"

namespace chute {

// One flat struct, its settings grouped below, rather than nested structs:
// the spec converter, the cost estimate and the tests set them by name.
struct RunConfig {
  // The pile.
  ChuteGeometry geometry;
  // Start from this LAMMPS data file instead of building the chute; the
  // geometry must then describe it (box and flowing count).
  std::string initial_state_path;
  int frozen_type = 2;  // atom type of the base in that file
  ContactParams contact;
  double angle_deg = 23.0;

  // Numerics.
  double dt = 0.0;    // tau; 0 = automatic, ContactParams::default_dt()
  double skin = 0.1;  // Verlet-list skin, d
  int threads = 1;

  // The schedule: equilibrate, then sample.
  double equilibrate_time = 0.0;  // tau; with equilibrate_until_steady, the cap
  double sample_time = 1.0;       // tau
  // Stop equilibrating once the kinetic energy is steady (the means of the
  // last steady_windows windows within steady_tolerance of each other), or
  // at equilibrate_time.
  bool equilibrate_until_steady = false;
  double steady_window = 5.0;      // tau per kinetic-energy window
  double steady_tolerance = 0.01;  // relative
  int steady_windows = 4;          // consecutive windows that must agree (SteadyStateDetector)

  // Measurement.
  double timeseries_interval = 0.1;  // tau between time-series samples
  double profile_interval = 0.05;    // tau between profile samples
  double slab_thickness = 1.0;       // d
  // The bulk, as fractions of the pile height h: lifetimes and the fit.
  double bulk_lo = 0.2, bulk_hi = 0.8;
  double lifetime_bin_width = 0.05;   // linear bins of tau_c*
  double lifetime_linear_max = 100.0; // beyond: logarithmic bins only
  double tau_l_threshold = 1e-3;      // density below which the tail counts as ended
  int rheology_stretches = 4;         // of the sampling, refitted for Omega's error

  // Output.
  // Simulated time between checkpoints (when the run has a checkpoint
  // path); 0: only when the run is stopped.
  double checkpoint_interval = 0.0;   // tau
  double dump_interval = 0.0;         // tau between trajectory snapshots; 0: none
  bool write_final_data = false;      // the final state as a LAMMPS data file

  // Throws ValidationError naming the job-spec field.
  void validate() const;
  double effective_dt() const { return dt > 0.0 ? dt : contact.default_dt(); }
};

}  // namespace chute
