#!/bin/sh
# Policy iteration (Fig. 8 of Guo & Ofori; docs/rollout.md): round 0 is a DQN trained with the
# default preset without its improve round; round i fine-tunes round i-1's network (init=) on the tuples of
# rollout(DQN_{i-1}) mixed with DQN_{i-1}'s own, and keeps the best network on held-out training
# runs, DQN_{i-1} included, so no round ends worse than it began on them. Every round's DQN and
# its rollout are then run on evaluation runs (disjoint from all training and selection runs) and
# stored in OUT/pi.db; the model rows carry their parent's SHA-256 (model.parent_sha256).
# Writes OUT/pi.md (the table) and OUT/pi.png (completion time against the round).
#
# Usage: scripts/policy_iteration.sh [BUILD_DIR] [OUT_DIR]      (default build, results/pi)
# Environment: ROUNDS (4), SCENARIO (scenarios/case1.ini), SEED (training seed, 1), RUNS (100),
# EVAL_SEED (900001), ROLLOUT ("horizon=32 samples=4": the rollout's options, behaviour and
# evaluation), SELECT (50: held-out training runs that model selection scores each network on),
# MARGIN (1: DQfD's large-margin loss on the rollout's tuples, so the network learns the rollout's
# choices; 0: Q-learning from them only).
# Resumable: a round whose model exists is not trained again.
set -eu
set -f  # ROLLOUT's options are split on spaces below, never expanded as file patterns
cd "$(dirname "$0")/.."
B=${1:-build}/seqalloc
OUT=${2:-results/pi}
ROUNDS=${ROUNDS:-4}
SCENARIO=${SCENARIO:-scenarios/case1.ini}
SEED=${SEED:-1}
RUNS=${RUNS:-100}
EVAL_SEED=${EVAL_SEED:-900001}
ROLLOUT=${ROLLOUT:-horizon=32 samples=4}
SELECT=${SELECT:-50}
MARGIN=${MARGIN:-1}
case "$OUT" in *\'*) echo "policy_iteration.sh: OUT_DIR must not contain a single quote" >&2; exit 2 ;; esac
for v in "$ROUNDS" "$SEED" "$RUNS" "$EVAL_SEED" "$SELECT"; do
    case "$v" in '' | *[!0-9]*) echo "policy_iteration.sh: ROUNDS, SEED, RUNS, EVAL_SEED, SELECT must be whole numbers" >&2; exit 2 ;; esac
done
mkdir -p "$OUT"
DB="$OUT/pi.db"

from_opts() { for o in $ROLLOUT; do printf -- '--from-opt\n%s\n' "$o"; done; }
run_opts() { for o in $ROLLOUT; do printf -- '--policy-opt\n%s\n' "$o"; done; }
mean() { "$B" run --scenario "$SCENARIO" --runs "$RUNS" --seed "$EVAL_SEED" --db "$DB" -q --json "$@" |
    python3 -c 'import json, sys; print("%.1f" % json.load(sys.stdin)["mean"])'; }

# Round i minus round i-1 on the same evaluation runs: mean ± standard error (runs better).
# The hashes are hex digits (sha256sum), so they can stand in the SQL text.
paired() {
    # The latest run of each run number (a re-run of the script with other options adds rows).
    sqlite3 "$DB" "WITH t AS (SELECT r.run_number AS n, p.value AS m, r.completion_time AS c,
          max(r.run_id) FROM run r JOIN run_param p ON p.run_id = r.run_id AND p.name = 'model_sha256'
        WHERE r.policy = '$1' AND r.seed = $EVAL_SEED AND r.run_number < $RUNS
        GROUP BY p.value, r.run_number),
      d AS (SELECT a.n, b.c - a.c AS x FROM t a JOIN t b ON a.n = b.n
        WHERE a.m = '$2' AND b.m = '$3')
      SELECT printf('%.1f ± %.1f (%d/%d)', avg(x),
        sqrt((avg(x * x) - avg(x) * avg(x)) / (count(*) - 1)), sum(x < 0), count(*)) FROM d"
}

# Round 0: the default preset without its own improve round (which is what the rounds below
# repeat), with the 10 selection runs of the tables in docs/rollout.md.
[ -f "$OUT/pi0.dqn" ] ||
    "$B" train --policy dqn --scenario "$SCENARIO" --seed "$SEED" --db "$DB" --out "$OUT/pi0.dqn" \
        --policy-opt improve=0 --policy-opt eval_runs=10 -q
i=1
while [ "$i" -le "$ROUNDS" ]; do
    prev="$OUT/pi$((i - 1)).dqn"
    if [ ! -f "$OUT/pi$i.dqn" ]; then
        # shellcheck disable=SC2046 # one option per line, no spaces in them
        "$B" train --policy dqn --scenario "$SCENARIO" --seed "$((SEED + i))" --db "$DB" \
            --from-policy rollout --base-model "$prev" $(from_opts) \
            --policy-opt init="$prev" --policy-opt eval_runs="$SELECT" --policy-opt margin="$MARGIN" \
            --policy-opt improve=0 \
            --out "$OUT/pi$i.dqn" -q
    fi
    i=$((i + 1))
done

greedy=$(mean --policy greedy)
{
    echo "Policy iteration on $SCENARIO: runs 0..$((RUNS - 1)) of seed $EVAL_SEED; greedy $greedy;"
    echo "rollout options: $ROLLOUT; training seed $SEED + round; selection on $SELECT held-out training runs; margin $MARGIN."
    echo
    echo "| round | DQN | DQN + rollout | DQN: paired change | rollout: paired change | phase kept | model sha256 | parent sha256 |"
    echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
} > "$OUT/pi.md"
: > "$OUT/pi.dat"
i=0
while [ "$i" -le "$ROUNDS" ]; do
    m="$OUT/pi$i.dqn"
    d=$(mean --policy dqn --model "$m")
    # shellcheck disable=SC2046
    r=$(mean --policy rollout --policy-opt base=dqn --model "$m" $(run_opts))
    sha=$(sha256sum "$m" | cut -c1-12)
    parent=$(sqlite3 "$DB" "SELECT substr(coalesce(parent_sha256, '-'), 1, 12) FROM model \
        WHERE sha256 = (SELECT sha256 FROM model WHERE path LIKE '%/pi$i.dqn' ORDER BY model_id DESC LIMIT 1) LIMIT 1")
    kept=$(grep -a -m1 '^kept=' "$m" | cut -d= -f2 || true)
    dd=""
    dr=""
    if [ "$i" -gt 0 ]; then
        old=$(sha256sum "$OUT/pi$((i - 1)).dqn" | cut -d' ' -f1)
        new=$(sha256sum "$m" | cut -d' ' -f1)
        dd=$(paired dqn "$old" "$new")
        dr=$(paired rollout "$old" "$new")
    fi
    echo "| $i | $d | $r | $dd | $dr | ${kept:--} | $sha | ${parent:--} |" >> "$OUT/pi.md"
    echo "$i $d $r" >> "$OUT/pi.dat"
    i=$((i + 1))
done
gnuplot -e "set terminal pngcairo size 640,400; set output '$OUT/pi.png'; \
    set xlabel 'policy iteration round'; set ylabel 'mean completion time (steps)'; \
    set xtics 1; set key center right; \
    plot '$OUT/pi.dat' using 1:2 with linespoints title 'DQN', \
         '' using 1:3 with linespoints title 'DQN + rollout', \
         $greedy with lines dashtype 2 title 'greedy'" 2>/dev/null ||
    echo "gnuplot not available: $OUT/pi.dat has the figure's data" >&2
cat "$OUT/pi.md"
