# `chute`, the command-line program: one file per command plus the pieces
# they share (terminal rendering, the results directory, signals).
add_executable(chute
  main.cc
  error_line.cc
  progress_bar.cc
  report_command.cc
  results_dir.cc
  run_command.cc
  run_options.cc
  spec_file.cc
  stop_signal.cc
  terminal_text.cc
  # the commands that talk to chuted
  cancel_command.cc
  extend_command.cc
  client_config.cc
  fetch_command.cc
  job_follow.cc
  job_text.cc
  ls_command.cc
  remote.cc
  status_command.cc
  submit_command.cc
  submit_and_follow.cc
  sweep_command.cc
  sweep_view.cc
  watch_command.cc
  watch_view.cc
)
target_link_libraries(chute PRIVATE chute_jobs chute_common chute_grpc)
target_compile_options(chute PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chute PRIVATE CHUTE_VERSION="${PROJECT_VERSION}")
# `chute report` runs the Python package with the interpreter the build found.
target_compile_definitions(chute PRIVATE CHUTE_PYTHON="${CHUTE_PYTHON_EXECUTABLE}")
add_dependencies(chute chute_python)
