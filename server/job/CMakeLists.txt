# Job-spec handling shared by `chute run` and the daemon's workers: JSON in
# and out, validation, conversion to the core's RunConfig.
add_library(chute_job STATIC
  atomic_file.cc
  extend_spec.cc
  job_cost.cc
  job_memory.cc
  job_spec_json.cc
  sweep_grid.cc
  spec_convert.cc
)
target_include_directories(chute_job PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chute_job PUBLIC chute_core chute_proto)
target_compile_options(chute_job PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chute_job PRIVATE CHUTE_VERSION="${PROJECT_VERSION}")
