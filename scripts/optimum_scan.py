#!/usr/bin/env python3
"""How far `seqalloc optimum` reaches: for each scaled-down case, robot count and k, n_s grows
in steps until a run is not proven within the time limit (docs/optimum.md, "Limits").

  python3 scripts/optimum_scan.py build/seqalloc --runs 10 --time-limit 60 > scan.tsv
"""
import argparse
import json
import statistics
import subprocess
import sys
import time


def solve(exe, case, ns, robots, k, run, limit):
    cmd = [exe, "optimum", "--scenario", f"scenarios/optimum/{case}_small.ini",
           "--segments", str(ns), "--robots", str(robots), "--comm_range", str(3 * k),
           "--first-run", str(run), "--runs", "1", "--time-limit", str(limit), "--json",
           "--no-store"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["runs"][0]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("exe")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--time-limit", type=float, default=60)
    p.add_argument("--cases", default="case1")
    p.add_argument("--robots", default="2,3,4")
    p.add_argument("--reach", default="2,3,4")
    p.add_argument("--segments", default="12,16,20,24,28,32,40,48")
    p.add_argument("--budget", type=float, default=1200, help="seconds for the whole scan")
    a = p.parse_args()
    start = time.time()
    print("case\tn_s\trobots\tk\tproven\ttried\tmedian_s\tmax_s\tmedian_nodes\tmax_nodes")
    for case in a.cases.split(","):
        for robots in map(int, a.robots.split(",")):
            for k in map(int, a.reach.split(",")):
                for ns in map(int, a.segments.split(",")):
                    if time.time() - start > a.budget:
                        return
                    rows = []
                    for run in range(a.runs):
                        rows.append(solve(a.exe, case, ns, robots, k, run, a.time_limit))
                        if not rows[-1]["proven"]:
                            break  # the series ends here: larger n_s only gets harder
                    proven = [r for r in rows if r["proven"]]
                    secs = [r["seconds"] for r in proven] or [float("nan")]
                    nodes = [r["nodes"] for r in proven] or [0]
                    print(f"{case}\t{ns}\t{robots}\t{k}\t{len(proven)}\t{len(rows)}\t"
                          f"{statistics.median(secs):.2f}\t{max(secs):.2f}\t"
                          f"{int(statistics.median(nodes))}\t{max(nodes)}", flush=True)
                    if len(proven) < len(rows):
                        break


if __name__ == "__main__":
    sys.exit(main())
