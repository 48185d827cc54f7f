#!/usr/bin/env bash
# The sweep on a real one-node Slurm cluster: installs Debian's slurm-wlm and munge when missing,
# starts munged, slurmctld and slurmd on localhost with a private configuration, submits a small
# sweep's job array and its dependent merge with sbatch, waits for them, and checks that the
# merged runs.csv and summary.json equal the single-machine sweep byte for byte. Everything it
# started is stopped on exit. Where Slurm cannot start, it fails with the reason; it never skips.
#
# Usage: scripts/slurm-test.sh [path/to/altruist]   (default: target/debug/altruist, built if missing)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

fail() {
  echo "slurm-test: FAILED: $*" >&2
  exit 1
}

altruist=${1:-$root/target/debug/altruist}
if [ ! -x "$altruist" ]; then
  cargo build --locked --bin altruist
fi
[ -x "$altruist" ] || fail "no altruist binary at $altruist"

SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
  || ! command -v munged >/dev/null; then
  echo "slurm-test: installing slurm-wlm and munge"
  $SUDO apt-get update -qq || fail "apt-get update failed"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq slurm-wlm munge >/dev/null \
    || fail "cannot install slurm-wlm and munge"
fi

work=$(mktemp -d /tmp/altruist-slurm-test.XXXXXX)
chmod 755 "$work"
started_munge=""
cleanup() {
  for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -s "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
  if [ -n "$started_munge" ] && [ -s "$work/munge/munged.pid" ]; then
    kill "$(cat "$work/munge/munged.pid")" 2>/dev/null || true
  fi
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT

# munge: the daemon's socket is private to this test, so a munged already running is left alone.
mkdir -p "$work/munge"
chown munge:munge "$work/munge" 2>/dev/null || true
key=/etc/munge/munge.key
if [ ! -s "$key" ]; then
  $SUDO mkdir -p /etc/munge
  $SUDO dd if=/dev/urandom of="$key" bs=1024 count=1 status=none || fail "cannot create $key"
  $SUDO chown munge:munge "$key" && $SUDO chmod 400 "$key"
fi
socket="$work/munge/munge.socket"
munged_args=(--socket="$socket" --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log"
  --seed-file="$work/munge/munged.seed" --key-file="$key")
if [ "$(id -u)" = 0 ]; then
  su -s /bin/sh munge -c "$(printf '%q ' /usr/sbin/munged "${munged_args[@]}")" \
    || /usr/sbin/munged --force "${munged_args[@]}" \
    || fail "munged does not start: $(tail -3 "$work/munge/munged.log" 2>/dev/null)"
else
  /usr/sbin/munged "${munged_args[@]}" || fail "munged does not start: $(tail -3 "$work/munge/munged.log" 2>/dev/null)"
fi
started_munge=yes
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || fail "munged started but its socket $socket did not appear"
munge --socket="$socket" -n | unmunge --socket="$socket" >/dev/null || fail "munge cannot encode and decode a credential"

node=$(hostname -s)
cpus=$(nproc)
# Free ports, so that the test never meets another Slurm on this machine.
read -r ctld_port slurmd_port < <(python3 -c 'import socket
a=[socket.socket() for _ in range(2)]
[s.bind(("127.0.0.1",0)) for s in a]
print(*[s.getsockname()[1] for s in a])' 2>/dev/null || echo "46817 46818")
mkdir -p "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<EOF
ClusterName=altruisttest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$(id -un)
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MinJobAge=600
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -i || fail "slurmctld does not start: $(tail -5 "$work/slurmctld.log" 2>/dev/null)"
slurmd || fail "slurmd does not start: $(tail -5 "$work/slurmd.log" 2>/dev/null)"
idle=""
for _ in $(seq 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -q idle; then idle=yes; break; fi
  sleep 1
done
[ -n "$idle" ] || fail "the node never became idle: $(sinfo 2>&1 | tail -2); $(tail -3 "$work/slurmd.log" 2>/dev/null)"
echo "slurm-test: one-node cluster up ($node, $cpus CPUs)"

sweep=(sweep --scenario extractor --vary model.alpha=0:1:0.5 --vary robots.count=10,20 --runs 3 --steps 150
  --measure delivered,first_arrival,time_to_deliver:1)
"$altruist" "${sweep[@]}" --threads 2 --out "$work/local" >/dev/null || fail "the single-machine sweep failed"
"$altruist" "${sweep[@]}" --slurm --shards 4 --out "$work/cluster" >/dev/null || fail "altruist sweep --slurm failed"
ids=$(bash "$work/cluster/slurm/submit.sh") || fail "sbatch refused the job array"
read -r array merge <<<"$ids"
echo "slurm-test: submitted array job $array and merge job $merge"
deadline=$((SECONDS + 150))
while squeue -h -j "$array,$merge" 2>/dev/null | grep -q .; do
  [ "$SECONDS" -lt "$deadline" ] || fail "the jobs did not finish within 150 s: $(squeue 2>&1)"
  sleep 1
done
state=$(scontrol show job "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1)
[ "$state" = "JobState=COMPLETED" ] \
  || fail "merge job $merge ended with ${state:-no state}: $(cat "$work"/cluster/slurm/logs/*.out 2>/dev/null | tail -5)"
for f in runs.csv summary.json; do
  cmp "$work/local/$f" "$work/cluster/$f" || fail "$f of the Slurm sweep differs from the single-machine sweep"
done
shards=$(ls "$work"/cluster/shards/shard-*-of-*.json | wc -l)
[ "$shards" = 4 ] || fail "expected 4 shard manifests, found $shards"
echo "slurm-test: 4 array tasks and the merge ran on Slurm; runs.csv and summary.json equal the single-machine sweep"
echo "1 passed, 0 failed"
