#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for tests of docs/CLUSTER.md's recipe (and for
# trying it by hand): munge, slurmctld and slurmd on 127.0.0.1 with a generated slurm.conf
# in DIR. Needs root and Debian's slurmctld, slurmd, slurm-client and munge packages.
#
#   scripts/slurm-local.sh start DIR   # prints the SLURM_CONF to export
#   scripts/slurm-local.sh stop DIR
set -euo pipefail
cmd=${1:?start|stop}
dir=$(mkdir -p "${2:?DIR}" && cd "$2" && pwd)
conf=$dir/slurm.conf
case $cmd in
start)
  mkdir -p "$dir/state" "$dir/spool"
  host=$(hostname -s)
  cat >"$conf" <<CONF
ClusterName=softsweep-test
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=${SLURMCTLD_PORT:-16817}
SlurmdPort=${SLURMD_PORT:-16818}
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  # munge: the packages' key, the daemon as the munge user.
  if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge && chown munge:munge /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
      (umask 077; dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 2>/dev/null)
      chown munge:munge /etc/munge/munge.key
    fi
    runuser -u munge -- /usr/sbin/munged
  fi
  munge -n | unmunge >/dev/null
  export SLURM_CONF=$conf
  slurmctld -f "$conf"
  slurmd -f "$conf"
  # Wait until the node takes jobs.
  for _ in $(seq 1 100); do
    if sinfo -h -o %t 2>/dev/null | grep -qx idle; then
      echo "$conf"
      exit 0
    fi
    sleep 0.2
  done
  echo "slurm-local: the node did not come up; logs in $dir" >&2
  tail -n 20 "$dir"/slurmctld.log "$dir"/slurmd.log >&2 || true
  exit 1
  ;;
stop)
  for d in slurmd slurmctld; do
    if [ -f "$dir/$d.pid" ]; then kill "$(cat "$dir/$d.pid")" 2>/dev/null || true; fi
  done
  for _ in $(seq 1 50); do
    alive=0
    for d in slurmd slurmctld; do
      if [ -f "$dir/$d.pid" ] && kill -0 "$(cat "$dir/$d.pid")" 2>/dev/null; then alive=1; fi
    done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  ;;
*)
  echo "usage: $0 start|stop DIR" >&2
  exit 2
  ;;
esac
