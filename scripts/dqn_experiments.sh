#!/bin/bash
# Train (paper and iterated presets) per case, then evaluate 20 runs each on evaluation runs 0..19.
cd "$(dirname "$0")/.."; BIN=${SEQALLOC_BIN:-build-dqn/seqalloc}; mkdir -p build-dqn/models
DB=build-dqn/models/dqn_results.db
rm -f $DB
for c in 1 2 3 4; do
  for p in paper iterated; do
    /usr/bin/time -f "%e s" -o build-dqn/models/case${c}_$p.time $BIN train --policy dqn --scenario scenarios/case$c.ini --preset $p --seed 1 --out build-dqn/models/case${c}_$p.dqn --db $DB --json > build-dqn/models/case${c}_$p.json 2> build-dqn/models/case${c}_$p.log
  done
done
for c in 1 2 3 4; do
  $BIN run --policy greedy --scenario scenarios/case$c.ini --runs 20 --db $DB --json >> build-dqn/models/eval.jsonl
  for p in paper iterated; do
    $BIN run --policy dqn --model build-dqn/models/case${c}_$p.dqn --scenario scenarios/case$c.ini --runs 20 --db $DB --json >> build-dqn/models/eval.jsonl
  done
done
for r in 7 9; do
  $BIN run --policy greedy --scenario scenarios/case1.ini --robots $r --runs 20 --db $DB --json >> build-dqn/models/eval.jsonl
  for p in paper iterated; do
    $BIN run --policy dqn --model build-dqn/models/case1_$p.dqn --scenario scenarios/case1.ini --robots $r --runs 20 --db $DB --json >> build-dqn/models/eval.jsonl
  done
done
echo done > build-dqn/models/eval.done
