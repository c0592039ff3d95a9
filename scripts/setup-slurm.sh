#!/usr/bin/env bash
# A one-machine Slurm for `haic sweep --backend slurm` and its test (crates/haic/tests/sweep.rs):
#
#   bash scripts/setup-slurm.sh          install (apt, when missing), configure, start
#   bash scripts/setup-slurm.sh stop     stop the daemons this script started
#
# Installs Debian's slurm-wlm and munge when missing, writes /etc/slurm/slurm.conf for this host
# (`hostname -s`; CPUs and memory from `slurmd -C`), makes the munge key, and starts munged,
# slurmctld and slurmd directly (no systemd: it works as root in a container). Never fails: when
# something is missing (no apt-get, not root, no network, a daemon that does not come up) it says
# why and exits 0, and the Slurm test prints `skipped: <why>`. A slurm.conf this script did not
# write (a real cluster's) is left alone.
set -u
MARK="# written by haic scripts/setup-slurm.sh"
CONF=/etc/slurm/slurm.conf
STARTED=/run/haic-slurm.started
say() { echo "setup-slurm: $*" >&2; }

stop() {
  [ -f "$STARTED" ] || { say "nothing to stop (this script started no daemons)"; return 0; }
  for pidfile in /run/slurmd.pid /run/slurmctld.pid /run/munge/munged.pid; do
    [ -f "$pidfile" ] || continue
    pid=$(cat "$pidfile" 2>/dev/null) || continue
    [ -n "$pid" ] && kill "$pid" 2>/dev/null
  done
  for _ in $(seq 50); do
    pgrep -x slurmd >/dev/null 2>&1 || pgrep -x slurmctld >/dev/null 2>&1 || pgrep -x munged >/dev/null 2>&1 || break
    sleep 0.1
  done
  rm -f "$STARTED"
  say "stopped slurmd, slurmctld, munged"
}

if [ "${1:-}" = stop ]; then stop; exit 0; fi

t0=$(date +%s)
if [ "$(id -u)" != 0 ]; then
  command -v sinfo >/dev/null 2>&1 && timeout 5 sinfo -h >/dev/null 2>&1 && { say "not root; using the running Slurm"; exit 0; }
  say "not root: cannot install or start Slurm; the Slurm test will skip"
  exit 0
fi

have() { command -v slurmctld >/dev/null 2>&1 && command -v slurmd >/dev/null 2>&1 && command -v sbatch >/dev/null 2>&1 && command -v munged >/dev/null 2>&1; }
if ! have; then
  if ! command -v apt-get >/dev/null 2>&1; then
    say "no apt-get to install slurm-wlm and munge; the Slurm test will skip"
    exit 0
  fi
  export DEBIAN_FRONTEND=noninteractive
  pkgs=(slurm-wlm munge)
  apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1 \
    || { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1; } \
    || true
  have || { say "could not install ${pkgs[*]} with apt-get; the Slurm test will skip"; exit 0; }
  say "installed ${pkgs[*]} in $(( $(date +%s) - t0 )) s"
fi

if [ -f "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
  say "$CONF was not written by this script (a real cluster's?): left alone, not starting anything"
  exit 0
fi

# munge: key, folders, daemon.
mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  if command -v mungekey >/dev/null 2>&1; then mungekey --create --keyfile=/etc/munge/munge.key >/dev/null 2>&1; fi
  [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
if id munge >/dev/null 2>&1; then
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
fi
chmod 0700 /etc/munge && chmod 0400 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  if id munge >/dev/null 2>&1; then runuser -u munge -- /usr/sbin/munged; else /usr/sbin/munged --force; fi
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n 2>/dev/null | unmunge >/dev/null 2>&1 || { say "munged did not start (see /var/log/munge/munged.log); the Slurm test will skip"; exit 0; }
  touch "$STARTED"
fi

# slurm.conf for this host, one node, one partition.
host=$(hostname -s)
node=$(slurmd -C 2>/dev/null | head -1)
cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$node"); cpus=${cpus:-$(nproc)}
sockets=$(sed -n 's/.*SocketsPerBoard=\([0-9]*\).*/\1/p' <<<"$node")
cores=$(sed -n 's/.*CoresPerSocket=\([0-9]*\).*/\1/p' <<<"$node")
threads=$(sed -n 's/.*ThreadsPerCore=\([0-9]*\).*/\1/p' <<<"$node")
mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node"); mem=${mem:-1000}
topo=""
[ -n "$sockets" ] && [ -n "$cores" ] && [ -n "$threads" ] && topo="Sockets=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads"
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
new=$(cat <<EOF
$MARK
ClusterName=haic
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# A requeued job waits cred_expire + 1 s before it may start again (default 120 s).
AuthInfo=cred_expire=10
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
# No cgroups in a container without systemd.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
# A task whose stage-1 task failed is cancelled instead of waiting for ever.
DependencyParameters=kill_invalid_depend
SchedulerParameters=defer_batch=0
MinJobAge=600
KillWait=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus $topo RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
)
changed=0
if [ ! -f "$CONF" ] || [ "$(cat "$CONF")" != "$new" ]; then
  printf '%s\n' "$new" >"$CONF"
  changed=1
fi

up() { pgrep -x "$1" >/dev/null 2>&1; }
if [ "$changed" = 1 ]; then
  # A new configuration: restart the daemons, waiting until the old ones are gone.
  for d in slurmd slurmctld; do
    up "$d" && kill "$(cat /run/$d.pid 2>/dev/null)" 2>/dev/null
    for _ in $(seq 100); do up "$d" || break; sleep 0.1; done
  done
fi
up slurmctld || { slurmctld || { say "slurmctld did not start (see /var/log/slurm/slurmctld.log); the Slurm test will skip"; exit 0; }; touch "$STARTED"; }
up slurmd || { slurmd || { say "slurmd did not start (see /var/log/slurm/slurmd.log); the Slurm test will skip"; exit 0; }; touch "$STARTED"; }
deadline=$(( $(date +%s) + 20 ))
while [ "$(date +%s)" -lt "$deadline" ]; do
  st=$(timeout 3 sinfo -h -n "$host" -o %t 2>/dev/null | head -1)
  case "$st" in
    idle*|mix*|alloc*) say "Slurm up: node $host ($cpus CPUs, $mem MiB), partition debug, in $(( $(date +%s) - t0 )) s"; exit 0 ;;
    down*|drain*) timeout 3 scontrol update nodename="$host" state=resume >/dev/null 2>&1 ;;
  esac
  sleep 0.2
done
say "node $host is not idle after 20 s (sinfo: ${st:-no answer}); see /var/log/slurm/; the Slurm test will skip"
exit 0
