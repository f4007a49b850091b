find_package(GTest REQUIRED)
include(GoogleTest)

# chute_test(name source... [PROCESSORS n] [LABELS label...]
#            [SLOW label pattern...])
# builds one GoogleTest binary and registers its tests with ctest.
# PROCESSORS tells ctest -j how many cores a test keeps busy (threaded
# tests), so that it does not oversubscribe them. LABELS are the tests'
# ctest labels (`ctest -L quick`, README.md "Tests"); the default is
# `quick`, so a new suite is in the quick subset unless it says otherwise.
# SLOW gives the tests matching the gtest patterns (Suite.Name, * allowed)
# the first word as their label instead: the slow few of a quick suite.
# (Sources first: a keyword takes every argument after it.) The labels
# below were set from a full ctest -j2 run: quick tests took < 2.5 s each.
function(chute_test name)
  cmake_parse_arguments(ARG "" "PROCESSORS" "LABELS;SLOW" ${ARGN})
  if(NOT ARG_PROCESSORS)
    set(ARG_PROCESSORS 1)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS quick)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE chute_core GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${CHUTE_WARNINGS})
  set(common DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 PROCESSORS ${ARG_PROCESSORS})
  # Labels are set by a file ctest reads after the discovered tests (their
  # TEST_LIST variables): gtest_discover_tests' PROPERTIES flattens a list,
  # and a test may have two labels (daemon and quick).
  set(label_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  if(ARG_SLOW)
    list(POP_FRONT ARG_SLOW slow_label)
    list(JOIN ARG_SLOW ":" slow_tests)
    gtest_discover_tests(${name} TEST_FILTER "-${slow_tests}" TEST_LIST ${name}_fast ${common})
    gtest_discover_tests(${name} TEST_FILTER "${slow_tests}" TEST_LIST ${name}_slow ${common})
    file(WRITE ${label_file}
      "foreach(t IN LISTS ${name}_fast)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\nendforeach()\n"
      "foreach(t IN LISTS ${name}_slow)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${slow_label}\")\nendforeach()\n")
  else()
    gtest_discover_tests(${name} TEST_LIST ${name}_all ${common})
    file(WRITE ${label_file}
      "foreach(t IN LISTS ${name}_all)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\nendforeach()\n")
  endif()
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_file})
endfunction()

chute_test(test_contact_params test_contact_params.cc)
chute_test(test_collisions test_collisions.cc)
chute_test(test_integration test_integration.cc SLOW physics Energy.*)
chute_test(test_neighbor_list test_neighbor_list.cc
  SLOW physics NeighborList.ContactHistorySurvivesRebuilds Threads/HistoryAcrossSorts.*)
chute_test(test_chute_builder test_chute_builder.cc)
chute_test(test_threads test_threads.cc PROCESSORS 2 SLOW physics Threads.OneAndTwoThreadsGiveTheSameFlowStatistics)
chute_test(test_thread_team PROCESSORS 2 test_thread_team.cc)
chute_test(test_team_out_of_memory PROCESSORS 2 test_team_out_of_memory.cc)
chute_test(test_pair_forces PROCESSORS 2 test_pair_forces.cc)
chute_test(test_contact_law test_contact_law.cc)
# As chute_core is built: the two kernels are held to the same bits.
target_compile_options(test_contact_law PRIVATE -ffp-contract=off)
chute_test(test_observers test_observers.cc SLOW physics MomentumBalance.*)

