# The DEM engine. No gRPC, no protobuf: the edges convert.
add_library(chute_core
  validation_error.cc
  contact_params.cc
  particles.cc
  neighbor_list.cc
  pair_forces.cc
  simulation.cc
  chute_builder.cc
  profiles.cc
  chute_run.cc
  results_file.cc
)
target_include_directories(chute_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(chute_core PRIVATE ${CHUTE_WARNINGS})
target_link_libraries(chute_core PUBLIC OpenMP::OpenMP_CXX PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(chute_core PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(chute_core PRIVATE ${HDF5_C_DEFINITIONS}
  CHUTE_VERSION="${PROJECT_VERSION}")
