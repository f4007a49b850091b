#!/usr/bin/env bash
# The Debian package end to end, without touching the system: cpack -G DEB
# in the build directory, the package's dependencies as dpkg-deb shows them,
# its files unpacked with dpkg -x into a scratch root (not dpkg -i, which
# would install into the developer's system), and the unpacked chute run
# on the unpacked example with LD_LIBRARY_PATH unset, so that it runs on
# what the Depends line promises. Usage: package_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "package_test: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$scratch/pkg" > "$scratch/cpack.log" 2>&1) ||
  { cat "$scratch/cpack.log" >&2; fail "cpack -G DEB failed"; }
deb=$(ls "$scratch"/pkg/*.deb)
[[ $(wc -l <<< "$deb") == 1 ]] || fail "expected one .deb, got: $deb"

info=$(dpkg-deb -I "$deb")
depends=$(sed -n 's/^ Depends: //p' <<< "$info")
echo "package_test: $(basename "$deb") Depends: $depends"
# dpkg-shlibdeps found the shared libraries the binaries link.
for lib in libgrpc++ libprotobuf libhdf5 libsqlite3 libc6; do
  grep -q "$lib" <<< "$depends" || fail "Depends lacks $lib: $depends"
done
grep -q '^ Architecture: ' <<< "$info" || fail "no Architecture in the control file"
dpkg-deb -I "$deb" postinst > /dev/null || fail "no postinst (the chuted user)"

root="$scratch/root"
dpkg -x "$deb" "$root"
for f in usr/bin/chute usr/sbin/chuted usr/lib/systemd/system/chuted.service usr/share/chute/chuted.flags \
         usr/share/chute/examples/small_chute.json usr/share/doc/chute/model.md usr/share/doc/chute/LICENSE \
         usr/share/doc/chute/README.md; do
  [[ -e "$root/$f" ]] || fail "the package lacks /$f"
done
unit=$(find "$root" -name chuted.service)
grep -q '^ExecStart=/usr/sbin/chuted --config /etc/chuted/chuted.flags ' "$unit" ||
  fail "the unit's ExecStart is not the packaged daemon: $(grep ExecStart "$unit")"

unset LD_LIBRARY_PATH
"$root/usr/bin/chute" --version > /dev/null || fail "the packaged chute does not start"
"$root/usr/sbin/chuted" --help > /dev/null || fail "the packaged chuted does not start"
out="$scratch/run"
"$root/usr/bin/chute" run "$root/usr/share/chute/examples/small_chute.json" --out "$out" 2> "$scratch/run.log" ||
  { cat "$scratch/run.log" >&2; fail "the packaged chute failed to run the example"; }
[[ -s "$out/results.h5" && -s "$out/spec.json" ]] || fail "no results.h5 or spec.json in $out"
if command -v h5dump > /dev/null; then
  count=$(h5dump -a /contacts/count "$out/results.h5" | sed -n 's/^ *(0): //p')
  [[ -n "$count" && "$count" != 0 ]] || fail "results.h5 holds no bulk contacts (/contacts count = '$count')"
  echo "package_test: the example ran; /contacts count = $count"
fi
# The Python package where Debian's python3 finds it under /usr, and it
# reads the run (when the Recommends, numpy and h5py, are present here).
py="$root/usr/lib/python3/dist-packages"
[[ -f "$py/chute/__init__.py" && -f "$py/chute/v1/chute_service_pb2.py" ]] ||
  fail "the package lacks /usr/lib/python3/dist-packages/chute (found: $(cd "$root" && find . -name __init__.py -path '*chute*'))"
if /usr/bin/python3 -c 'import h5py, numpy' 2> /dev/null; then
  PYTHONPATH="$py" /usr/bin/python3 -c 'import sys, chute; r = chute.load(sys.argv[1]); print("package_test: chute.load read", r.name)' "$out" ||
    fail "the packaged Python package cannot load the run"
fi
echo "package_test: ok"
