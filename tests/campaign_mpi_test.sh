#!/bin/sh
# campaign --mpi with 2 ranks gives the same runs and results as the threaded runner.
# usage: campaign_mpi_test.sh MPIEXEC SEQALLOC CASE1_INI
set -eu
MPIEXEC=$1 B=$2 CASE=$3
# Under the sanitizer build, LeakSanitizer reports OpenMPI's own allocations (its runtime
# and dlopen'ed components free nothing at MPI_Finalize); those are not ours to fix.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
printf '[campaign]\nname = mpi\nscenario = %s\npolicy = greedy\nrobots = 3..6\nreplications = 25\n' "$CASE" > "$D/m.ini"
"$MPIEXEC" --allow-run-as-root --oversubscribe -n 2 "$B" campaign "$D/m.ini" --mpi --db "$D/mpi.db" --threads 1 -q
"$B" campaign "$D/m.ini" --db "$D/one.db" --threads 2 -q
# Resume under MPI: nothing left to do.
out=$("$MPIEXEC" --allow-run-as-root --oversubscribe -n 2 "$B" campaign "$D/m.ini" --mpi --db "$D/mpi.db" --json)
echo "$out" | grep -q '"runs_done":0' || { echo "MPI resume ran runs again: $out"; exit 1; }
q='SELECT l.run_key, r.completion_time, r.wait_steps, r.trace_hash FROM campaign_run l JOIN run r USING (run_id) ORDER BY l.run_key'
a=$(sqlite3 "$D/mpi.db" "$q" | md5sum) b=$(sqlite3 "$D/one.db" "$q" | md5sum)
n=$(sqlite3 "$D/mpi.db" 'SELECT count(*) FROM run')
[ "$n" = 100 ] || { echo "expected 100 runs, got $n"; exit 1; }
[ "$a" = "$b" ] || { echo "MPI results differ from the threaded run"; exit 1; }
echo "campaign --mpi: 100 runs, identical to the threaded run"
