#!/usr/bin/env bash
# A private single-node Slurm for the tests: its own munged (own socket and
# key), slurmctld and slurmd on their own ports, every file under DIR, no
# systemd. Needs root (slurmd runs jobs as their user) and Debian's
# slurmctld, slurmd, slurm-client and munge packages.
#
#   private_slurm.sh start DIR PORT    # slurmctld on PORT, slurmd on PORT+1
#   private_slurm.sh stop DIR          # everything, then DIR is left for reading
#   private_slurm.sh kill-ctld DIR | start-ctld DIR | kill-slurmd DIR | start-slurmd DIR
#   private_slurm.sh resume-node DIR  # what an admin does to a node left DRAIN
#
# Clients use it with SLURM_CONF=DIR/slurm.conf.
set -euo pipefail

cmd=${1:?usage: private_slurm.sh start|stop|kill-ctld|start-ctld|kill-slurmd|start-slurmd DIR [PORT]}
dir=${2:?DIR missing}
export SLURM_CONF=$dir/slurm.conf

pid_of() { [[ -s $dir/$1.pid ]] && cat "$dir/$1.pid" || true; }
alive() {  # a zombie (reaped late when PID 1 is not an init) counts as dead
  local pid=$1 state
  [[ -n $pid ]] || return 1
  state=$(ps -o stat= -p "$pid" 2> /dev/null || true)
  [[ -n $state && $state != Z* ]]
}
kill_daemon() {  # signal pidfile-name
  local pid
  pid=$(pid_of "$2")
  if alive "$pid"; then
    kill "-$1" "$pid" 2> /dev/null || true
    for _ in $(seq 100); do alive "$pid" || break; sleep 0.05; done
  fi
  rm -f "$dir/$2.pid"
}
wait_idle() {
  for _ in $(seq 200); do
    state=$(sinfo --noheader --format=%T 2> /dev/null || true)
    case $state in idle* | mixed* | allocated*) return 0 ;; esac
    sleep 0.05
  done
  echo "private_slurm: the node did not come up: $(sinfo 2>&1 | tail -2)" >&2
  tail -5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  return 1
}
start_ctld() { slurmctld -f "$SLURM_CONF" "$@"; }
start_slurmd() { slurmd -f "$SLURM_CONF" -N localhost; }

case $cmd in
start)
  port=${3:?PORT missing}
  mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
  chmod 0700 "$dir" "$dir/munge"
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$dir/munge/munge.key"
  munged --force --socket="$dir/munge/socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/seed"
  node=$(slurmd -C | head -1 | sed -e 's/^NodeName=[^ ]*/NodeName=localhost NodeAddr=127.0.0.1/' -e 's/ *UpTime.*//')
  cat > "$SLURM_CONF" << CONF
ClusterName=chutetest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0
EnforcePartLimits=ALL
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
KillWait=10
MpiDefault=none
$node
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
  start_ctld -c
  start_slurmd
  wait_idle
  ;;
stop)
  scontrol shutdown > /dev/null 2>&1 || true
  kill_daemon TERM slurmd
  kill_daemon TERM slurmctld
  kill_daemon KILL slurmd
  kill_daemon KILL slurmctld
  kill_daemon TERM munged
  ;;
kill-ctld) kill_daemon KILL slurmctld ;;
start-ctld) start_ctld && wait_idle ;;
kill-slurmd) kill_daemon KILL slurmd ;;
start-slurmd) start_slurmd && wait_idle ;;
resume-node)
  if sinfo --noheader --format=%T | grep -q drain; then
    scontrol update NodeName=localhost State=RESUME
  fi
  ;;
*) echo "private_slurm: unknown command $cmd" >&2; exit 2 ;;
esac
