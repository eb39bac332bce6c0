#!/usr/bin/env bash
# Starts a single-node Slurm cluster on this machine, for the test suite's
# real-engine test and for trying the job-array template by hand. Two modes:
#
#     sudo deploy/slurm/local-cluster.sh [start]     # system-wide (idempotent)
#     sudo deploy/slurm/local-cluster.sh stop
#
#     deploy/slurm/local-cluster.sh start --dir DIR  # private, as any user
#     deploy/slurm/local-cluster.sh stop --dir DIR   # (idempotent)
#
# System-wide: as root, in the places Slurm's commands look by default
# (/etc/slurm/slurm.conf, /etc/munge, /run/munge, ports 6817/6818).
#
# Private: everything (slurm.conf, munge key and socket, pid files, logs, state)
# is under DIR and the daemons run as the calling user on two free ports, so it
# needs no root and runs beside a system-wide cluster or other private ones. Once
# the node takes jobs, start prints one line, `SLURM_CONF=DIR/slurm.conf`, to set
# for sinfo/sbatch; if it fails, it stops what it started. Only the calling user
# can submit (a non-root slurmd cannot run other users' jobs). stop cancels the
# cluster's jobs and ends its daemons.
#
# Needs Debian's slurm-wlm and munge (`apt-get install slurm-wlm munge`), and python3
# for --dir. The configuration is the smallest that works on a plain VM or container:
# no cgroups (proctrack/linuxproc, task/none), no accounting, one node with this
# machine's CPUs and memory, one partition "batch".
set -euo pipefail

usage="usage: local-cluster.sh [start|stop] [--dir DIR]"
cmd=start
dir=
while [ $# -gt 0 ]; do
  case $1 in
    start | stop) cmd=$1 ;;
    --dir) dir=${2:?$usage}; shift ;;
    --dir=*) dir=${1#--dir=} ;;
    -h | --help) echo "$usage"; exit 0 ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
  shift
done

say() { echo "local-cluster: $*" >&2; }

host=$(hostname -s)
if [ -z "$dir" ]; then
  conf=/etc/slurm/slurm.conf
  munge_dir=/run/munge
  munge_key=/etc/munge/munge.key
  munge_log=/var/log/munge/munged.log
  munge_seed=/var/lib/munge/munged.seed
  state=/var/spool/slurmctld
  spool=/var/spool/slurmd
  run=/run/slurm
  logs=/var/log/slurm
  user=root
  ctld_port=6817
  slurmd_port=6818
  ctld_host=$host
  node_addr=$host
else
  case $dir in
    *[[:space:]]*) say "DIR must not contain blanks (slurm.conf cannot quote them): $dir"; exit 2 ;;
  esac
  if [ "$cmd" = stop ] && [ ! -d "$dir" ]; then exit 0; fi
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd -P)
  conf=$dir/slurm.conf
  munge_dir=$dir/munge
  munge_key=$munge_dir/munge.key
  munge_log=$munge_dir/munged.log
  munge_seed=$munge_dir/munged.seed
  state=$dir/spool/slurmctld
  spool=$dir/spool/slurmd
  run=$dir/run
  logs=$dir/log
  user=$(id -un)
  ctld_port=
  slurmd_port=
  # Loopback addresses: no name resolution needed.
  ctld_host="$host(127.0.0.1)"
  node_addr=127.0.0.1
fi
munge_socket=$munge_dir/munge.socket.2
munge_pid=$munge_dir/munged.pid
ctld_pid=$run/slurmctld.pid
slurmd_pid=$run/slurmd.pid

# The pid in PIDFILE if it is still that daemon (and, with --dir, this DIR's one,
# in case the pid was reused).
daemon_pid() { # NAME PIDFILE
  local pid
  pid=$(cat "$2" 2>/dev/null) || return 1
  [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] || return 1
  if [ -n "$dir" ]; then
    tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -qF "$dir/" || return 1
  fi
  echo "$pid"
}

