#!/usr/bin/env python3
"""Measure the performance targets of the README's table, two builds side by side.

    python3 scripts/perf_targets.py BEFORE_BUILD AFTER_BUILD [--reps 5] [--model M.dqn] [--out F.md]

BEFORE_BUILD and AFTER_BUILD are CMake build folders (each with seqalloc and bench/). Every
measurement alternates the two builds rep by rep, so both see the same load of this shared
machine; the table gives medians of --reps and the after/before ratio. The same DQN model
(--model, or one trained once with AFTER's `seqalloc train`) serves both builds.

Only the standard library is used; the tools run with argument vectors, never a shell.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

SCEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenarios", "case1.ini")


def run_json(build, args, scratch):
    """`seqalloc run ... --json -q`; returns the parsed summary."""
    db = os.path.join(scratch, "m.db")
    if os.path.exists(db):
        os.remove(db)
    cmd = [os.path.join(build, "seqalloc"), "run", "--scenario", SCEN, "--json", "-q",
           "--db", db] + args
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    summary = json.loads(out)
    summary["db_bytes"] = os.path.getsize(db) if os.path.exists(db) else 0
    return summary


def bench_us(build, binary, name):
    """One repetition of a Google Benchmark; its real time in µs."""
    cmd = [os.path.join(build, "bench", binary), "--benchmark_filter=^" + name + "$",
           "--benchmark_format=json", "--benchmark_min_time=0.5"]
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    b = out["benchmarks"][0]
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
    return b["real_time"] * scale


def side_by_side(reps, before, after, measure):
    """Alternates measure(build) between the builds; returns the two lists of values."""
    values = ([], [])
    for _ in range(reps):
        for i, build in enumerate((before, after)):
            values[i].append(measure(build))
    return values


def ms_per_run(runs, extra):
    def m(build, scratch):
        s = run_json(build, ["--runs", str(runs), "--no-store"] + extra, scratch)
        return 1000.0 / s["runs_per_second"]
    return m


def rate(runs, extra):
    def m(build, scratch):
        return run_json(build, ["--runs", str(runs), "--no-store", "--threads", "1",
                                "--policy", "greedy"] + extra, scratch)["runs_per_second"]
    return m


def ratio(runs, mode):
    def m(build, scratch):
        ideal = rate(4000, [])(build, scratch)
        return 100.0 * rate(runs, ["--comm", mode])(build, scratch) / ideal
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--model", help="DQN model for the DQN-base rows (default: train one)")
    ap.add_argument("--only", help="comma-separated row keys to measure (default: all)")
    ap.add_argument("--out", help="also write the table to this file")
    a = ap.parse_args()
    scratch = tempfile.mkdtemp(prefix="perf_targets.")
    model = a.model
    if not model:
        model = os.path.join(scratch, "case1.dqn")
        subprocess.run([os.path.join(a.after, "seqalloc"), "train", "--policy", "dqn",
                        "--scenario", SCEN, "--out", model, "-q"], check=True,
                       capture_output=True)
    dqn = ["--policy", "rollout", "--base", "dqn", "--model", model]
    h32 = ["--policy-opt", "horizon=32", "--policy-opt", "samples=4"]
    rows = [
        ("rollout_dqn_h32", "rollout, DQN base, horizon=32 samples=4, ms a run (1 thread)",
         ms_per_run(4, dqn + h32 + ["--threads", "1"])),
        ("rollout_dqn_h32_1run", "the same, run 0 alone, 1 thread, ms",
         ms_per_run(1, dqn + h32 + ["--threads", "1"])),
        ("rollout_dqn_h32_t2", "the same, run 0 alone with --threads 2 (one run: its decisions "
         "get both), ms", ms_per_run(1, dqn + h32 + ["--threads", "2"])),
        ("rollout_greedy_h32", "rollout, greedy base, horizon=32 samples=4, ms a run",
         ms_per_run(4, ["--policy", "rollout", "--base", "greedy", "--threads", "1"] + h32)),
        ("rollout_dqn_paper", "rollout, DQN base, paper defaults, ms a run",
         ms_per_run(40, dqn + ["--threads", "1"])),
        ("ideal", "ideal mode greedy, runs/s (1 thread, not stored)", rate(4000, [])),
        ("chain", "--comm chain greedy, runs/s", rate(1000, ["--comm", "chain"])),
        ("aloha", "--comm aloha greedy, runs/s", rate(200, ["--comm", "aloha"])),
        ("chain_ratio", "--comm chain / ideal runs/s, back to back, %", ratio(1000, "chain")),
        ("aloha_ratio", "--comm aloha / ideal runs/s, back to back, %", ratio(200, "aloha")),
        ("kernel", "BM_GreedyRun/5, µs a run",
         lambda b, s: bench_us(b, "bench_kernel", "BM_GreedyRun/5")),
        ("stored", "seqalloc run --threads 1, stored runs/s (20,000 runs)",
         lambda b, s: run_json(b, ["--runs", "20000", "--threads", "1", "--policy", "greedy"],
                               s)["runs_per_second"]),
        ("bytes", "database bytes a run (20,000 greedy runs)",
         lambda b, s: run_json(b, ["--runs", "20000", "--threads", "1", "--policy", "greedy"],
                               s)["db_bytes"] / 20000.0),
    ]
    only = set(a.only.split(",")) if a.only else None
    lines = ["| what | before | after | after / before |", "| --- | --- | --- | --- |"]
    for key, label, measure in rows:
        if only and key not in only:
            continue
        vb, va = side_by_side(a.reps, a.before, a.after, lambda b: measure(b, scratch))
        mb, ma = statistics.median(vb), statistics.median(va)
        lines.append(f"| {label} | {mb:,.1f} | {ma:,.1f} | {ma / mb:.3f} |")
        print(lines[-1], file=sys.stderr, flush=True)
    text = "\n".join(lines) + f"\n\nmedians of {a.reps}, builds alternated rep by rep\n"
    print(text)
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            f.write(text)


if __name__ == "__main__":
    main()
