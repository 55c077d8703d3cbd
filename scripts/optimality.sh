#!/bin/sh
# How far from optimal (docs/optimum.md, docs/results.md "Measured: distance to the optimum"):
# trains the DQN models scenarios/optimality.ini needs (k = 2, 3, 4 on case 1), runs that
# campaign (full case 1-4 pipelines and the scaled-down ones), solves the scaled-down pipelines
# exactly with `seqalloc optimum` and writes the report (tables and the gap-to-optimum figures).
#
#   scripts/optimality.sh [BUILD_DIR]      # default build; resumable: run it again after a stop
#
# Environment: JOBS (parallel searches, default 2), RUNS (pipelines per point, default 10; the
# campaign's small sections use runs 0-9), TIME_LIMIT (seconds per search, default 60).
# Results: results/optimality/optimality.db and results/optimality/report/.
set -eu
cd "$(dirname "$0")/.."
BUILD=${1:-build}
B=$BUILD/seqalloc
OUT=results/optimality
DB=$OUT/optimality.db
JOBS=${JOBS:-2}
RUNS=${RUNS:-10}
TIME_LIMIT=${TIME_LIMIT:-60}

# One search point: `optimality.sh --point BUILD CASE ROBOTS SEGMENTS K` into its own database
# (merged below), so parallel searches never share a writer; done once it exists.
if [ "${1:-}" = "--point" ]; then
    B=$2/seqalloc
    point=case$3_r$4_n$5_k$6
    [ -f "$OUT/points/$point.done" ] && exit 0
    rm -f "$OUT/points/$point.db"
    "$B" optimum --scenario "scenarios/optimum/case$3_small.ini" --robots "$4" --segments "$5" \
        --comm_range "$(($6 * 3))" --runs "$RUNS" --time-limit "$TIME_LIMIT" \
        --db "$OUT/points/$point.db" --quiet > "$OUT/points/$point.txt"
    touch "$OUT/points/$point.done"
    echo "optimum: $point done"
    exit 0
fi

mkdir -p "$OUT/points" results/paper
start=$(date +%s)
for k in 2 3 4; do
    model=results/paper/dqn_case1_k$k.bin
    [ "$k" = 4 ] && model=results/paper/dqn_case1.bin
    if [ ! -f "$model" ]; then
        "$B" train --policy dqn --scenario scenarios/case1.ini --comm_range "$((k * 3))" \
            --db "$OUT/train.db" --out "$model" -q
    fi
done
"$B" campaign scenarios/optimality.ini --db "$DB"

# The points the exact search reaches within the time limit (measured in docs/optimum.md):
# 2 robots to n_s = 32, 3 robots to 16, 4 robots at 12; k = 2, 3, 4; cases 1-4.
points() {
    for c in 1 2 3 4; do
        for k in 2 3 4; do
            for n in 12 16 20 24 32; do echo "$c 2 $n $k"; done
            for n in 12 16; do echo "$c 3 $n $k"; done
            echo "$c 4 12 $k"
        done
    done
}
points | xargs -P "$JOBS" -L 1 sh "$0" --point "$BUILD"
for f in "$OUT"/points/*.done; do
    p=${f%.done}
    [ -f "$p.merged" ] && continue
    "$B" merge "$DB" "$p.db" > /dev/null
    touch "$p.merged"
done
"$B" report --db "$DB" --out "$OUT/report"
echo "optimality: $(($(date +%s) - start)) s; report in $OUT/report/report.md"
