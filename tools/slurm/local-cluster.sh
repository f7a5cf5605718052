#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the real-Slurm test and the benchmarks of
# tools/slurm/README.md: Debian's slurm-wlm (22.05) and munge, no systemd, the three daemons started in
# the background and stopped by their PIDs.
#
#   tools/slurm/local-cluster.sh up      # start munged, slurmctld, slurmd (as root); waits until the node is idle
#   tools/slurm/local-cluster.sh down    # stop them (by the PIDs recorded at `up`)
#   tools/slurm/local-cluster.sh status  # what runs
#
# Needs root and the packages: apt-get install -y slurm-wlm munge. It writes /etc/slurm/slurm.conf
# (the previous one, if any, is kept as slurm.conf.before-gearsfd) and creates a munge key when there
# is none. PIDs: /run/gearsfd-slurm/*.pid.
set -euo pipefail

state=/run/gearsfd-slurm
conf=/etc/slurm/slurm.conf

die() { echo "local-cluster: $*" >&2; exit 1; }

alive() { [ -f "$state/$1.pid" ] && kill -0 "$(cat "$state/$1.pid")" 2>/dev/null; }

write_conf() {
  local cpus mem
  cpus=$(nproc)
  # RealMemory in MB, a little below the physical memory (slurmd refuses a node that claims more)
  mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
  mkdir -p /etc/slurm
  if [ -f "$conf" ] && ! grep -q '^# gearsfd local cluster' "$conf"; then
    cp "$conf" "$conf.before-gearsfd"
  fi
  cat > "$conf" <<CONF
# gearsfd local cluster (tools/slurm/local-cluster.sh): one node, no accounting, no cgroups.
ClusterName=gearsfd-local
SlurmctldHost=localhost
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmUser=slurm
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SchedulerType=sched/backfill
MinJobAge=300
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
}

up() {
  [ "$(id -u)" -eq 0 ] || die "run as root"
  for b in /usr/sbin/munged /usr/sbin/slurmctld /usr/sbin/slurmd mungekey; do
    command -v "$b" >/dev/null || die "$b not found: apt-get install -y slurm-wlm munge"
  done
  if alive slurmctld && alive slurmd && alive munged; then
    echo "local-cluster: already up"
    return 0
  fi
  down quiet || true
  mkdir -p "$state" /run/munge /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /var/log/munge /var/lib/munge /etc/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge
  chmod 0755 /run/munge
  chown slurm:slurm /var/spool/slurmctld /var/log/slurm "$state"
  chmod 0775 "$state"
  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
  fi
  write_conf
  runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/munged.pid
  for _ in $(seq 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
  cp /run/munge/munged.pid "$state/munged.pid"
  # slurmctld drops to SlurmUser; -i ignores state left by an earlier cluster
  /usr/sbin/slurmctld -i
  /usr/sbin/slurmd -N localhost
  for _ in $(seq 100); do
    if sinfo -h -N -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
      echo "local-cluster: up ($(nproc) CPUs, partition local)"
      return 0
    fi
    sleep 0.2
  done
  scontrol update nodename=localhost state=resume 2>/dev/null || true
  sinfo -h -N -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)' || die "the node did not come up: see /var/log/slurm/"
  echo "local-cluster: up"
}

down() {
  local name pid
  for name in slurmd slurmctld munged; do
    if [ -f "$state/$name.pid" ]; then
      pid=$(cat "$state/$name.pid")
      if kill -0 "$pid" 2>/dev/null; then
        kill "$pid"
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
      fi
      rm -f "$state/$name.pid"
    fi
  done
  [ "${1:-}" = quiet ] || echo "local-cluster: down"
}

status() {
  local name
  for name in munged slurmctld slurmd; do
    if alive "$name"; then echo "$name: running (pid $(cat "$state/$name.pid"))"; else echo "$name: not running"; fi
  done
  alive slurmctld && sinfo || true
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  status) status ;;
  *) echo "usage: $0 up|down|status" >&2; exit 2 ;;
esac
