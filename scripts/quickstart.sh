#!/usr/bin/env bash
# Quick start, step 1: install, build, and run the main job — case 1 with the greedy
# policy, 20 Monte Carlo runs, stored in the embedded SQLite database — then print the
# summary straight from the database.
#   SEQALLOC_NO_BUILD=1 bash scripts/quickstart.sh   uses the build/ there is (no install, no
#                                                   build; scripts/readme_check.py does this)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${SEQALLOC_NO_BUILD:-0}" != "1" ]; then
  bash scripts/setup.sh
  bash scripts/build.sh
fi
./build/seqalloc run --scenario scenarios/case1.ini --policy greedy --runs 20 --db results/seqalloc.db
echo
echo "summary view of results/seqalloc.db (sqlite3):"
sqlite3 -header -column results/seqalloc.db \
  "SELECT scenario, policy, robots, n, round(mean,1) AS mean, round(sd,1) AS sd, min, max FROM summary"
