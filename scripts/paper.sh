#!/bin/sh
# Reproduces §V of Guo & Ofori: trains the DQN on case 1 (when the dqn plugin is built),
# runs scenarios/paper.ini and draws Figs. 9-13 into docs/figures. Resumable: run it again
# after an interruption. Usage: scripts/paper.sh [BUILD_DIR] (default build). The DQN is trained
# with the default preset (robust); DQN_PRESET=paper reproduces the earlier tables.
set -eu
cd "$(dirname "$0")/.."
B=${1:-build}/seqalloc
OUT=results/paper
mkdir -p "$OUT"
start=$(date +%s)
if [ ! -f "$OUT/dqn_case1.bin" ] && "$B" policies 2>/dev/null | grep -q '^ *dqn'; then
    "$B" train --policy dqn --preset "${DQN_PRESET:-robust}" --scenario scenarios/case1.ini \
        --db "$OUT/paper.db" --out "$OUT/dqn_case1.bin" -q
fi
"$B" campaign scenarios/paper.ini --db "$OUT/paper.db"
"$B" report --db "$OUT/paper.db" --campaign paper --out docs/figures
echo "paper reproduction: $(( $(date +%s) - start )) s"
