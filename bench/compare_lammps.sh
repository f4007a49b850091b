#!/usr/bin/env bash
# Times the benchmark chute (bench/chute36k.data.gz, 36,319 spheres) in
# chute and in LAMMPS with the same model and step count, and prints one
# table: atom-steps per second of chute (1 and 2 threads) and LAMMPS (1 and
# 2 MPI ranks), their ratios, and each code's 2-worker scaling.
#
#   bench/compare_lammps.sh [STEPS]        (default 2000)
#
# Environment: BUILD_DIR (default ./build; chute_bench is built there if
# missing), CHUTE_BENCH (a chute_bench binary to use instead). Installs
# Debian's `lammps` (lmp) with apt-get when lmp is missing. Run it on an
# otherwise idle machine: it prints the load average before and after.
set -euo pipefail

steps=${1:-2000}
[[ "$steps" =~ ^[0-9]+$ && "$steps" -gt 0 ]] || { echo "usage: $0 [STEPS]" >&2; exit 2; }
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build=${BUILD_DIR:-$root/build}
bench=${CHUTE_BENCH:-$build/bench/chute_bench}

as_root=()
if ((EUID != 0)); then
  command -v sudo > /dev/null || { echo "compare_lammps: not root and no sudo" >&2; exit 1; }
  as_root=(sudo)
fi
if ! command -v lmp > /dev/null; then
  echo "compare_lammps: installing Debian's lammps" >&2
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q lammps >&2
fi
if [[ ! -x "$bench" ]]; then
  echo "compare_lammps: building chute_bench in $build" >&2
  cmake -S "$root" -B "$build" > /dev/null
  cmake --build "$build" -j"$(nproc)" --target chute_bench > /dev/null
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gzip -dc "$here/chute36k.data.gz" > "$work/chute36k.data"

echo "# compare_lammps: $steps steps of bench/chute36k.data.gz, theta 23 deg, dt 1e-4"
echo "# $(lscpu | grep 'Model name' | sed 's/  */ /g'), $(nproc) cores; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# chute runs its production observables (contact lifetimes, depth profiles, stress) after every step;"
echo "# LAMMPS runs bench/in.lammps_chute_bench, which computes nothing but thermo output every 1000 steps."
echo

# chute: one run per thread count, timed steps after a 50-step warm-up.
"$bench" --data "$here/chute36k.data.gz" --steps "$steps" --threads 1,2 | tee "$work/chute.txt"
echo

# LAMMPS: the loop time excludes set-up, like chute's timed steps.
export OMP_NUM_THREADS=1
run_lmp() {  # run_lmp LOG [mpirun args...]
  local log=$1
  shift
  "$@" lmp -in "$here/in.lammps_chute_bench" -var data "$work/chute36k.data" -var theta 23 \
    -var nrun "$steps" -log "$log" -screen none
}
run_lmp "$work/lmp1.log"
mpi=()
if command -v mpirun > /dev/null; then
  mpi=(mpirun -np 2)
  ((EUID == 0)) && mpi+=(--allow-run-as-root)
  run_lmp "$work/lmp2.log" "${mpi[@]}"
fi

# "Loop time of X on P procs for N steps with M atoms" -> X M; "Pair | ... | %total".
loop_time() { awk '/^Loop time of/ {print $4}' "$1"; }
loop_atoms() { awk '/^Loop time of/ {print $12}' "$1"; }
share() { awk -v k="$2" '$1 == k && $2 == "|" {print $NF}' "$1"; }
atoms=$(loop_atoms "$work/lmp1.log")
echo "# LAMMPS $(head -1 "$work/lmp1.log" | sed 's/^LAMMPS //')"
for log in "$work"/lmp*.log; do
  grep -E '^Loop time of|CPU use with|^Ave neighs/atom|^Neighbor list builds' "$log" | sed 's/^/#   /'
done
echo

chute_wall() { awk -v t="$1" '$1 == t && NF == 18 {print $4}' "$work/chute.txt"; }
chute_pair() { awk -v t="$1" '$1 == t && NF == 18 {print $10}' "$work/chute.txt"; }
chute_obs() { awk -v t="$1" '$1 == t && NF == 18 {print $11}' "$work/chute.txt"; }
# CPU time over wall time per worker, %: chute's cpu/wall column / threads, LAMMPS' "X% CPU use".
chute_cpu() { awk -v t="$1" '$1 == t && NF == 18 {printf "%.1f", 100 * $NF / t}' "$work/chute.txt"; }
lmp_cpu() { awk '/% CPU use with/ {sub("%", "", $1); print $1}' "$1"; }
c1=$(chute_wall 1)
c2=$(chute_wall 2)
l1=$(loop_time "$work/lmp1.log")
l2=$([[ -f "$work/lmp2.log" ]] && loop_time "$work/lmp2.log" || echo "")

awk -v n="$atoms" -v s="$steps" -v c1="$c1" -v c2="$c2" -v l1="$l1" -v l2="$l2" \
  -v cp1="$(chute_pair 1)" -v cp2="$(chute_pair 2)" -v co1="$(chute_obs 1)" -v co2="$(chute_obs 2)" \
  -v lp1="$(share "$work/lmp1.log" Pair)" -v lp2="$([[ -n "$l2" ]] && share "$work/lmp2.log" Pair)" \
  -v cc1="$(chute_cpu 1)" -v cc2="$(chute_cpu 2)" \
  -v lc1="$(lmp_cpu "$work/lmp1.log")" -v lc2="$([[ -n "$l2" ]] && lmp_cpu "$work/lmp2.log")" '
function rate(t) { return n * s / t }
function row(name, t, p, o, c) {
  if (t == "") { printf "%-22s %10s %10s %14s %8s %8s %8s\n", name, "-", "-", "-", "-", "-", "-"; return }
  printf "%-22s %10.3f %10.1f %14.4g %8s %8s %8s\n", name, t, s / t, rate(t), p, o, c
}
BEGIN {
  printf "%-22s %10s %10s %14s %8s %8s %8s\n", "run (" n " atoms)", "wall_s", "steps/s", "atom-steps/s", "pair%", "obs%", "cpu%"
  row("chute, 1 thread", c1, cp1, co1, cc1)
  row("chute, 2 threads", c2, cp2, co2, cc2)
  row("LAMMPS, 1 MPI rank", l1, lp1, "-", lc1)
  row("LAMMPS, 2 MPI ranks", l2, lp2, "-", lc2)
  printf "\n"
  printf "chute / LAMMPS, per core (1 thread vs 1 rank):   %.2f\n", l1 / c1
  if (l2 != "") printf "chute / LAMMPS, all cores (2 threads vs 2 ranks): %.2f\n", l2 / c2
  printf "chute 2 threads / 1 thread:                       %.2f\n", c1 / c2
  if (l2 != "") printf "LAMMPS 2 ranks / 1 rank:                          %.2f\n", l1 / l2
  if (cc1 != "" && lc1 != "")
    printf "chute / LAMMPS, per core on CPU time:             %.2f\n", (l1 * lc1) / (c1 * cc1)
}'
echo
echo "# atom-steps/s = all $atoms atoms (base included) x $steps steps / wall time of the timed loop, for both codes"
echo "# cpu% = CPU time / wall time per worker (thread or rank): well below 100 when other work"
echo "#   shared the cores, and then the CPU-time ratio is the fairer single-core comparison"
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
