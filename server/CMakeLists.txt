find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(spdlog REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)

# The web view (--http-listen).
add_subdirectory(http)

# The daemon's parts, a library so that tests can reach them.
add_library(chute_server STATIC
  authenticator.cc
  chute_service.cc
  chuted_server.cc
  data_dir_lock.cc
  event_file.cc
  event_hub.cc
  fair_share.cc
  grpc_status.cc
  job_intake.cc
  job_lifecycle.cc
  job_dir_lock.cc
  job_runner.cc
  job_store.cc
  listen_credentials.cc
  progress_proto.cc
  metrics.cc
  metrics_http.cc
  options.cc
  queue_forecast.cc
  retention.cc
  rpc_metrics.cc
  run_job_dir.cc
  scheduler.cc
  sweep_service.cc
  slurm_commands.cc
  slurm_executor.cc
  token_file.cc
)
target_include_directories(chute_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chute_server PUBLIC chute_jobs chute_common chute_grpc chute_http gRPC::grpc++_reflection
  PkgConfig::SQLITE3 spdlog::spdlog Threads::Threads)
target_compile_options(chute_server PRIVATE ${CHUTE_WARNINGS})
# GetServerStatus and chuted --version say it.
target_compile_definitions(chute_server PRIVATE CHUTE_VERSION="${PROJECT_VERSION}")

add_executable(chuted main.cc)
target_link_libraries(chuted PRIVATE chute_server)
target_compile_options(chuted PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chuted PRIVATE CHUTE_VERSION="${PROJECT_VERSION}")
