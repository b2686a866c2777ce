#!/usr/bin/env bash
# Runs deploy/slurm/sweep.sbatch against a one-node Slurm on this machine (docs/sweep.md §5):
# installs slurm-wlm if missing, starts munged, slurmctld and slurmd as root with a private
# slurm.conf under a temporary folder, submits SPEC as a job array of N shards and a merge job
# that depends on it, waits, compares the merged table with a single-process sweep of the same
# spec, and stops the daemons it started.
#   deploy/slurm/run-single-node.sh SPEC [N] [BUILD_DIR]    (root; default N 4, build)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
spec="$(realpath "${1:?usage: run-single-node.sh SPEC [N] [BUILD_DIR]}")"
n="${2:-4}"
teleop="$(realpath "${3:-$root/build}/bin/teleop")"
[ "$(id -u)" -eq 0 ] || { echo "run-single-node.sh: needs root (the daemons)" >&2; exit 2; }
source "$root/scripts/lib.sh"
teleop_install "${TELEOP_SLURM_PACKAGES[@]}"

work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
host="$(hostname -s)"
mkdir -p "$work/spool" "$work/state" "$work/out" /run/munge
# munged: Debian's package made the key; started here unless one runs already.
if ! munge -n >/dev/null 2>&1; then
  /usr/sbin/munged --force --pid-file="$work/munged.pid" --socket=/run/munge/munge.socket.2
  sleep 1
  pids+=("$(cat "$work/munged.pid")")
fi
cat >"$work/slurm.conf" <<CONF
ClusterName=teleop
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmdSpoolDir=$work/spool
StateSaveLocation=$work/state
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
/usr/sbin/slurmctld -f "$SLURM_CONF"
/usr/sbin/slurmd -f "$SLURM_CONF"
sleep 2
pids+=("$(cat "$work/slurmd.pid")" "$(cat "$work/slurmctld.pid")")
sinfo

export SPEC="$spec" OUT="$work/out" TELEOP="$teleop"
jid=$(sbatch --parsable --chdir="$OUT" --array=1-"$n" --cpus-per-task=1 "$root/deploy/slurm/sweep.sbatch")
mid=$(sbatch --parsable --chdir="$OUT" --dependency=afterok:"$jid" \
  --wrap "$TELEOP sweep merge --out $OUT/merged \$(ls -d $OUT/shard*)")
echo "== submitted array $jid (1-$n) and merge $mid"
while [ -n "$(squeue -h -j "$jid,$mid" 2>/dev/null)" ]; do sleep 2; done
cat "$OUT/slurm-$mid.out"
"$teleop" sweep "$spec" --quiet --out "$work/single"
if cmp "$OUT/merged/results.csv" "$work/single/results.csv"; then
  echo "== the Slurm array's merged table equals the single-process one"
else
  echo "== the merged table differs from the single-process one" >&2
  exit 1
fi
