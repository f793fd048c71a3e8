#!/usr/bin/env bash
# Bring up a one-node Slurm cluster on this Debian machine, for checking
# farm/slurm/pathspace-array.sh (tests/python/test_pipeline.py -k slurm, PATHSPACE_SLURM=1).
#
# Run as root. Idempotent: installs what is missing, keeps an existing munge key, rewrites
# /etc/slurm/slurm.conf, and starts munged/slurmctld/slurmd only when they are not running.
# Needs no systemd (daemons are started by hand). No cgroups, no accounting database.
#
#   sudo tools/slurm/one-node-cluster.sh          # set up and start
#   sudo tools/slurm/one-node-cluster.sh stop     # stop slurmd and slurmctld (munged stays)
#
# Then: PATHSPACE_SLURM=1 python -m pytest -q tests/python/test_pipeline.py -k slurm -rs
set -euo pipefail

[[ $(id -u) -eq 0 ]] || { echo "run as root" >&2; exit 1; }
host=$(hostname -s)
cpus=$(nproc)

stop_pidfile() {  # stop the daemon whose pid is in $1, if it runs
  local pid
  if [[ -f $1 ]] && pid=$(cat "$1") && kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -f "$1"
}

if [[ ${1:-} == stop ]]; then
  stop_pidfile /run/slurmd.pid
  stop_pidfile /run/slurmctld.pid
  exit 0
fi

# 1. Packages.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge
fi

# 2. Munge: a key, then the daemon (as the munge user).
install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 0755 /run/munge
if [[ ! -s /etc/munge/munge.key ]]; then
  if command -v mungekey >/dev/null; then mungekey --create --force; else create-munge-key -f; fi
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged --force
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n | unmunge >/dev/null  # fails the script if munge still does not work

# 3. slurm.conf for one node named after this host; everything runs as root.
install -d -m 0755 /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat >/etc/slurm/slurm.conf <<EOF
# Written by tools/slurm/one-node-cluster.sh
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# Keep finished jobs visible to sacct/scontrol for a while (sacct reads the job completion log).
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.log
MinJobAge=600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

# 4. Daemons, unless already running (they daemonise and write their pid files).
running() { [[ -f $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }
running /run/slurmctld.pid || slurmctld
running /run/slurmd.pid || slurmd

# 5. Wait for the node to come up idle, then smoke-test.
for _ in $(seq 60); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  [[ $state == idle* ]] && break
  sleep 0.5
done
sinfo
[[ $state == idle* ]] || { echo "node $host is '$state', not idle; see /var/log/slurm" >&2; exit 1; }
srun -N1 hostname
