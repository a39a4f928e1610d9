#!/usr/bin/env bash
# slurm-local.sh start|stop|env DIR [--max-array-size N] — a private single-node Slurm cluster
# (munged + slurmctld + slurmd) living entirely in DIR, started by hand, without systemd
# (docs/slurm.md, "A Slurm on one machine", says why it is set up so). For the tests of
# `archsim sweep --slurm` and for trying the Slurm executor on one machine (docs/slurm.md).
#
#   start DIR   create DIR if needed, write DIR/slurm.conf and a fresh munge key, start the three
#               daemons, wait until `sinfo` shows the node idle (exit 1 with the daemons' log
#               tails when it does not within 60 s; nothing is left running then).
#               --max-array-size N sets MaxArraySize (default 1001, Slurm's own default).
#   stop DIR    cancel every job of this cluster, `scontrol shutdown`, stop munged; kills, by the
#               pids in DIR, whatever of these daemons is still alive after 20 s. Safe to run
#               twice or after a failed start.
#   env DIR     print `export SLURM_CONF=DIR/slurm.conf` (the client commands sbatch, squeue,
#               scontrol find the cluster through it; nothing else is needed).
#
# Runs as root (slurmd starts jobs as their user; this cluster runs root's jobs). The ports are
# chosen free at start, so several such clusters can run on one machine at once. Requires the
# Debian packages slurm-wlm and munge (scripts/install-deps.sh installs them).
set -euo pipefail

die() { echo "slurm-local: $*" >&2; exit 1; }
[[ $# -ge 2 ]] || die "usage: slurm-local.sh start|stop|env DIR [--max-array-size N]"
cmd=$1
D=$2
shift 2
max_array=1001
while [[ $# -gt 0 ]]; do
  case $1 in
    --max-array-size) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || die "--max-array-size takes a number >= 1"
                      max_array=$2; shift 2 ;;
    *) die "unknown option $1" ;;
  esac
done

abs_dir() { mkdir -p "$1" && (cd "$1" && pwd -P); }

# A TCP port nothing listens on (probed with bash's /dev/tcp; no ss/netstat needed), below the
# kernel's ephemeral range so that no outgoing connection can be holding it.
free_port() {
  local p tries=0 low=32768
  read -r low _ </proc/sys/net/ipv4/ip_local_port_range 2>/dev/null || true
  ((low > 11000)) || low=32768
  while ((tries++ < 200)); do
    p=$((10000 + RANDOM % (low - 10000)))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
      echo "$p"
      return 0
    fi
  done
  die "no free TCP port found"
}

pid_alive() { [[ -s $1 ]] && kill -0 "$(cat "$1" 2>/dev/null)" 2>/dev/null; }

stop_cluster() {
  local D=$1
  [[ -f $D/slurm.conf ]] || return 0
  export SLURM_CONF=$D/slurm.conf
  if pid_alive "$D/run/slurmctld.pid"; then
    # Every job here is this cluster's own: cancel them so no slurmstepd outlives the daemons.
    local jobs
    jobs=$(timeout 10 squeue -h -o %A 2>/dev/null || true)
    if [[ -n $jobs ]]; then
      # shellcheck disable=SC2086
      timeout 10 scancel $jobs 2>/dev/null || true
      for _ in $(seq 1 40); do
        [[ -z $(timeout 5 squeue -h -o %A 2>/dev/null || true) ]] && break
        sleep 0.5
      done
    fi
    timeout 10 scontrol shutdown >/dev/null 2>&1 || true
  fi
  for _ in $(seq 1 40); do
    pid_alive "$D/run/slurmctld.pid" || pid_alive "$D/run/slurmd.pid" || break
    sleep 0.5
  done
  for d in slurmd slurmctld; do
    if pid_alive "$D/run/$d.pid"; then
      echo "slurm-local: $d did not stop; killing pid $(cat "$D/run/$d.pid")" >&2
      kill -9 "$(cat "$D/run/$d.pid")" 2>/dev/null || true
    fi
  done
  if pid_alive "$D/run/munged.pid"; then
    munged -S "$D/munge/munge.sock" --stop >/dev/null 2>&1 || true
    for _ in $(seq 1 20); do pid_alive "$D/run/munged.pid" || break; sleep 0.25; done
    pid_alive "$D/run/munged.pid" && kill -9 "$(cat "$D/run/munged.pid")" 2>/dev/null || true
  fi
  return 0
}

case $cmd in
  env)
    D=$(abs_dir "$D")
    [[ -f $D/slurm.conf ]] || die "$D/slurm.conf does not exist (run start first)"
    echo "export SLURM_CONF=$D/slurm.conf"
    exit 0 ;;
  stop)
    [[ -d $D ]] || exit 0
    D=$(abs_dir "$D")
    stop_cluster "$D"
    exit 0 ;;
  start) ;;
  *) die "unknown command $cmd (start, stop or env)" ;;
