# chute_bench: stepping cost of the benchmark chute (see bench/README.md).
add_executable(chute_bench chute_bench.cc bench_state.cc machine_ceiling.cc)
target_link_libraries(chute_bench PRIVATE chute_core)
target_compile_options(chute_bench PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chute_bench PRIVATE
  CHUTE_VERSION="${PROJECT_VERSION}"
  CHUTE_BENCH_DEFAULT_DATA="${PROJECT_SOURCE_DIR}/bench/chute36k.data.gz")
