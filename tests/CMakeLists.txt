find_package(GTest REQUIRED)
include(GoogleTest)

# chute_test(name [PROCESSORS n] source...) builds one GoogleTest binary and
# registers its tests with ctest. PROCESSORS tells ctest -j how many cores a
# test keeps busy (threaded tests), so that it does not oversubscribe them.
function(chute_test name)
  cmake_parse_arguments(ARG "" "PROCESSORS" "" ${ARGN})
  if(NOT ARG_PROCESSORS)
    set(ARG_PROCESSORS 1)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE chute_core GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${CHUTE_WARNINGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 600 PROCESSORS ${ARG_PROCESSORS})
endfunction()

chute_test(test_contact_params test_contact_params.cc)
chute_test(test_collisions test_collisions.cc)
chute_test(test_integration test_integration.cc)
chute_test(test_neighbor_list test_neighbor_list.cc)
chute_test(test_chute_builder test_chute_builder.cc)
chute_test(test_threads PROCESSORS 2 test_threads.cc)
chute_test(test_thread_team PROCESSORS 2 test_thread_team.cc)
chute_test(test_pair_forces PROCESSORS 2 test_pair_forces.cc)
chute_test(test_observers test_observers.cc)

# The user-facing half: spec conversion, results files, the `chute` CLI.
add_library(chute_test_support STATIC temp_dir.cc subprocess.cc)
target_include_directories(chute_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(chute_test_support PRIVATE ${CHUTE_WARNINGS})

chute_test(test_checkpoint PROCESSORS 2 test_checkpoint.cc)
# HDF5 directly too: a test edits a checkpoint into an older chute's layout.
target_link_libraries(test_checkpoint PRIVATE chute_test_support ${HDF5_C_LIBRARIES})
target_include_directories(test_checkpoint PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(test_checkpoint PRIVATE ${HDF5_C_DEFINITIONS})

chute_test(test_results_file test_results_file.cc)
target_link_libraries(test_results_file PRIVATE chute_test_support)

# What the CLI does to text a daemon sends before printing it.
chute_test(test_terminal_text test_terminal_text.cc ${PROJECT_SOURCE_DIR}/client/terminal_text.cc)
target_include_directories(test_terminal_text PRIVATE ${PROJECT_SOURCE_DIR})

chute_test(test_spec_convert test_spec_convert.cc)
target_link_libraries(test_spec_convert PRIVATE chute_job)

foreach(cli_test test_bad_specs test_chute_run_cli)
  chute_test(${cli_test} ${cli_test}.cc)
  target_link_libraries(${cli_test} PRIVATE chute_job chute_test_support)
  target_compile_definitions(${cli_test} PRIVATE CHUTE_BIN="$<TARGET_FILE:chute>")
  add_dependencies(${cli_test} chute)
endforeach()

# LAMMPS data files and dumps; reads the benchmark state in bench/.
chute_test(test_lammps_io test_lammps_io.cc)
target_link_libraries(test_lammps_io PRIVATE chute_test_support)
target_compile_definitions(test_lammps_io PRIVATE
  CHUTE_BENCH_DATA="${PROJECT_SOURCE_DIR}/bench/chute36k.data.gz")

# chuted end to end: each test starts the real daemon on a free loopback
# port with a temporary data directory.
find_package(gRPC CONFIG REQUIRED)
# The TLS tests make a throw-away CA with the openssl program.
find_program(OPENSSL_BIN openssl REQUIRED)
add_library(chute_chuted_harness STATIC chuted_harness.cc test_certs.cc)
target_link_libraries(chute_chuted_harness PUBLIC chute_test_support chute_grpc chute_digest PRIVATE GTest::gtest)
target_compile_definitions(chute_chuted_harness PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>"
  OPENSSL_BIN="${OPENSSL_BIN}")
foreach(service_test test_chuted test_chuted_recovery test_chute_remote_cli test_chute_auth_cli
        test_chuted_scheduling test_chuted_limits test_chuted_safety test_chuted_metrics
        test_chuted_crash test_chuted_fuzz test_chuted_watchers)
  chute_test(${service_test} PROCESSORS 2 ${service_test}.cc)
  target_link_libraries(${service_test} PRIVATE chute_chuted_harness chute_job chute_digest)
  target_compile_definitions(${service_test} PRIVATE CHUTE_BIN="$<TARGET_FILE:chute>")
  add_dependencies(${service_test} chute chuted)
endforeach()
# The recovery test reads the store a killed daemon left.
target_link_libraries(test_chuted_recovery PRIVATE chute_server)

# The crash test starts a second daemon by hand.
target_compile_definitions(test_chuted_crash PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")

chute_test(test_service_adapter test_service_adapter.cc)
target_link_libraries(test_service_adapter PRIVATE chute_server chute_test_support)

# Identity: the token file, the Authenticator, and a real chuted with tokens.
chute_test(test_chuted_auth PROCESSORS 2 test_chuted_auth.cc)
target_link_libraries(test_chuted_auth PRIVATE chute_server chute_chuted_harness)
target_compile_definitions(test_chuted_auth PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")
add_dependencies(test_chuted_auth chuted)

# chuted --executor slurm against a real, private single-node Slurm (label
# slurm; needs root and Debian's slurmctld, slurmd, slurm-client, munge).
add_library(chute_slurm_cluster STATIC slurm/slurm_cluster.cc)
target_link_libraries(chute_slurm_cluster PUBLIC chute_chuted_harness)
target_compile_definitions(chute_slurm_cluster PRIVATE CHUTE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(chute_slurm_cluster PRIVATE ${CHUTE_WARNINGS})
add_executable(test_chuted_slurm test_chuted_slurm.cc)
target_link_libraries(test_chuted_slurm PRIVATE chute_slurm_cluster chute_chuted_harness chute_core
  GTest::gtest GTest::gtest_main ${HDF5_C_LIBRARIES})
target_include_directories(test_chuted_slurm PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(test_chuted_slurm PRIVATE ${HDF5_C_DEFINITIONS} CHUTED_BIN="$<TARGET_FILE:chuted>")
target_compile_options(test_chuted_slurm PRIVATE ${CHUTE_WARNINGS})
add_dependencies(test_chuted_slurm chuted)
gtest_discover_tests(test_chuted_slurm DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS "slurm;daemon" RUN_SERIAL TRUE)
