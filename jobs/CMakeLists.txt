# A job's room, shared by `chute run` and chuted (its workers and
# `chuted --run-job`): the job directory's layout, the one atomic writer of
# small files, the spec's JSON and its conversion to the core's RunConfig,
# sweeps, extension, cost and memory estimates, and running a job in its
# directory. Includes core/ and the generated protobuf types, never server/
# or client/ (tests/check_includes.sh).
add_library(chute_jobs STATIC
  atomic_file.cc
  extend_spec.cc
  job_cost.cc
  job_memory.cc
  job_spec_json.cc
  sweep_grid.cc
  spec_convert.cc
  run_in_dir.cc
)
target_include_directories(chute_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chute_jobs PUBLIC chute_core chute_proto)
target_compile_options(chute_jobs PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chute_jobs PRIVATE CHUTE_VERSION="${PROJECT_VERSION}")
