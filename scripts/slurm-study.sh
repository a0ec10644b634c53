#!/usr/bin/env bash
# Runs a study on a real Slurm as docs/cli.md describes: an array job of `fdi mc --shard` tasks
# and a merge job that depends on it (afterok), on a private one-node cluster this script
# starts and stops: munged, slurmctld and slurmd with their own socket, ports, spool and state
# directories under WORKDIR, so a machine's own Slurm (if any) is not touched.
#   scripts/slurm-study.sh FDI STUDY SHARDS RUNS WORKDIR [SUMMARY_OPTIONS]
# (SUMMARY_OPTIONS, such as --table8, go to the merge, which prints the summary.)
# Writes WORKDIR/summary.md (the merge's output) and WORKDIR/runs.csv; exit 0 when the merge job
# finished. Exit 77 when Slurm or munge is not installed (scripts/install-deps.sh installs both)
# or when not run as root.
set -euo pipefail
if [ $# -lt 5 ] || [ $# -gt 6 ]; then
  echo "usage: $0 FDI STUDY SHARDS RUNS WORKDIR [SUMMARY_OPTIONS]" >&2
  exit 2
fi
fdi=$(realpath "$1") study=$(realpath "$2") shards=$3 runs=$4 work=$5 summary_opts=${6:-}
for p in munged slurmctld slurmd sbatch squeue sinfo; do
  if ! command -v "$p" > /dev/null && [ ! -x "/usr/sbin/$p" ]; then
    echo "slurm-study: $p is not installed (scripts/install-deps.sh installs slurm-wlm)" >&2
    exit 77
  fi
done
PATH=$PATH:/usr/sbin
if [ "$(id -u)" -ne 0 ]; then
  # slurmd starts each job's slurmstepd as the job's user; a cluster of one unprivileged user is
  # not what Slurm supports, so this runs where CI runs it, as root
  echo "slurm-study: needs root (slurmd launches the jobs); skipped" >&2
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"/{munge,sock,spool,state,log,job}
work=$(realpath "$work")
user=$(id -un)
host=$(hostname -s) # slurmctld runs only where SlurmctldHost names this host
node=fdinode
# Ports above the defaults (6817, 6818), picked from the pid so two runs do not collide.
base=$((20000 + ($$ % 2000) * 4))
ctl_port=$base slurmd_port=$((base + 1))
cpus=$(nproc)

# munge: a key of our own and a socket in WORKDIR (Slurm's authentication between its daemons).
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$work/munge/munge.key"
chmod 700 "$work/munge"
chmod 755 "$work/sock" # clients must reach the socket; the key stays private
munged --socket="$work/sock/munge.sock" --key-file="$work/munge/munge.key" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed" --force

cat > "$work/slurm.conf" << EOF
ClusterName=fdi
SlurmctldHost=$host(127.0.0.1)
MessageTimeout=5
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$ctl_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$work/sock/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
SchedulerType=sched/builtin
SchedulerParameters=sched_min_interval=0,batch_sched_delay=0
NodeName=$node NodeHostname=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=fdi Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf

pids=()
stop() {
  [ ${#pids[@]} -gt 0 ] && kill "${pids[@]}" 2> /dev/null || true
  [ -f "$work/munge/munged.pid" ] && kill "$(cat "$work/munge/munged.pid")" 2> /dev/null || true
  wait 2> /dev/null || true
}
trap stop EXIT
# In the foreground of a background job each, so that their pids are ours to stop.
slurmctld -D -i > "$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$node" > "$work/log/slurmd.out" 2>&1 &
pids+=($!)

# Wait (at most 30 s) until the node is idle.
SECONDS=0
while [ $SECONDS -lt 30 ]; do
  state=$(sinfo -h -n "$node" -o %t 2> /dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "${state:-}" != idle ]; then
  echo "slurm-study: the node did not come up (state '${state:-none}'); logs in $work/log" >&2
  exit 1
fi

# The array job of shards and the merge after it, as docs/cli.md writes them.
cat > "$work/job/study.sh" << EOF
#!/bin/sh
#SBATCH --job-name=fdi-study
#SBATCH --array=1-$shards
#SBATCH --cpus-per-task=1
#SBATCH --output=$work/job/shard-%a.log
"$fdi" mc -n $runs -j "\$SLURM_CPUS_PER_TASK" --shard "\$SLURM_ARRAY_TASK_ID/$shards" \\
  -o "$work/job/runs-\$SLURM_ARRAY_TASK_ID.csv" "$study"
EOF
cd "$work/job"
jobid=$(sbatch --parsable study.sh)
merge=$(sbatch --parsable --dependency=afterok:"$jobid" --output="$work/job/merge.log" --wrap \
  "\"$fdi\" mc --merge -n $runs $summary_opts -o \"$work/runs.csv\" \"$study\" $work/job/runs-*.csv > \"$work/summary.md\"")
echo "slurm-study: array job $jobid ($shards shards), merge job $merge after it"

# Wait for the merge (at most 20 min), then its state from the controller.
SECONDS=0
while [ $SECONDS -lt 1200 ]; do
  [ -z "$(squeue -h -j "$jobid,$merge" 2> /dev/null)" ] && break
  sleep 0.5
done
if [ -n "$(squeue -h -j "$jobid,$merge" 2> /dev/null)" ]; then
  echo "slurm-study: jobs still queued after 20 min" >&2
  squeue >&2
  exit 1
fi
n_done=$(ls "$work"/job/runs-*.csv 2> /dev/null | wc -l)
if [ "$n_done" -ne "$shards" ] || [ ! -s "$work/summary.md" ]; then
  echo "slurm-study: $n_done of $shards shards wrote their runs, summary: $(wc -c < "$work/summary.md" 2> /dev/null || echo none) bytes" >&2
  cat "$work"/job/*.log >&2 || true
  exit 1
fi
echo "slurm-study: $shards shards merged into $work/summary.md"
