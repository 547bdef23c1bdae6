#!/usr/bin/env bash
# A single-node SLURM on this machine (for the campaign's SLURM array test and for trying the
# SLURM launcher): installs Debian's slurm-wlm + munge if missing (needs root and apt), writes
# a minimal /etc/slurm/slurm.conf naming this host as controller and only compute node, and
# starts munged, slurmctld and slurmd. Two partitions: `debug` (default, long batch work such as
# a campaign's array), which may use as many CPUs as the machine has, and `express` (short
# jobs, at most an hour), which has two CPUs more: the node is declared with nproc + 2 CPUs
# (SlurmdParameters=config_overrides), so express jobs start at once beside a campaign that
# fills the machine (the kernel shares the cores) instead of queueing behind it; the test
# suite submits there. Idempotent:
# daemons already running are left alone, and it returns once `sinfo` shows the node up.
# Exit status 0 = SLURM usable.
set -euo pipefail

log() { echo "start_slurm: $*" >&2; }
need_root() { [ "$(id -u)" = 0 ] || { log "must run as root to $1"; exit 1; }; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  need_root "install slurm-wlm and munge"
  log "installing slurm-wlm munge (apt-get)"
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/MemTotal/ {print int($2/1024*0.9)}' /proc/meminfo)
CONF=/etc/slurm/slurm.conf
WANT=$(cat <<EOF
# written by dustagg scripts/start_slurm.sh: single-node test cluster
ClusterName=dustagg
SlurmctldHost=${HOST}
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmUser=root
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
MpiDefault=none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobCompType=jobcomp/none
InactiveLimit=0
KillWait=5
MinJobAge=300
SlurmctldTimeout=30
SlurmdTimeout=30
Waittime=0
MaxArraySize=10001
NodeName=${HOST} CPUs=$((CPUS + 2)) RealMemory=${MEM} State=UNKNOWN
PartitionName=debug Nodes=${HOST} Default=YES MaxTime=INFINITE State=UP MaxCPUsPerNode=${CPUS}
PartitionName=express Nodes=${HOST} Default=NO MaxTime=01:00:00 State=UP PriorityTier=10
EOF
)
if [ ! -f "$CONF" ] || [ "$(cat "$CONF")" != "$WANT" ]; then
  need_root "write $CONF"
  mkdir -p /etc/slurm
  printf '%s\n' "$WANT" > "$CONF.tmp" && mv "$CONF.tmp" "$CONF"
  log "wrote $CONF (host $HOST, $CPUS CPUs)"
  RECONF=1
fi
mkdir -p /var/spool/slurmd /var/spool/slurmctld /var/log/slurm /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  need_root "create the munge key"
  if command -v mungekey >/dev/null; then mungekey --create --force >/dev/null 2>&1 || true; fi
  [ -s /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge 2>/dev/null || true
chmod 0700 /etc/munge; chmod 0400 /etc/munge/munge.key

running() {  # a daemon runs if the pid in its pid file is alive
  case "$1" in munged) f=/run/munge/munged.pid ;; *) f=/run/$1.pid ;; esac
  [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null
}
if ! running munged; then
  log "starting munged"
  runuser -u munge -- /usr/sbin/munged --force 2>/dev/null || /usr/sbin/munged --force
fi
if [ "${RECONF:-0}" = 1 ]; then
  # a changed configuration: restart the slurm daemons that run with the old one
  # (by the pid each daemon wrote, not by name)
  for d in slurmctld slurmd; do
    if [ -s /run/$d.pid ] && kill -0 "$(cat /run/$d.pid)" 2>/dev/null; then
      kill "$(cat /run/$d.pid)"; sleep 1
    fi
  done
fi
running slurmctld || { log "starting slurmctld"; /usr/sbin/slurmctld; }
running slurmd || { log "starting slurmd"; /usr/sbin/slurmd; }

for i in $(seq 1 60); do
  state=$(sinfo -h -n "$HOST" -o '%T' 2>/dev/null | head -1 || true)
  case "$state" in
    idle*|mixed*|allocated*) log "node $HOST is $state"; exit 0 ;;
    down*|drain*) scontrol update nodename="$HOST" state=resume >/dev/null 2>&1 || true ;;
  esac
  sleep 1
done
log "SLURM did not come up (sinfo: '${state:-none}'); see /var/log/slurm/*.log"
exit 1
