#!/bin/sh
# The rooms' include rules (docs/architecture.md): which top-level
# directories a directory's C++ files may include from. A file that breaks
# a rule is named with the line, and the check fails.
#   core/    nothing of the project but core/ (no gRPC, no protobuf)
#   common/  nothing of the project but common/
#   jobs/    core/, common/, jobs/ and the generated protobuf types (chute/v1/)
#   client/  anything but server/
#   server/  anything but client/
#   bench/   core/ and bench/ only
# Usage: check_includes.sh [SOURCE_DIR]
set -u
root=${1:-$(dirname "$0")/..}
status=0

# check DIR ALLOWED...: every #include "X/..." in DIR names an allowed X
# (a quoted include without a directory, or a system <...> one, is not ours).
check() {
  dir=$1
  shift
  allowed=" $* "
  [ -d "$root/$dir" ] || { echo "check_includes: no $root/$dir" >&2; status=1; return; }
  # grep prints FILE:LINE:#include "TOP/REST"
  find "$root/$dir" -type f \( -name '*.h' -o -name '*.cc' \) -print | sort | while read -r f; do
    grep -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"/]*/' "$f" | while IFS= read -r hit; do
      top=$(printf '%s\n' "$hit" | sed 's/^[0-9]*:[^"]*"\([^"/]*\)\/.*/\1/')
      case "$allowed" in
        *" $top "*) ;;
        *) echo "${f#$root/}:${hit%%:*}: $dir/ may not include $top/ (${hit#*:})"; echo x >&3 ;;
      esac
    done
  done
}

bad=$(
  {
    check core core
    check common common
    check jobs core common jobs chute
    check client client core common jobs chute
    check server server core common jobs chute
    check bench bench core
  } 3>&1 1>&2
)
[ -n "$bad" ] && status=1
[ $status -eq 0 ] && echo "check_includes: every include keeps to its room's rules"
exit $status
