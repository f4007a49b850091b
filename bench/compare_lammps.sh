#!/usr/bin/env bash
# Times the benchmark chute (bench/chute36k.data.gz, 36,319 spheres) in
# chute and in LAMMPS with the same model and step count, for the Hookean
# law (LAMMPS gran/hooke/history) and the Hertzian one (gran/hertz/history,
# whose kn and gamma_n are twice chute's for the same law), and prints
# atom-steps per second of chute (1 and 2 threads) and LAMMPS (1 and 2 MPI
# ranks), their ratios, each code's 2-worker scaling and chute's peak
# memory per sphere, beside two ceilings of the machine's: what two
# independent 1-thread copies of the chute run get over one (the same
# work, nothing shared), and what a compute loop without memory traffic
# gets from the second thread. Then chute's cost per particle-step on one
# thread from 4,000 to 1,080,000 spheres (chute_bench --scaling), and a
# line per goal of issue 20 saying whether the medians meet it.
#
#   bench/compare_lammps.sh [STEPS [ROUNDS]]     (default 2000 steps, 3 rounds)
#   STEPS=200 ROUNDS=1 bench/compare_lammps.sh   (a quick check that it works)
#
# Each round runs, for each law, chute_bench (its 1- and 2-thread runs take
# turns 100 steps at a time), then LAMMPS on 1 rank, then on 2; the ratios
# are taken within each round, whose runs are a minute apart at most, and
# the summary gives their median and range: on a shared machine whose speed
# drifts by tens of per cent, a ratio of two runs minutes apart says more
# about the machine than about the codes.
#
# Environment: STEPS, ROUNDS (as the arguments), LAWS (default "hooke
# hertz"), SCALING (0 skips the size sweep), MAX_REPLICAS (the sweep's
# largest replica, in copies of the state; default 30, 5x6), BUILD_DIR
# (default ./build; chute_bench is built there if missing), CHUTE_BENCH (a
# chute_bench binary to use instead). Installs Debian's `lammps` (lmp) with
# apt-get when lmp is missing. Run it on an otherwise idle machine: it
# prints the load average before and after.
set -euo pipefail

steps=${1:-${STEPS:-2000}}
rounds=${2:-${ROUNDS:-3}}
laws=${LAWS:-hooke hertz}
scaling=${SCALING:-1}
max_replicas=${MAX_REPLICAS:-30}
[[ "$steps" =~ ^[0-9]+$ && "$steps" -gt 0 && "$rounds" =~ ^[0-9]+$ && "$rounds" -gt 0 ]] ||
  { echo "usage: $0 [STEPS [ROUNDS]]" >&2; exit 2; }
for law in $laws; do
  [[ "$law" == hooke || "$law" == hertz ]] || { echo "compare_lammps: LAWS: '$law' is not hooke or hertz" >&2; exit 2; }
done
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# The median and range ("lo-hi") of a[1..m], for the summaries' awk programs.
awk_stats='
function median(a, m,    i, j, x, b) {
  for (i = 1; i <= m; i++) b[i] = a[i]
  for (i = 2; i <= m; i++) for (j = i; j > 1 && b[j - 1] > b[j]; j--) { x = b[j]; b[j] = b[j - 1]; b[j - 1] = x }
  return m % 2 ? b[(m + 1) / 2] : 0.5 * (b[m / 2] + b[m / 2 + 1])
}
function range(a, m,    i, lo, hi) {
  lo = hi = a[1]
  for (i = 2; i <= m; i++) { if (a[i] < lo) lo = a[i]; if (a[i] > hi) hi = a[i] }
  return sprintf("%.2f-%.2f", lo, hi)
}
'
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

echo "# compare_lammps: $steps steps of bench/chute36k.data.gz, theta 23 deg, dt 1e-4, $rounds rounds, laws: $laws"
echo "# $(lscpu | grep 'Model name' | sed 's/  */ /g'), $(nproc) cores; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# chute runs its production observables (contact lifetimes, depth profiles, stress) after every step;"
echo "# LAMMPS runs bench/in.lammps_chute_bench, which computes nothing but thermo output every 1000 steps."
echo

