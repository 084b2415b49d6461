# A throwaway one-node Slurm cluster on the loopback address, for the farm
# test and tests/farm/measure_cluster.sh. Source it (bash), then:
#   cluster_start DIR   -> 0, or 77 with the reason on stderr when the
#                          daemons cannot start (not root, no Slurm, ...)
#   cluster_stop        -> stops every daemon cluster_start started, by pid
# After cluster_start, SLURM_CONF points at DIR/slurm.conf, so sbatch,
# squeue and scontrol talk to this cluster only. munged runs with its own
# key, socket, pid and log in DIR, never touching a system munge; slurmctld
# and slurmd take unprivileged ports found free at run time.

cluster_pids=""
cluster_ports=""

cluster_skip() {
  echo "skipping this test: $*" >&2
  return 77
}

# A TCP port on 127.0.0.1 that nothing listens on (bash's /dev/tcp).
free_port() {
  local p
  for _ in $(seq 200); do
    p=$(( 20000 + RANDOM % 40000 ))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
      case " $cluster_ports " in *" $p "*) continue ;; esac
      cluster_ports="$cluster_ports $p"
      echo "$p"
      return 0
    fi
  done
  return 1
}

wait_for_file() {  # FILE SECONDS
  local n=0
  while [ ! -s "$1" ] && [ "$n" -lt $(( $2 * 10 )) ]; do sleep 0.1; n=$(( n + 1 )); done
  [ -s "$1" ]
}

cluster_start() {
  local d="$1"
  [ "$(id -u)" = 0 ] || { cluster_skip "the Slurm daemons need root (slurmd runs jobs as their user)"; return 77; }
  for b in munged slurmctld slurmd sbatch scontrol squeue; do
    command -v "$b" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin"
    command -v "$b" >/dev/null 2>&1 || { cluster_skip "$b is not installed (Debian packages slurm-wlm and munge)"; return 77; }
  done
  mkdir -p "$d/munge" "$d/state" "$d/spool"
  chmod 0700 "$d/munge"
  dd if=/dev/urandom of="$d/munge/munge.key" bs=1024 count=1 2>/dev/null
  chmod 0400 "$d/munge/munge.key"
  # --force: the temporary folder's parents (/tmp) are writable by all,
  # which munged otherwise refuses for its socket.
  munged --force --key-file="$d/munge/munge.key" --socket="$d/munge/munge.socket" \
    --pid-file="$d/munge/munged.pid" --log-file="$d/munge/munged.log" \
    --seed-file="$d/munge/munged.seed" >"$d/munge/start.log" 2>&1 ||
    { cat "$d/munge/start.log" >&2; cluster_skip "munged did not start"; return 77; }
  wait_for_file "$d/munge/munged.pid" 10 || { cluster_skip "munged wrote no pid file"; return 77; }
  cluster_pids="$(cat "$d/munge/munged.pid")"
  local ctl_port node_port cpus
  ctl_port=$(free_port) && node_port=$(free_port) || { cluster_skip "no free port on 127.0.0.1"; return 77; }
  cpus=$(nproc)
  cat >"$d/slurm.conf" <<CONF
ClusterName=pblstest
SlurmctldHost=$(hostname -s)(127.0.0.1)
MailProg=/bin/true
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctl_port
SlurmdPort=$node_port
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobRequeue=1
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
KillWait=2
NodeName=pblsnode NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=pbls Nodes=ALL Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
  export SLURM_CONF="$d/slurm.conf"
  slurmctld -i -f "$d/slurm.conf" >"$d/slurmctld.out" 2>&1 ||
    { tail -n 5 "$d/slurmctld.log" "$d/slurmctld.out" >&2 2>/dev/null; cluster_skip "slurmctld did not start"; return 77; }
  wait_for_file "$d/slurmctld.pid" 15 || { tail -n 5 "$d/slurmctld.log" >&2; cluster_skip "slurmctld wrote no pid file"; return 77; }
  cluster_pids="$cluster_pids $(cat "$d/slurmctld.pid")"
  slurmd -N pblsnode -f "$d/slurm.conf" >"$d/slurmd.out" 2>&1 ||
    { tail -n 5 "$d/slurmd.log" "$d/slurmd.out" >&2 2>/dev/null; cluster_skip "slurmd did not start"; return 77; }
  wait_for_file "$d/slurmd.pid" 15 || { tail -n 5 "$d/slurmd.log" >&2; cluster_skip "slurmd wrote no pid file"; return 77; }
  cluster_pids="$cluster_pids $(cat "$d/slurmd.pid")"
  # The node must come up idle before jobs can run.
  local n=0
  until sinfo -h -N -o %T 2>/dev/null | grep -q idle; do
    n=$(( n + 1 ))
    [ "$n" -lt 60 ] || { sinfo -N >&2; tail -n 5 "$d/slurmctld.log" "$d/slurmd.log" >&2; cluster_skip "the node did not come up"; return 77; }
    sleep 0.5
  done
  return 0
}

cluster_stop() {
  local p
  for p in $cluster_pids; do kill "$p" 2>/dev/null || true; done
  for p in $cluster_pids; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  cluster_pids=""
}
