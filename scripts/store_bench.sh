#!/bin/bash
# Store size and speed, side by side (README "Performance", docs/results.md "Size").
#
#   scripts/store_bench.sh size BEFORE AFTER [RUNS] [REPS]
#       case 1, greedy, --threads 1, RUNS (20000) runs into a fresh file, REPS (5) times,
#       alternating the two seqalloc binaries: median bytes a run and stored runs/s of each.
#   scripts/store_bench.sh rss BIN RUNS [THREADS] [run|campaign]
#       RUNS greedy runs on a small scenario (case 1 with 20 segments, 2 robots; THREADS = 2)
#       by one `seqalloc run` or one `seqalloc campaign` (replications = RUNS), under nice and
#       /usr/bin/time -v: peak RSS, file size, wall time.
#   scripts/store_bench.sh campaign BEFORE AFTER [RUNS] [REPS] [THREADS]
#       the same campaign (RUNS = 100000 replications, THREADS = 2) into a fresh file, REPS (5)
#       times, alternating the two binaries: median bytes a run, runs/s and peak RSS of each.
set -eu
mode=$1
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
# The median over the samples of binary $1 (before | after) of the awk expression $2 ($2: runs/s,
# $3: file bytes, $4: peak RSS KiB; n: the runs).
col() { awk -v w="$1" -v n="$runs" "\$1 == w {print $2}" "$tmp/samples" | median; }
# The small campaign of RUNS = $1 replications, as $tmp/c.ini.
campaign_ini() {
  printf '[campaign]\nname = big\nscenario = %s\nsegments = 20\nrobots = 2\npolicy = greedy\nreplications = %s\n' \
    "$here/scenarios/case1.ini" "$1" > "$tmp/c.ini"
}

if [ "$mode" = size ]; then
  before=$2 after=$3 runs=${4:-20000} reps=${5:-5}
  for i in $(seq "$reps"); do
    for which in before after; do
      bin=${!which}
      rm -f "$tmp/r.db"*
      rate=$(nice "$bin" run --scenario "$here/scenarios/case1.ini" --policy greedy \
        --runs "$runs" --threads 1 --db "$tmp/r.db" --json -q |
        sed -n 's/.*"runs_per_second":\([0-9.e+]*\).*/\1/p')
      bytes=$(stat -c %s "$tmp/r.db")
      echo "$which $rate $bytes" | tee -a "$tmp/samples"
    done
  done
  echo "| binary | bytes a run (median) | stored runs/s (median of $reps) |"
  echo "| --- | --- | --- |"
  for which in before after; do
    printf '| %s (%s) | %.1f | %.0f |\n' "$which" "${!which}" "$(col $which '$3 / n')" \
      "$(col $which '$2')"
  done
elif [ "$mode" = rss ]; then
  bin=$2 runs=$3 threads=${4:-2} how=${5:-run}
  if [ "$how" = campaign ]; then
    campaign_ini "$runs"
    set -- campaign "$tmp/c.ini"
  else
    set -- run --scenario "$here/scenarios/case1.ini" --segments 20 --robots 2 --policy greedy \
      --runs "$runs"
  fi
  /usr/bin/time -v nice "$bin" "$@" --threads "$threads" --db "$tmp/r.db" -q > "$tmp/out" 2> "$tmp/time"
  rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$tmp/time")
  wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$tmp/time")
  size=$(stat -c %s "$tmp/r.db")
  stored=$(sqlite3 "$tmp/r.db" "SELECT count(*) FROM run_data" 2>/dev/null ||
           sqlite3 "$tmp/r.db" "SELECT count(*) FROM run")
  echo "$how runs $runs stored $stored peak_rss_kb $rss file_bytes $size bytes_a_run $((size / runs)) wall $wall"
elif [ "$mode" = campaign ]; then
  before=$2 after=$3 runs=${4:-100000} reps=${5:-5} threads=${6:-2}
  campaign_ini "$runs"
  for i in $(seq "$reps"); do
    for which in before after; do
      bin=${!which}
      rm -f "$tmp/r.db"*
      /usr/bin/time -f '%e %M' -o "$tmp/time" nice "$bin" campaign "$tmp/c.ini" \
        --threads "$threads" --db "$tmp/r.db" -q > /dev/null
      read -r wall rss < "$tmp/time"
      echo "$which $(awk -v n="$runs" -v w="$wall" 'BEGIN {print n / w}') $(stat -c %s "$tmp/r.db") $rss" |
        tee -a "$tmp/samples"
    done
  done
  echo "| binary | bytes a run (median) | campaign runs/s (median of $reps) | peak RSS MiB (median) |"
  echo "| --- | --- | --- | --- |"
  for which in before after; do
    printf '| %s (%s) | %.1f | %.0f | %.1f |\n' "$which" "${!which}" "$(col $which '$3 / n')" \
      "$(col $which '$2')" "$(col $which '$4 / 1024')"
  done
else
  echo "usage: $0 size BEFORE AFTER [RUNS] [REPS] | rss BIN RUNS [THREADS] [run|campaign] |" \
    "campaign BEFORE AFTER [RUNS] [REPS] [THREADS]" >&2
  exit 2
fi
