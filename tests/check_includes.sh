#!/bin/sh
# The rooms' include rules (README.md, "Layout"): which top-level
# directories a directory's C++ files may include from. A file that breaks
# a rule is named with its line, and the check fails.
#   core/    nothing of the project but core/ (no gRPC, no protobuf)
#   common/  nothing of the project but common/
#   jobs/    core/, common/, jobs/, the generated protobuf types (chute/v1/) and proto/ (job_state.h)
#   client/  anything but server/
#   server/  anything but client/
#   bench/   core/ and bench/ only
# Usage: check_includes.sh [SOURCE_DIR]
set -u
root=${1:-$(dirname "$0")/..}
cd "$root" || exit 2
for dir in core common jobs client server bench; do
  [ -d "$dir" ] || { echo "check_includes: no $root/$dir" >&2; exit 2; }
done
# grep: DIR/FILE:LINE:#include "TOP/..." for every quoted include with a
# directory (one without, or a <system> one, is not the project's).
grep -rnE --include='*.h' --include='*.cc' '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^"/]+/' \
    core common jobs client server bench |
  awk '
    BEGIN {
      allowed["core"] = " core "
      allowed["common"] = " common "
      allowed["jobs"] = " core common jobs chute proto "
      allowed["client"] = " client core common jobs chute proto "
      allowed["server"] = " server core common jobs chute proto "
      allowed["bench"] = " bench core "
      bad = 0
    }
    {
      split($0, at, "/"); room = at[1]
      text = $0; sub(/^[^:]*:[0-9]+:/, "", text)
      top = text; sub(/^[^"]*"/, "", top); sub(/\/.*/, "", top)
      if (index(allowed[room], " " top " ") == 0) {
        where = $0; sub(/:[^:]*$/, "", where)
        printf "%s: %s/ may not include %s/ (%s)\n", where, room, top, text
        bad = 1
      }
    }
    END {
      if (bad) exit 1
      print "check_includes: every include keeps to its room'"'"'s rules"
    }'