esac

[[ $(id -u) -eq 0 ]] || die "start must run as root (slurmd runs jobs as their submitting user)"
for b in munged slurmctld slurmd sinfo scontrol; do
  command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin:/sbin
  command -v "$b" >/dev/null 2>&1 || die "$b not found: install slurm-wlm and munge (scripts/install-deps.sh)"
done
D=$(abs_dir "$D")
chmod 700 "$D"
if [[ -f $D/slurm.conf ]] && pid_alive "$D/run/slurmctld.pid"; then
  die "a cluster is already running in $D (stop it first)"
fi
stop_cluster "$D" # the remains of an earlier start
rm -rf "$D/munge" "$D/state" "$D/spool" "$D/run" "$D/log"
mkdir -p "$D/munge" "$D/state" "$D/spool" "$D/run" "$D/log"
chmod 700 "$D/munge"

# munge: a private key (mode 400 in a 700 directory) and socket.
head -c 1024 /dev/urandom >"$D/munge/munge.key"
chmod 400 "$D/munge/munge.key"
munged --force -S "$D/munge/munge.sock" --key-file="$D/munge/munge.key" \
  --pid-file="$D/run/munged.pid" --log-file="$D/log/munged.log" --seed-file="$D/munge/munged.seed" ||
  { cat "$D/log/munged.log" >&2 2>/dev/null || true; die "munged did not start"; }

host=$(hostname -s)
write_conf() {
  local ctld_port=$1 slurmd_port=$2
  cat >"$D/slurm.conf" <<EOF
# A private single-node cluster written by scripts/slurm-local.sh; everything lives in $D.
ClusterName=archsimlocal
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$D/munge/munge.sock
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
ReturnToService=2
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MaxArraySize=$max_array
KillWait=5
MinJobAge=600
InactiveLimit=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES OverSubscribe=YES MaxTime=INFINITE State=UP
EOF
}
export SLURM_CONF=$D/slurm.conf

logs_tail() {
  for f in slurmctld slurmd munged; do
    [[ -f $D/log/$f.log ]] && { echo "--- $D/log/$f.log (tail)" >&2; tail -n 15 "$D/log/$f.log" >&2; }
  done
  return 0
}
fail_start() {
  echo "slurm-local: $*" >&2
  logs_tail
  stop_cluster "$D"
  exit 1
}
# Stop slurmctld and slurmd of a failed attempt (munged stays).
stop_slurm() {
  local d
  for d in slurmd slurmctld; do
    pid_alive "$D/run/$d.pid" && kill "$(cat "$D/run/$d.pid" 2>/dev/null)" 2>/dev/null
  done
  for _ in $(seq 1 20); do
    pid_alive "$D/run/slurmctld.pid" || pid_alive "$D/run/slurmd.pid" || break
    sleep 0.25
  done
  for d in slurmd slurmctld; do
    pid_alive "$D/run/$d.pid" && kill -9 "$(cat "$D/run/$d.pid" 2>/dev/null)" 2>/dev/null
    rm -f "$D/run/$d.pid"
  done
  rm -rf "$D/state" "$D/spool"
  mkdir -p "$D/state" "$D/spool"
}
# The ports are free when chosen, but another program may take one before the daemons bind it:
# a daemon that dies at start-up is retried on new ports (three attempts).
state=""
for attempt in 1 2 3; do
  ctld_port=$(free_port)
  slurmd_port=$(free_port)
  [[ $slurmd_port != "$ctld_port" ]] || slurmd_port=$((ctld_port + 1))
  write_conf "$ctld_port" "$slurmd_port"
  slurmctld -f "$D/slurm.conf" || fail_start "slurmctld did not start"
  slurmd -f "$D/slurm.conf" || fail_start "slurmd did not start"
  for _ in $(seq 1 120); do
    state=$(timeout 5 sinfo -h -o %T 2>/dev/null || true)
    if [[ $state == idle* ]]; then
      echo "slurm-local: node $host idle (slurmctld port $ctld_port); export SLURM_CONF=$D/slurm.conf"
      exit 0
    fi
    sleep 0.5
    { pid_alive "$D/run/slurmctld.pid" && pid_alive "$D/run/slurmd.pid"; } || break
  done
  if pid_alive "$D/run/slurmctld.pid" && pid_alive "$D/run/slurmd.pid"; then
    break # both up and the node never idle: not a port problem
  fi
  echo "slurm-local: attempt $attempt: a daemon died at start-up (ports $ctld_port, $slurmd_port); retrying" >&2
  logs_tail
  stop_slurm
done
fail_start "node not idle (sinfo: ${state:-no answer})"
