#!/usr/bin/env bash
# Start (or stop) a one-node Slurm on this machine for the sweep tests: Debian's slurm-wlm and
# munge, configured for localhost, no cgroups, state under $SLURM_TEST_DIR (default
# /tmp/pedalopt-slurm). Needs root (slurmd runs jobs as their submitter).
#
#   scripts/slurm-local.sh start    install if missing, configure, start munged, slurmctld, slurmd
#   scripts/slurm-local.sh stop     stop the daemons
#   scripts/slurm-local.sh env      print the export line for SLURM_CONF
#
# After `start`, `export SLURM_CONF=$SLURM_TEST_DIR/slurm.conf` makes sbatch/squeue use it.
set -euo pipefail
dir=${SLURM_TEST_DIR:-/tmp/pedalopt-slurm}
conf=$dir/slurm.conf

need_root() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "scripts/slurm-local.sh: $1 needs root (slurmd starts jobs as their submitter)" >&2
    exit 2
  fi
}

install() {
  if command -v slurmctld >/dev/null && command -v munged >/dev/null; then
    return
  fi
  need_root "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 || {
    apt-get update -q >/dev/null
    apt-get install -y -q slurm-wlm munge >/dev/null
  }
}

configure() {
  mkdir -p "$dir/spool" "$dir/state" "$dir/log"
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  # slurmd refuses a node with more memory configured than it has: stay below it.
  mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
  cat > "$conf" <<CONF
# One-node Slurm for pedalopt's sweep tests (scripts/slurm-local.sh); not for production.
ClusterName=pedalopt-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  # slurmd reads cgroup.conf only with cgroup plugins; none are configured.
}

start_munge() {
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  fi
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  if ! pgrep -x munged >/dev/null; then
    if id munge >/dev/null 2>&1; then
      su -s /bin/sh munge -c "/usr/sbin/munged --force" || /usr/sbin/munged --force
    else
      /usr/sbin/munged --force
    fi
  fi
}

start() {
  need_root "starting slurmd"
  install
  configure
  start_munge
  export SLURM_CONF=$conf
  pkill -x slurmctld 2>/dev/null || true
  pkill -x slurmd 2>/dev/null || true
  sleep 1
  slurmctld -c -f "$conf"
  slurmd -c -f "$conf"
  # Wait until the node is up.
  for _ in $(seq 1 60); do
    if sinfo -h -o '%T' 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'; then
      echo "slurm up: $(sinfo -h -o '%P %D %T %c')"
      echo "export SLURM_CONF=$conf"
      return
    fi
    sleep 1
  done
  echo "scripts/slurm-local.sh: the node did not come up; logs in $dir/log" >&2
  tail -20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
  exit 1
}

stop() {
  pkill -x slurmd 2>/dev/null || true
  pkill -x slurmctld 2>/dev/null || true
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  env) echo "export SLURM_CONF=$conf" ;;
  *) echo "usage: scripts/slurm-local.sh start|stop|env" >&2; exit 2 ;;
esac
