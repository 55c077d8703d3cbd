#!/usr/bin/env bash
# The policy comparison of docs/results.md (greedy, DQN, rollout), from scratch:
# trains one DQN per case (paper and iterated presets, 5 robots, training seed 1), then
# runs greedy, DQN, DQN + rollout and greedy + rollout (paper defaults, and a longer
# lookahead m = 32 with 4 samples) on evaluation runs 0..19 of seed 1 for cases 1-4
# (5 robots) and case 1 with 7 and 9 robots (the 5-robot case-1 models), into
# results/policies/policies.db; prints the table of results/queries/policy_table.sql.
#   scripts/policy_table.sh [BUILD_DIR]      (about 5 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}/seqalloc
OUT=results/policies
DB=$OUT/policies.db
mkdir -p "$OUT"
start=$(date +%s)
for c in 1 2 3 4; do
  for p in paper iterated; do
    m=$OUT/case${c}_$p.dqn
    [ -f "$m" ] || "$B" train --policy dqn --scenario scenarios/case$c.ini --preset $p --seed 1 --out "$m" --db "$DB" -q >/dev/null
  done
done
echo "training: $(( $(date +%s) - start )) s"
run() { "$B" run --runs 20 --threads 2 --db "$DB" -q "$@" >/dev/null; }
rows() {  # rows CASE ROBOTS MODEL_CASE
  local s=scenarios/case$1.ini r=$2 mp=$OUT/case$3_paper.dqn mi=$OUT/case$3_iterated.dqn
  run --scenario $s --robots $r --policy greedy
  run --scenario $s --robots $r --policy dqn --model $mp
  run --scenario $s --robots $r --policy dqn --model $mi
  run --scenario $s --robots $r --policy rollout --base greedy
  run --scenario $s --robots $r --policy rollout --base greedy --policy-opt horizon=32 --policy-opt samples=4
  run --scenario $s --robots $r --policy rollout --base dqn --model $mp
  run --scenario $s --robots $r --policy rollout --base dqn --model $mi
  run --scenario $s --robots $r --policy rollout --base dqn --model $mi \
      --policy-opt horizon=32 --policy-opt samples=4
}
if [ "$("$B" bounds --scenario scenarios/case1.ini --json >/dev/null && sqlite3 "$DB" 'SELECT count(*) FROM run' 2>/dev/null || echo 0)" -lt 960 ]; then
  # Schema 3 (docs/results.md): runs live in run_data, what they share in setup and param_set.
  sqlite3 "$DB" "DELETE FROM scalar_extra; DELETE FROM lower_bound_extra; DELETE FROM campaign_run; DELETE FROM run_data; DELETE FROM setup; DELETE FROM param_set_row; DELETE FROM param_set; DELETE FROM campaign WHERE kind = 'run';" 2>/dev/null || true
  for c in 1 2 3 4; do rows $c 5 $c; done
  rows 1 7 1
  rows 1 9 1
fi
echo "policy table: $(( $(date +%s) - start )) s"
sqlite3 -markdown "$DB" < results/queries/policy_table.sql