export OMP_NUM_THREADS=1
run_lmp() {  # run_lmp LOG LAW [mpirun args...]; the loop time excludes set-up, like chute's timed steps
  local log=$1 law=$2
  shift 2
  "$@" lmp -in "$here/in.lammps_chute_bench" -var data "$work/chute36k.data" -var theta 23 \
    -var nrun "$steps" -var law "$law" -log "$log" -screen none
}
mpi=()
if command -v mpirun > /dev/null; then
  mpi=(mpirun -np 2)
  ((EUID == 0)) && mpi+=(--allow-run-as-root)
fi
for ((r = 1; r <= rounds; r++)); do
  for law in $laws; do
    "$bench" --law "$law" --data "$here/chute36k.data.gz" --steps "$steps" --threads 1,2 > "$work/chute_${law}_$r.txt"
    run_lmp "$work/lmp1_${law}_$r.log" "$law"
    ((${#mpi[@]})) && run_lmp "$work/lmp2_${law}_$r.log" "$law" "${mpi[@]}"
    if ((scaling)); then
      "$bench" --law "$law" --data "$here/chute36k.data.gz" --steps "$steps" --scaling \
        --max-replicas "$max_replicas" > "$work/scaling_${law}_$r.txt"
    fi
  done
done

for law in $laws; do
echo "######## $law law"
echo "# chute, round 1:"
cat "$work/chute_${law}_1.txt"
echo
echo "# LAMMPS $(head -1 "$work/lmp1_${law}_1.log" | sed 's/^LAMMPS //'), round 1:"
for log in "$work/lmp1_${law}_1.log" "$work/lmp2_${law}_1.log"; do
  [[ -f "$log" ]] && grep -E '^Loop time of|CPU use with|^Ave neighs/atom|^Neighbor list builds|memory allocation' "$log" | sed 's/^/#   /'
done
echo

# chute_bench rows: threads ... wall_s (4) ... pair% (10) obs% (11) ... peakB (16) ... cpu/wall (18).
# LAMMPS: "Loop time of X on P procs for N steps with M atoms", "Pair | ... | %total", "X% CPU use",
# "Per MPI rank memory allocation (min/avg/max) = a | b | c Mbytes".
atoms=$(awk '/^Loop time of/ {print $12}' "$work/lmp1_${law}_1.log")
for ((r = 1; r <= rounds; r++)); do
  c=$work/chute_${law}_$r.txt
  awk -v t=1 '$1 == t && NF == 18 {printf "%s %s %s %.1f ", $4, $10, $11, 100 * $NF / t}' "$c"
  awk -v t=2 '$1 == t && NF == 18 {printf "%s %s %s %.1f ", $4, $10, $11, 100 * $NF / t}' "$c"
  for log in "$work/lmp1_${law}_$r.log" "$work/lmp2_${law}_$r.log"; do
    if [[ -f "$log" ]]; then
      awk '/^Loop time of/ {t = $4} $1 == "Pair" && $2 == "|" {p = $NF}
           /% CPU use with/ {sub("%", "", $1); c = $1} END {printf "%s %s %s ", t, p, c}' "$log"
    else
      printf -- "- - - "
    fi
  done
  # chute_bench's "# same-work ceiling: ... did X times" and "# machine ceiling: ... does X times ..." lines.
  awk 'function times(   i) { for (i = 1; i < NF; i++) if ($(i + 1) == "times") return $i; return "-" }
       BEGIN { w = m = "-" } /^# same-work ceiling:/ { w = times() } /^# machine ceiling:/ { m = times() }
       END { printf "%s %s ", w, m }' "$c"
  # Peak memory per sphere of chute's 1- and 2-thread runs; LAMMPS's own estimate on 1 rank (MB per rank).
  awk '$1 == 1 && NF == 18 {a = $16} $1 == 2 && NF == 18 {b = $16} END {printf "%s %s ", a, b}' "$c"
  awk '/memory allocation \(min\/avg\/max\)/ {m = $10} END {print (m == "" ? "-" : m)}' "$work/lmp1_${law}_$r.log"
done > "$work/rounds_$law.txt"

awk -v n="$atoms" -v s="$steps" -v law="$law" "$awk_stats"'
function rate(t) { return n * s / t }
function row(name, t, p, o, c) {
  if (t == "-") { printf "%-22s %10s %10s %14s %8s %8s %8s\n", name, "-", "-", "-", "-", "-", "-"; return }
  printf "%-22s %10.3f %10.1f %14.4g %8s %8s %8s\n", name, t, s / t, rate(t), p, o, c
}
function ratios(name, a, m) { printf "%-54s %6.2f   (rounds: %s)\n", name, median(a, m), range(a, m) }
function goal(text, ok) { printf "goal %-66s %s\n", text, ok ? "met" : "NOT met" }
{
  r = NR
  c1 = $1; c2 = $5; l1 = $9; l2 = $12
  printf "%s, round %d (%d atoms)  wall_s    steps/s   atom-steps/s    pair%%     obs%%     cpu%%\n", law, r, n
  row("chute, 1 thread", c1, $2, $3, $4)
  row("chute, 2 threads", c2, $6, $7, $8)
  row("LAMMPS, 1 MPI rank", l1, $10, "-", $11)
  row("LAMMPS, 2 MPI ranks", l2, $13, "-", $14)
  print ""
  per_core[r] = l1 / c1; cpu_core[r] = (l1 * $11) / (c1 * $4); chute2[r] = c1 / c2
  if (l2 != "-") { all_cores[r] = l2 / c2; lmp2[r] = l1 / l2; have2 = 1 }
  if ($15 != "-") { same_work[r] = $15; have_same_work = 1 }
  if ($16 != "-") { ceiling[r] = $16; have_ceiling = 1 }
  mem1[r] = $17; mem2[r] = $18
  if ($19 != "-") { lmem[r] = 1e6 * $19 / n; have_lmem = 1 }
}
END {
  m = NR
  printf "%s law: ratios, median of the %d rounds (each ratio within one round):\n", law, m
  ratios("chute / LAMMPS, per core (1 thread vs 1 rank):", per_core, m)
  if (have2) ratios("chute / LAMMPS, all cores (2 threads vs 2 ranks):", all_cores, m)
  ratios("chute 2 threads / 1 thread:", chute2, m)
  if (have2) ratios("LAMMPS 2 ranks / 1 rank:", lmp2, m)
  if (have2) { for (i = 1; i <= m; i++) gap[i] = chute2[i] / lmp2[i]; ratios("(chute 2/1) / (LAMMPS 2/1):", gap, m) }
  if (have_same_work) ratios("same-work ceiling, 2 copies / 1 (shares nothing):", same_work, m)
  if (have_ceiling) ratios("machine ceiling, 2 threads / 1 (compute loop):", ceiling, m)
  ratios("chute / LAMMPS, per core on CPU time:", cpu_core, m)
  printf "%-54s %6.0f   (rounds: %s)\n", "chute peak memory, B/sphere, 1 thread:", median(mem1, m), range(mem1, m)
  printf "%-54s %6.0f   (rounds: %s)\n", "chute peak memory, B/sphere, 2 threads:", median(mem2, m), range(mem2, m)
  if (have_lmem) printf "%-54s %6.0f\n", "LAMMPS memory estimate, B/atom, 1 rank:", median(lmem, m)
  print ""
  if (have2) goal("1 (" law "): chute 2/1 >= LAMMPS 2/1 (medians)", median(chute2, m) >= median(lmp2, m))
  goal("2 (" law "): chute / LAMMPS per core >= 2.5", median(per_core, m) >= 2.5)
  if (have2) goal("2 (" law "): chute / LAMMPS all cores >= 2.5", median(all_cores, m) >= 2.5)
  goal("3 (" law "): peak memory <= 400 B/sphere (1 and 2 threads)", median(mem1, m) <= 400 && median(mem2, m) <= 400)
}' "$work/rounds_$law.txt"
echo

if ((scaling)); then
  echo "# $law law, chute on 1 thread against size, round 1:"
  cat "$work/scaling_${law}_1.txt"
  echo
  # Rows: "crop 7 ..." or "replicate KxL ...": label (2 words), base, flowing, steps, wall, ns/pstep (7th field).
  for ((r = 1; r <= rounds; r++)); do
    awk -v r="$r" '$1 == "crop" || $1 == "replicate" {print r, $1 "_" $2, $4, $7, $10, $7 * $NF}' "$work/scaling_${law}_$r.txt"
  done > "$work/sizes_$law.txt"
  awk -v law="$law" "$awk_stats"'
  {
    if (!($2 in seen)) { seen[$2] = 1; order[++sizes] = $2; flowing[$2] = $3; contacts[$2] = $5 }
    k = ++count[$2]; ns[$2, k] = $4
    if ($2 ~ /^replicate/) {
      if (!(($1) in lo) || $4 < lo[$1]) lo[$1] = $4; if (!(($1) in hi) || $4 > hi[$1]) hi[$1] = $4
      if (!(($1) in ulo) || $6 < ulo[$1]) ulo[$1] = $6; if (!(($1) in uhi) || $6 > uhi[$1]) uhi[$1] = $6
      last = $2
    }
    if ($2 ~ /^crop/) { if (!(($1) in clo) || $4 < clo[$1]) clo[$1] = $4; if (!(($1) in chi) || $4 > chi[$1]) chi[$1] = $4 }
    rounds = $1
  }
  END {
    printf "%s law, ns per flowing particle-step on 1 thread, median of %d rounds (range):\n", law, rounds
    for (q = 1; q <= sizes; q++) {
      z = order[q]; m = count[z]
      for (i = 1; i <= m; i++) a[i] = ns[z, i]
      printf "  %-14s %9d spheres %8.1f ns   (rounds: %s; contacts/sphere %s)\n", z, flowing[z], median(a, m), range(a, m), contacts[z]
    }
    for (i = 1; i <= rounds; i++) {
      flat[i] = hi[i] / lo[i]; flat_cpu[i] = uhi[i] / ulo[i]
      both[i] = (hi[i] > chi[i] ? hi[i] : chi[i]) / (lo[i] < clo[i] ? lo[i] : clo[i])
    }
    printf "%-54s %6.2f   (rounds: %s)\n", "largest / smallest ns, dense replicas (1x1-" substr(last, 11) "):", median(flat, rounds), range(flat, rounds)
    printf "%-54s %6.2f   (rounds: %s)\n", "the same on CPU time (ns x cpu/wall):", median(flat_cpu, rounds), range(flat_cpu, rounds)
    printf "%-54s %6.2f   (rounds: %s)\n", "largest / smallest ns, crops (looser) and replicas:", median(both, rounds), range(both, rounds)
    printf "goal %-66s %s\n", "4 (" law "): ns per particle-step flat within 15% (replicas)", median(flat, rounds) <= 1.15 ? "met" : "NOT met"
  }' "$work/sizes_$law.txt"
  echo
fi
done
echo "# atom-steps/s = all $atoms atoms (base included) x $steps steps / wall time of the timed loop, for both codes"
echo "# cpu% = CPU time / wall time per worker (thread or rank): well below 100 when other work"
echo "#   shared the cores, and then the CPU-time ratio is the fairer single-core comparison"
echo "# ns per particle-step: flowing spheres; crops (below 36k) are looser states than the replicas"
echo "#   (bench/README.md), so flatness is judged on the replicas"
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