stop_daemons() {
  local pids=() pid name pidfile
  # Job steps outlive slurmd; cancel them while the controller still answers.
  if [ -n "$dir" ] && daemon_pid slurmctld "$ctld_pid" >/dev/null; then
    SLURM_CONF=$conf timeout 10 scancel --partition=batch 2>/dev/null || true
    for _ in $(seq 1 20); do
      [ -z "$(SLURM_CONF=$conf timeout 5 squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  for name in slurmd:"$slurmd_pid" slurmctld:"$ctld_pid" munged:"$munge_pid"; do
    pidfile=${name#*:}
    if pid=$(daemon_pid "${name%%:*}" "$pidfile"); then
      kill "$pid" 2>/dev/null || true
      pids+=("$pid")
    fi
  done
  for step in $(seq 1 100); do
    local alive=()
    for pid in ${pids[@]+"${pids[@]}"}; do
      [ -d "/proc/$pid" ] && alive+=("$pid")
    done
    pids=(${alive[@]+"${alive[@]}"})
    [ ${#pids[@]} = 0 ] && break
    # After 10 s a daemon that ignores SIGTERM gets SIGKILL.
    if [ "$step" = 50 ]; then kill -KILL "${pids[@]}" 2>/dev/null || true; fi
    sleep 0.2
  done
  if [ ${#pids[@]} != 0 ]; then
    say "could not stop pid(s) ${pids[*]}"
    return 1
  fi
  if [ -n "$dir" ]; then
    rm -f "$slurmd_pid" "$ctld_pid" "$munge_pid"
  fi
}

# The one slurm.conf of both modes.
write_conf() {
  cat >"$conf" <<CONF
ClusterName=local
SlurmctldHost=$ctld_host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
StateSaveLocation=$state
SlurmdSpoolDir=$spool
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
NodeName=$host NodeAddr=$node_addr CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=batch Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
}

if [ "$cmd" = stop ]; then
  stop_daemons
  exit 0
fi

tools=(munged mungekey slurmctld slurmd sbatch sinfo)
if [ -n "$dir" ]; then tools+=(munge unmunge scancel squeue python3); fi
for tool in "${tools[@]}"; do
  command -v "$tool" >/dev/null || {
    say "$tool is missing: apt-get install slurm-wlm munge python3"
    exit 1
  }
done
if [ -z "$dir" ] && [ "$(id -u)" != 0 ]; then
  say "run as root (it starts munged, slurmctld and slurmd), or use --dir DIR"
  exit 1
fi
if [ ${#munge_socket} -ge 108 ]; then
  say "DIR is too long for a Unix socket path: $munge_socket"
  exit 2
fi

cpus=$(nproc)
# Slurm wants RealMemory in MiB, a little below the total so the node is not drained.
mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 256))

if [ -n "$dir" ]; then
  for d in slurmd:"$slurmd_pid" slurmctld:"$ctld_pid" munged:"$munge_pid"; do
    if pid=$(daemon_pid "${d%%:*}" "${d#*:}"); then
      say "${d%%:*} of $dir is already running (pid $pid): stop --dir $dir first"
      exit 1
    fi
  done
  # Two ports free now, below Linux's ephemeral range so that no outgoing
  # connection takes them before the daemons bind them.
  read -r ctld_port slurmd_port < <(python3 - <<'PY'
import random, socket
held = []
while len(held) < 2:
    s = socket.socket()
    try:
        s.bind(("", random.randint(20000, 32000)))
        held.append(s)
    except OSError:
        s.close()
print(*(s.getsockname()[1] for s in held))
PY
  )
  mkdir -p "$munge_dir" "$state" "$spool" "$run" "$logs"
  # The munge key is the cluster's only secret.
  chmod 0700 "$munge_dir"
  # From here on, a failure stops what this run started.
  trap 'stop_daemons || true' EXIT
fi

fail() { # WHAT LOG
  say "$1"
  if [ -s "$2" ]; then
    say "last lines of $2:"
    tail -n 20 "$2" >&2
  fi
  exit 1
}

# munge: a key and the daemon.
if [ ! -s "$munge_key" ]; then
  mungekey --create --keyfile "$munge_key"
fi
if [ -z "$dir" ]; then
  chown munge:munge "$munge_key"
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
fi
chmod 0400 "$munge_key"
if [ -z "$dir" ]; then
  daemon_pid munged "$munge_pid" >/dev/null || runuser -u munge -- munged --force
else
  munged --force --socket="$munge_socket" --key-file="$munge_key" \
    --pid-file="$munge_pid" --log-file="$munge_log" --seed-file="$munge_seed" \
    </dev/null >>"$munge_log" 2>&1 || fail "munged did not start" "$munge_log"
  munge_ok() { munge -n -S "$munge_socket" 2>/dev/null | unmunge -S "$munge_socket" >/dev/null 2>&1; }
  for _ in $(seq 1 50); do
    munge_ok && break
    sleep 0.1
  done
  munge_ok || fail "munged does not answer on $munge_socket" "$munge_log"
fi

mkdir -p "$(dirname "$conf")" "$state" "$spool" "$logs" "$run"
write_conf
export SLURM_CONF=$conf

# With --dir the daemons get none of our pipes: a caller reading our output to its
# end would otherwise wait for them.
if [ -z "$dir" ]; then
  daemon_pid slurmctld "$ctld_pid" >/dev/null || slurmctld
  daemon_pid slurmd "$slurmd_pid" >/dev/null || slurmd
else
  slurmctld -f "$conf" </dev/null >>"$logs/slurmctld.log" 2>&1 ||
    fail "slurmctld did not start" "$logs/slurmctld.log"
  slurmd -f "$conf" </dev/null >>"$logs/slurmd.log" 2>&1 ||
    fail "slurmd did not start" "$logs/slurmd.log"
fi

# Wait until the node takes jobs.
started=$SECONDS
state_now=
while [ $((SECONDS - started)) -lt 30 ]; do
  state_now=$(timeout 5 sinfo -h -n "$host" -o %t 2>/dev/null || true)
  case "$state_now" in
    idle* | mix* | alloc*)
      say "node $host is $state_now"
      if [ -n "$dir" ]; then
        trap - EXIT
        echo "SLURM_CONF=$conf"
      fi
      exit 0
      ;;
  esac
  if [ -n "$dir" ]; then
    # A daemon writes its pid file a moment after it forks; one that dies says why in its log.
    for d in slurmctld:"$ctld_pid" slurmd:"$slurmd_pid"; do
      if [ -s "${d#*:}" ] || [ $((SECONDS - started)) -ge 5 ]; then
        daemon_pid "${d%%:*}" "${d#*:}" >/dev/null ||
          fail "${d%%:*} is not running" "$logs/${d%%:*}.log"
      fi
    done
  fi
  sleep 0.5
done
fail "the node did not come up within 30 s (sinfo says: ${state_now:-nothing})" "$logs/slurmd.log"
