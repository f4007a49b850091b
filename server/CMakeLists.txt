# The daemon `chuted` is not built yet; job/ holds the worker code it will
# share with `chute run`.
add_subdirectory(job)
