#!/usr/bin/env bash
# The Slurm scripts of `seqalloc campaign --slurm-array` on a real Slurm: a one-node cluster on
# this machine (munge, slurmctld, slurmd, as root, everything under a scratch folder, every
# daemon stopped at the end), the generated array + dependent merge, and the generated MPI job
# (srun --mpi=pmix); both databases must hold exactly the runs of a one-process run, run by run
# (trace hashes). Run before each release (docs/campaigns.md, "Checked on a real Slurm").
#   scripts/slurm_check.sh [BUILD_DIR]        (default build/; installs slurm-wlm and munge)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=$(cd "${1:-build}" && pwd)
B="$BUILD/seqalloc"
[ -x "$B" ] || { echo "slurm_check: no $B (build first: scripts/build.sh)"; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "slurm_check: run as root (it starts munged, slurmctld, slurmd)"; exit 2; }
bash scripts/setup.sh slurm
TIMEOUT=${SLURM_CHECK_TIMEOUT:-300}  # seconds for all jobs to finish
T0=$(date +%s)

S=$(mktemp -d /tmp/seqalloc_slurm.XXXXXX)
PIDS=()
stop() {
    local p
    for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
    if [ "${KEEP:-0}" = 1 ]; then echo "slurm_check: kept $S"; else rm -rf "$S"; fi
}
trap stop EXIT
fail() {
    echo "slurm_check: FAILED: $*"
    for f in "$S"/log/*.log "$S"/run/*/logs/*; do
        [ -f "$f" ] && { echo "== $f"; tail -n 20 "$f"; }
    done
    exit 1
}
mkdir -p "$S"/{munge,log,state,spool,run}
chmod 755 "$S/munge"

# munge: its own key and socket.
mungekey --create --keyfile="$S/munge/munge.key" 2>/dev/null ||
    { dd if=/dev/urandom of="$S/munge/munge.key" bs=1024 count=1 2>/dev/null; }
chmod 600 "$S/munge/munge.key"
munged -F --force --key-file="$S/munge/munge.key" --socket="$S/munge/munge.socket" \
    --pid-file="$S/munge/munged.pid" --seed-file="$S/munge/seed" \
    --log-file="$S/log/munged.log" >"$S/log/munged.out" 2>&1 &
PIDS+=($!)

# slurm.conf for this one node: its name, cores and memory; ports away from the defaults
# (random, so that two checks on one machine do not meet).
HOST=$(hostname -s)
PORT=$((20000 + RANDOM % 20000))
CPUS=$(nproc)
MEM=$(free -m | awk '/^Mem:/ { print int($2 * 0.9) }')
export SLURM_CONF="$S/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=seqalloc-check
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/munge/munge.socket
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool/%n
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
MinJobAge=600
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=check Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
for _ in $(seq 50); do [ -S "$S/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$S/munge/munge.socket" ] || fail "munged did not start"
slurmctld -D -f "$SLURM_CONF" >"$S/log/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" -N "$HOST" >"$S/log/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 60); do
    [ "$(sinfo -h -n "$HOST" -o %t 2>/dev/null)" = idle ] && break
    sleep 0.5
done
[ "$(sinfo -h -n "$HOST" -o %t 2>/dev/null)" = idle ] || fail "the node did not come up idle"
echo "slurm_check: one-node Slurm up ($HOST, $CPUS CPUs, $(sinfo -V)); srun --mpi=list: $(srun --mpi=list 2>&1 | tr -s '\n ' ' ')"

# The campaign: greedy on case 1, 4 robot counts x 60 replications = 240 runs.
C="$S/run/check.ini"
printf '[campaign]\nname = slurmcheck\nscenario = %s\npolicy = greedy\nrobots = 3..6\nreplications = 60\n' \
    "$ROOT/scenarios/case1.ini" >"$C"
"$B" campaign "$C" --db "$S/run/one.db" --threads 2 -q
# An array of 4 shards of 1 CPU (2 run at a time here) and its dependent merge.
"$B" campaign "$C" --db "$S/run/array.db" --slurm-array 4 --cpus 1 --partition check \
    --time 00:10:00 >/dev/null
out=$("$S/run/array.slurm/submit.sh")
echo "slurm_check: $out"
# The MPI variant with 2 tasks (rank 0 writes, rank 1 simulates).
"$B" campaign "$C" --db "$S/run/mpi.db" --slurm-array 2 --cpus 1 --partition check \
    --time 00:10:00 >/dev/null
mpi=$(sbatch --parsable --output="$S/run/mpi.slurm/mpi_%j.out" "$S/run/mpi.slurm/mpi.sbatch")
echo "slurm_check: MPI job $mpi"

deadline=$(($(date +%s) + TIMEOUT))
while [ -n "$(squeue -h -o %i 2>/dev/null)" ]; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "jobs still queued or running after ${TIMEOUT}s: $(squeue -h 2>&1 | tr '\n' ';')"
    sleep 1
done
bad=$(scontrol show job 2>/dev/null | grep -o 'JobState=[A-Z_]*' | grep -v COMPLETED || true)
[ -z "$bad" ] || fail "a job did not complete: $bad"

q='SELECT l.run_key, r.completion_time, r.wait_steps, r.trace_hash FROM campaign_run l JOIN run r USING (run_id) ORDER BY l.run_key'
want=$(sqlite3 "$S/run/one.db" "$q" | md5sum)
for db in array mpi; do
    n=$(sqlite3 "$S/run/$db.db" 'SELECT count(*) FROM run')
    [ "$n" = 240 ] || fail "$db.db holds $n runs, not 240"
    [ "$(sqlite3 "$S/run/$db.db" "$q" | md5sum)" = "$want" ] || fail "$db.db differs from the one-process run"
done
echo "slurm_check: array of 4 shards + merge, and srun --mpi=pmix with 2 ranks: 240 runs each," \
    "identical to the one-process run (trace hashes); $(($(date +%s) - T0)) s"
