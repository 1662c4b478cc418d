#!/usr/bin/env bash
# A real single-node Slurm on localhost, for running the trade space through Snakemake's SLURM
# executor plugin (profiles/slurm/). Installs Debian's slurm-wlm and munge, writes a minimal
# configuration for this machine (one node, every core, no cgroups, no accounting database) and
# starts munged, slurmctld and slurmd directly, without systemd. Idempotent: a second call finds the
# daemons up and only checks them. Needs root (apt-get and the daemons).
#
#   bash .ci/slurm/setup.sh          # install, configure, start; prints `sinfo` when the node is idle
#   bash .ci/slurm/setup.sh stop     # stop the three daemons started here
set -euo pipefail

CONF=/etc/slurm/slurm.conf
STATE=/var/lib/slurm
RUN=/run/slurm
HOST=$(hostname -s)

stop() {   # stop "$@" pid files' daemons (default: slurmd, slurmctld and munged)
  local files=("$@")
  [ ${#files[@]} -gt 0 ] || files=("$RUN/slurmd.pid" "$RUN/slurmctld.pid" /run/munge/munged.pid)
  for pidfile in "${files[@]}"; do
    if [ -s "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
      kill "$(cat "$pidfile")" && echo "stopped $(basename "$pidfile" .pid)"
    fi
  done
}

if [ "${1:-}" = stop ]; then stop; exit 0; fi
[ "$(id -u)" = 0 ] || { echo "setup.sh: needs root (apt-get, munged, slurmctld, slurmd)"; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge
fi

# munge: the package's post-install made /etc/munge/munge.key; make one if it did not.
if [ ! -s /etc/munge/munge.key ]; then
  mungekey --create --keyfile=/etc/munge/munge.key
  chown munge:munge /etc/munge/munge.key && chmod 600 /etc/munge/munge.key
fi
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! munge -n </dev/null >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge -n </dev/null >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n </dev/null | unmunge >/dev/null

# slurm.conf for this one machine: all cores, 80 % of its memory, partition "short" (the profile's).
cpus=$(nproc)
mem_mb=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.8}' /proc/meminfo)
mkdir -p "$STATE/slurmctld" "$STATE/slurmd" "$RUN" /var/log/slurm
chown -R slurm:slurm "$STATE/slurmctld" /var/log/slurm
cat > "$CONF.new" <<CONFEOF
# Written by .ci/slurm/setup.sh: one node ($HOST) on localhost, no accounting database.
ClusterName=fwav
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
ReturnToService=2
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmdSpoolDir=$STATE/slurmd
StateSaveLocation=$STATE/slurmctld
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
MinJobAge=600
InactiveLimit=0
KillWait=10
Waittime=0
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=short Nodes=$HOST Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONFEOF
if ! cmp -s "$CONF.new" "$CONF" 2>/dev/null; then
  mv "$CONF.new" "$CONF"
  stop "$RUN/slurmd.pid" "$RUN/slurmctld.pid" >/dev/null 2>&1 || true   # new configuration
  sleep 1
else
  rm -f "$CONF.new"
fi

if ! { [ -s "$RUN/slurmctld.pid" ] && kill -0 "$(cat "$RUN/slurmctld.pid")" 2>/dev/null; }; then
  /usr/sbin/slurmctld -i
fi
if ! { [ -s "$RUN/slurmd.pid" ] && kill -0 "$(cat "$RUN/slurmd.pid")" 2>/dev/null; }; then
  /usr/sbin/slurmd
fi
for _ in $(seq 60); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1 || true)
  case "$state" in idle|mixed|allocated) break ;; esac
  sleep 1
done
scontrol update NodeName="$HOST" State=RESUME >/dev/null 2>&1 || true
sinfo
state=$(sinfo -h -N -o '%T' | head -1)
case "$state" in idle*|mixed*|allocated*) echo "slurm: node $HOST is $state" ;;
  *) echo "slurm: node $HOST is '$state' (expected idle); see /var/log/slurm/"; exit 1 ;; esac
