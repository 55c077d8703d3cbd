#!/bin/bash
# campaign --slurm-array: the scripts it writes run as written, without Slurm (a shell sets the
# variables Slurm would), in a folder whose name has a space, quotes, $ and a command
# substitution; the merged shards equal a one-process run, run by run.
# usage: slurm_script_test.sh SEQALLOC CASE1_INI
set -euo pipefail
B=$1 CASE=$2
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
W="$D/a b'c\"\$HOME \$(touch PWNED) \`touch PWNED\`"
mkdir -p "$W"
cd "$D"
printf '[campaign]\nname = slurm\nscenario = %s\npolicy = greedy\nrobots = 3..4\nreplications = 7\n' \
    "$CASE" >"$W/m.ini"
fail() { echo "slurm_script_test: $*"; exit 1; }

"$B" campaign "$W/m.ini" --db "$W/all.db" --slurm-array 3 --cpus 1 --partition debug \
    --time 00:05:00 >"$D/out.txt"
S="$W/all.slurm"
for f in array.sbatch merge.sbatch submit.sh mpi.sbatch; do
    [ -x "$S/$f" ] || fail "$f not written"
    bash -n "$S/$f" || fail "$f is not valid bash"
done
grep -qx '#SBATCH --array=0-2' "$S/array.sbatch" || fail "array size is not 3"
grep -q 'shard "$task/3"' "$S/array.sbatch" || fail "the shard count is not 3"
grep -qx '#SBATCH --cpus-per-task=1' "$S/array.sbatch" || fail "--cpus not in the script"
grep -qx '#SBATCH --partition=debug' "$S/array.sbatch" || fail "--partition not in the script"
grep -qx '#SBATCH --time=00:05:00' "$S/mpi.sbatch" || fail "--time not in the MPI script"
grep -q 'srun --mpi=pmix' "$S/mpi.sbatch" || fail "the MPI script does not use srun --mpi=pmix"
! grep -q 'module' "$S"/*.sbatch || fail "a script loads modules"
[ ! -e "$S/shards" ] || fail "shards/ made before any task ran"

# The array's tasks, as Slurm would start them, then the merge.
for i in 0 1 2; do
    SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=1 bash "$S/array.sbatch"
done
bash "$S/merge.sbatch" >/dev/null
"$B" campaign "$W/m.ini" --db "$D/one.db" --threads 1 -q
q='SELECT l.run_key, r.completion_time, r.wait_steps, r.trace_hash FROM campaign_run l JOIN run r USING (run_id) ORDER BY l.run_key'
[ "$(sqlite3 "$W/all.db" 'SELECT count(*) FROM run')" = 14 ] || fail "the merge does not hold 14 runs"
[ "$(sqlite3 "$W/all.db" "$q" | md5sum)" = "$(sqlite3 "$D/one.db" "$q" | md5sum)" ] ||
    fail "the merged shards differ from the one-process run"

# submit.sh: the merge depends on the array's job id (a stand-in sbatch prints ids 100, 101).
mkdir "$D/bin"
printf '#!/bin/bash\nprintf "%%s\\n" "$@" >>"%s/sbatch.log"\necho "---" >>"%s/sbatch.log"\nn=$(grep -c -- --- "%s/sbatch.log")\necho $((99 + n))\n' \
    "$D" "$D" "$D" >"$D/bin/sbatch"
chmod +x "$D/bin/sbatch"
PATH="$D/bin:$PATH" bash "$S/submit.sh" >"$D/submit.txt"
grep -qx -- '--dependency=afterok:100' "$D/sbatch.log" || fail "the merge does not wait for the array"
grep -qxF -- "$S/merge.sbatch" "$D/sbatch.log" || fail "submit.sh does not submit merge.sbatch"
[ -d "$S/logs" ] || fail "submit.sh did not make logs/"
[ ! -e "$D/PWNED" ] && [ ! -e "$W/PWNED" ] || fail "a path reached the shell unquoted"
echo "campaign --slurm-array: 3 shards merged = the one-process run; paths quoted"