# The user-facing half: spec conversion, results files, the `chute` CLI.
add_library(chute_test_support STATIC temp_dir.cc subprocess.cc)
target_include_directories(chute_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(chute_test_support PRIVATE ${CHUTE_WARNINGS})

chute_test(test_checkpoint PROCESSORS 2 test_checkpoint.cc)
# HDF5 directly too: a test edits a checkpoint into an older chute's layout.
target_link_libraries(test_checkpoint PRIVATE chute_test_support ${HDF5_C_LIBRARIES})
target_include_directories(test_checkpoint PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(test_checkpoint PRIVATE ${HDF5_C_DEFINITIONS})

chute_test(test_run_outputs test_run_outputs.cc)
target_link_libraries(test_run_outputs PRIVATE chute_test_support)

chute_test(test_results_file test_results_file.cc)
target_link_libraries(test_results_file PRIVATE chute_test_support)

# What the CLI does to text a daemon sends before printing it.
chute_test(test_terminal_text test_terminal_text.cc ${PROJECT_SOURCE_DIR}/client/terminal_text.cc)
target_include_directories(test_terminal_text PRIVATE ${PROJECT_SOURCE_DIR})

chute_test(test_spec_convert test_spec_convert.cc)
target_link_libraries(test_spec_convert PRIVATE chute_jobs)

# jobs/run_in_dir.h: how a job directory's run starts, resumes and ends.
chute_test(test_run_in_dir test_run_in_dir.cc)
target_link_libraries(test_run_in_dir PRIVATE chute_jobs chute_test_support)

foreach(cli_test test_bad_specs test_chute_run_cli test_chute_extend_cli)
  # Signals and kill -9 mid-run, then --resume: stress.
  chute_test(${cli_test} ${cli_test}.cc
    SLOW stress ChuteRunCli.InterruptedRunResumesToTheUninterruptedResults ChuteRunCli.KilledRun*)
  target_link_libraries(${cli_test} PRIVATE chute_jobs chute_test_support)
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
target_link_libraries(chute_chuted_harness PUBLIC chute_test_support chute_grpc chute_common PRIVATE GTest::gtest)
target_compile_definitions(chute_chuted_harness PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>"
  OPENSSL_BIN="${OPENSSL_BIN}")
# Daemon suites: `daemon`, and `quick` for their fast tests; the crash,
# recovery, fuzz and watcher-load suites are `stress`.
foreach(service_test test_chuted test_chute_remote_cli test_chute_auth_cli test_chuted_scheduling
        test_chuted_limits test_chuted_safety test_chuted_metrics test_chuted_extend test_chuted_edges
        test_chuted_upload test_chuted_memory)
  set(labels_${service_test} daemon quick)
endforeach()
foreach(service_test test_chuted_recovery test_chuted_crash test_chuted_fuzz test_chuted_watchers)
  set(labels_${service_test} daemon stress)
endforeach()
set(slow_test_chuted daemon Chuted.SlowWatcherMissesOnlySupersededProgress)
set(slow_test_chute_remote_cli daemon ChuteRemoteCli.WatchReconnectsAcrossADaemonRestart)
set(slow_test_chuted_scheduling daemon ChutedScheduling.OneUsersSweepDoesNotStarveAnothersJob
    ChutedScheduling.PriorityOrdersAnOwnersQueueAndSurvivesARestart)
set(slow_test_chuted_limits daemon ChutedLimits.LowFreeDiskRefusesNewJobsAndHoldsQueuedOnes)
set(slow_test_chuted_safety daemon ChutedSafety.RetentionRemovesFilesAfterTheFetchOrTheLongerUnfetchedTime)
foreach(service_test test_chuted test_chuted_recovery test_chute_remote_cli test_chute_auth_cli
        test_chuted_scheduling test_chuted_limits test_chuted_safety test_chuted_metrics
        test_chuted_crash test_chuted_fuzz test_chuted_watchers test_chuted_extend test_chuted_edges
        test_chuted_upload test_chuted_memory)
  chute_test(${service_test} ${service_test}.cc PROCESSORS 2 LABELS ${labels_${service_test}}
    SLOW ${slow_${service_test}})
  target_link_libraries(${service_test} PRIVATE chute_chuted_harness chute_jobs chute_common)
  target_compile_definitions(${service_test} PRIVATE CHUTE_BIN="$<TARGET_FILE:chute>")
  add_dependencies(${service_test} chute chuted)
endforeach()
# These start chuted themselves (a second one on a taken port; one under a
# lowered address-space limit).
foreach(own_daemon_test test_chuted_edges test_chuted_memory)
  target_compile_definitions(${own_daemon_test} PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")
endforeach()
# The recovery test reads the store a killed daemon left.
target_link_libraries(test_chuted_recovery PRIVATE chute_server)

# What the CLI shows of what chuted sends; also runs chuted --version.
chute_test(test_chute_view_cli test_chute_view_cli.cc PROCESSORS 2 LABELS daemon)
target_link_libraries(test_chute_view_cli PRIVATE chute_chuted_harness chute_jobs chute_common)
target_compile_definitions(test_chute_view_cli PRIVATE CHUTE_BIN="$<TARGET_FILE:chute>"
  CHUTED_BIN="$<TARGET_FILE:chuted>" CHUTE_VERSION="${PROJECT_VERSION}")
add_dependencies(test_chute_view_cli chute chuted)

# The queue forecast and chute watch's terminal view, in process.
chute_test(test_queue_forecast test_queue_forecast.cc)
target_link_libraries(test_queue_forecast PRIVATE chute_server)
set(watch_view_sources watch_view.cc job_text.cc progress_bar.cc terminal_text.cc remote.cc client_config.cc
  error_line.cc run_options.cc)
list(TRANSFORM watch_view_sources PREPEND ${PROJECT_SOURCE_DIR}/client/)
chute_test(test_watch_view test_watch_view.cc ${watch_view_sources})
target_link_libraries(test_watch_view PRIVATE chute_grpc chute_common)

# The crash test starts a second daemon by hand.
target_compile_definitions(test_chuted_crash PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")

chute_test(test_service_adapter test_service_adapter.cc)
target_link_libraries(test_service_adapter PRIVATE chute_server chute_test_support)

# The job state machine's table, on a real store and events directory.
chute_test(test_job_lifecycle test_job_lifecycle.cc)
target_link_libraries(test_job_lifecycle PRIVATE chute_server chute_test_support)

# Identity: the token file, the Authenticator, and a real chuted with tokens.
chute_test(test_chuted_auth test_chuted_auth.cc PROCESSORS 2 LABELS daemon quick
  SLOW daemon ChutedAuth.SighupRevokesRemovedTokensAndAMalformedFileKeepsTheOldOnes)
target_link_libraries(test_chuted_auth PRIVATE chute_server chute_chuted_harness)
target_compile_definitions(test_chuted_auth PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")
add_dependencies(test_chuted_auth chuted)

# Sweeps: the grid expansion and results directory names (quick), and the
# sweep, submit and fetch commands end to end through a real chuted
# (daemon).
chute_test(test_sweep_grid test_sweep_grid.cc ${PROJECT_SOURCE_DIR}/client/results_dir.cc)
target_link_libraries(test_sweep_grid PRIVATE chute_jobs chute_common chute_test_support)
chute_test(test_chute_sweeps test_chute_sweeps.cc PROCESSORS 2 LABELS daemon)
# The migration test writes an old store with SQLite itself.
target_link_libraries(test_chute_sweeps PRIVATE chute_chuted_harness chute_server chute_jobs chute_common)
target_compile_definitions(test_chute_sweeps PRIVATE CHUTE_BIN="$<TARGET_FILE:chute>")
add_dependencies(test_chute_sweeps chute chuted)

# Which top-level directory may include which (tests/check_includes.sh,
# README.md "Layout"): client/ nothing of server/, core/ only core/, jobs/
# neither server/ nor client/.
add_test(NAME IncludeRules COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(IncludeRules PROPERTIES LABELS quick)

# The Python package (python/): pytest against build/python, the real chute
# and a real chuted; about two minutes of small real runs.
add_test(NAME python_tests
  COMMAND ${CHUTE_PYTHON_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
set_tests_properties(python_tests PROPERTIES LABELS "python;daemon" TIMEOUT 900 PROCESSORS 1
  ENVIRONMENT "PYTHONPATH=${CHUTE_PYTHON_DIR};CHUTE_BIN=$<TARGET_FILE:chute>;CHUTED_BIN=$<TARGET_FILE:chuted>;PYTHONDONTWRITEBYTECODE=1")

# The web view (label browser).
add_subdirectory(browser)

# README.md's spec table against the JobSpec descriptor.
chute_test(test_readme_spec_table test_readme_spec_table.cc)
target_link_libraries(test_readme_spec_table PRIVATE chute_jobs)
target_compile_definitions(test_readme_spec_table PRIVATE CHUTE_README="${PROJECT_SOURCE_DIR}/README.md")

# The .deb: cpack -G DEB, dpkg -x into a scratch root, the unpacked chute
# runs the example (tests/package_test.sh). Label `package`, not quick.
find_program(DPKG_DEB_BIN dpkg-deb)
if(DPKG_DEB_BIN)
  add_test(NAME Package.DebUnpacksAndRunsTheExample
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(Package.DebUnpacksAndRunsTheExample PROPERTIES LABELS package TIMEOUT 900)
endif()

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
  PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS slurm RUN_SERIAL TRUE)
add_executable(test_chuted_slurm_pending test_chuted_slurm_pending.cc)
target_link_libraries(test_chuted_slurm_pending PRIVATE chute_slurm_cluster chute_chuted_harness GTest::gtest_main)
target_compile_definitions(test_chuted_slurm_pending PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>"
  CHUTE_BIN="$<TARGET_FILE:chute>")
target_compile_options(test_chuted_slurm_pending PRIVATE ${CHUTE_WARNINGS})
add_dependencies(test_chuted_slurm_pending chuted chute)
gtest_discover_tests(test_chuted_slurm_pending DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS slurm RUN_SERIAL TRUE)
