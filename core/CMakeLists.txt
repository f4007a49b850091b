# The DEM engine. No gRPC, no protobuf: the edges convert.
add_library(chute_core
  validation_error.cc
  contact_params.cc
  particles.cc
  neighbor_list.cc
  pair_forces.cc
  simulation.cc
  thread_team.cc
  chute_builder.cc
  profiles.cc
  histogram.cc
  lifetime_observer.cc
  rheology.cc
  steady_state.cc
  sampling_drift.cc
  chute_observers.cc
  run_config.cc
  chute_run.cc
  results_file.cc
  checkpoint.cc
  lammps_data.cc
  lammps_dump.cc
)
target_include_directories(chute_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(chute_core PRIVATE ${CHUTE_WARNINGS} -ffp-contract=off -fno-math-errno)
# The contact kernel vectorises only if FP operations may be evaluated
# speculatively (selects instead of branches); values are unchanged.
set_source_files_properties(pair_forces.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
find_package(Eigen3 REQUIRED NO_MODULE)
target_link_libraries(chute_core PUBLIC Threads::Threads PRIVATE ${HDF5_C_LIBRARIES} Eigen3::Eigen)
target_include_directories(chute_core PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(chute_core PRIVATE ${HDF5_C_DEFINITIONS}
  CHUTE_VERSION="${PROJECT_VERSION}")
# LAMMPS data files may be gzip-compressed; zlib reads them (and plain ones).
find_package(ZLIB REQUIRED)
target_link_libraries(chute_core PRIVATE ZLIB::ZLIB)
