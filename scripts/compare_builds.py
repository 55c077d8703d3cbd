#!/usr/bin/python3
"""Compare the results of two seqalloc builds, run by run, over many configurations.

    /usr/bin/python3 scripts/compare_builds.py OLD_BUILD NEW_BUILD [--quick] [--keep DIR] [--jobs N]

OLD_BUILD and NEW_BUILD are folders holding a `seqalloc` executable (CMake build folders, or an
install's bin/). Each build's seqalloc loads the plugins of its own folder (<exe dir>/plugins,
then <exe dir>/../lib/seqalloc/plugins); SEQALLOC_PLUGIN_PATH is removed from the environment so
neither build picks up someone else's plugins. Both builds run the same list of configurations
(CONFIGS below: greedy cases 1-4, the chain, lossy-chain and ALOHA protocols, robot failures,
DQN, rollout over greedy / DQN / the chain / horizon 32, the partitioned rollout at 50 robots,
the exact optimum of tiny pipelines, DQN training), each build and configuration into its own
database, from scenario files this script writes (so both builds read the same scenario text
whatever the checkouts' scenarios/ hold). The DQN model is trained once, with OLD, and given to
both builds.

Per run, keyed by (scenario, policy, policy_config, seed, run_number), it compares what a run's
result is: status, completion_time, wait_steps, decisions, invalid_actions, trace_hash (a hash
of every event and every decision, core/kernel/simulation.cpp) and every stored scalar and lower
bound (the `run`, `scalar` and `lower_bound` views of results/schema.sql). Left out: wall-clock
figures (wall_time, the optimum's search_seconds) and `events`, which counts the kernel's work,
not its result. A scalar or bound that OLD stores and NEW does not is a difference; one that
only NEW stores is listed as a note (a new figure changes no old result).

Prints one line per configuration (runs, identical, differing; "policy streams" marks the
configurations that draw from a policy's own random streams: rollout sampling, partition draws,
DQN epsilon, training) and a total, then the first differences. Exit 0 when every run is
identical, 1 when any differs or a build fails a configuration, 2 on bad arguments.
Full mode: 413 runs in 19 configurations, 11-25 s with --jobs 2 on a shared 2-core machine;
--quick: 99 runs, 6-9 s. --keep DIR keeps the scenarios, the model and every database
(DIR/old/*.db, DIR/new/*.db); without it they go to a temporary folder, removed at the end.
docs/results.md ("Comparing two builds") says how to build the old commit beside the new one.

Only the standard library is used (sqlite3 reads the databases); seqalloc runs with argument
vectors, never a shell.
"""
import argparse
import concurrent.futures
import json
import math
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time

# The four cases of Table II (scenarios/case*.ini) and a tiny pipeline for the exact optimum
# (scenarios/optimum/case1_small.ini), written into the scratch folder.
_CASE = """name = {name}
segments = 300
segment_length = 3
comm_range = 12
move_steps = 1
robots = 5
high_every = {high_every}
mu_low = {mu_low}
mu_high = 25
mu_leak = 50
p_leak = 0.005
alpha = {alpha}
seed = 1
"""
SCENARIOS = {
    "case1": _CASE.format(name="case1", high_every=5, mu_low=2, alpha=0.2),
    "case2": _CASE.format(name="case2", high_every=10, mu_low=2, alpha=0.2),
    "case3": _CASE.format(name="case3", high_every=5, mu_low=5, alpha=0.2),
    "case4": _CASE.format(name="case4", high_every=5, mu_low=2, alpha=0.02),
    "case1_small": _CASE.format(name="case1_small", high_every=5, mu_low=2, alpha=0.2)
    .replace("segments = 300", "segments = 12").replace("comm_range = 12", "comm_range = 6")
    .replace("robots = 5", "robots = 2"),
}

# The model both builds' DQN configurations use (trained once with OLD). Full mode trains as
# the brief of the harness says; --quick uses the cheaper paper preset.
TRAIN = ["--experiences", "2000", "--updates", "500"]
TRAIN_QUICK = TRAIN + ["--preset", "paper"]

TRAIN_COMMAND = ["train", "--policy", "dqn", "--scenario", "{case1}"]

CHAIN = ["--comm", "chain", "--hop_delay", "0.01"]
H32 = ["--policy-opt", "horizon=32", "--policy-opt", "samples=4"]


def config(key, label, command, runs, quick, streams=False):
    """One configuration: `command` is seqalloc's argument vector after the subcommand, with
    {case1}... for scenario files and {model} for the DQN model."""
    return {"key": key, "label": label, "command": command, "runs": runs, "quick": quick,
            "streams": streams}


def run_cmd(scenario, *args):
    return ["run", "--scenario", "{" + scenario + "}"] + list(args)


CONFIGS = [
    config("greedy_case1", "greedy, case 1", run_cmd("case1", "--policy", "greedy"), 60, 12),
    config("greedy_case2", "greedy, case 2", run_cmd("case2", "--policy", "greedy"), 40, 8),
    config("greedy_case3", "greedy, case 3", run_cmd("case3", "--policy", "greedy"), 40, 8),
    config("greedy_case4", "greedy, case 4", run_cmd("case4", "--policy", "greedy"), 40, 8),
    config("chain", "greedy, chain protocol", run_cmd("case1", "--policy", "greedy", *CHAIN),
           30, 8),
    config("chain_gilbert", "greedy, chain, Gilbert loss",
           run_cmd("case1", "--policy", "greedy", "--comm", "chain", "--hop_delay", "0.02",
                   "--loss_model", "gilbert", "--loss_rate", "0.1", "--burst_length", "4",
                   "--max_tries", "3", "--timeout", "0.1"), 30, 8),
    config("aloha", "greedy, slotted ALOHA",
           run_cmd("case1", "--policy", "greedy", "--comm", "aloha", "--slot_time", "0.002",
                   "--hop_delay", "0.01"), 20, 5),
    config("failures_mtbf", "greedy, failures mtbf 2000, repair 50",
           run_cmd("case1", "--policy", "greedy", "--robots", "7", "--mtbf", "2000",
                   "--repair", "50"), 30, 8),
    config("failures_scripted", "greedy, scripted failures 300:1,500:2",
           run_cmd("case1", "--policy", "greedy", "--robots", "7", "--failures",
                   "300:1,500:2"), 20, 5),
    config("dqn", "dqn", run_cmd("case1", "--policy", "dqn", "--model", "{model}"), 30, 8),
    config("dqn_epsilon", "dqn, epsilon 0.1",
           run_cmd("case1", "--policy", "dqn", "--model", "{model}", "--policy-opt",
                   "epsilon=0.1"), 10, 3, streams=True),
    config("rollout_greedy", "rollout, greedy base", run_cmd("case1", "--policy", "rollout"),
           20, 5, streams=True),
    config("rollout_dqn", "rollout, DQN base",
           run_cmd("case1", "--policy", "rollout", "--base", "dqn", "--model", "{model}"),
           10, 3, streams=True),
    config("rollout_chain", "rollout, greedy base, chain protocol",
           run_cmd("case1", "--policy", "rollout", *CHAIN), 10, 3, streams=True),
    config("rollout_h32", "rollout, greedy base, horizon 32, 4 samples",
           run_cmd("case1", "--policy", "rollout", *H32), 4, 1, streams=True),
    config("rollout_failures", "rollout told failures (failure_mtbf 2000)",
           run_cmd("case1", "--policy", "rollout", "--robots", "7", "--mtbf", "2000",
                   "--policy-opt", "failure_mtbf=2000"), 5, 1, streams=True),
    config("rollout_partition", "partitioned rollout, 50 robots, 600 segments",
           run_cmd("case1", "--policy", "rollout", "--robots", "50", "--segments", "600",
                   "--policy-opt", "partition=groups", "--policy-opt", "p0=0.5"), 3, 1,
           streams=True),
    config("optimum", "optimum, 12 segments, 2 robots",
           ["optimum", "--scenario", "{case1_small}"], 10, 3),
    # NEW trains the model OLD trained for the runs above: the same bytes, tuples and loss.
    config("dqn_training", "dqn training (model bytes)", TRAIN_COMMAND, 1, 1, streams=True),
]

# Run columns compared; the scalars and lower bounds are added by name.
RESULT_COLUMNS = ["status", "completion_time", "wait_steps", "decisions", "invalid_actions",
                  "trace_hash"]
KEY_COLUMNS = ["scenario", "policy", "policy_config", "seed", "run_number"]
VOLATILE_SCALARS = {"search_seconds"}
TRAIN_FIELDS = ["sha256", "tuples", "training_runs", "updates", "final_loss"]
SHOWN_DIFFERENCES = 3


def fail_usage(message):
    print(f"compare_builds.py: {message}", file=sys.stderr)
    sys.exit(2)


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        fail_usage(message)


def parse_args():
    ap = Parser(description=__doc__.split("\n")[0])
    ap.add_argument("old", metavar="OLD_BUILD", help="build folder with the old seqalloc")
    ap.add_argument("new", metavar="NEW_BUILD", help="build folder with the new seqalloc")
    ap.add_argument("--quick", action="store_true", help="about a quarter of the runs")
    ap.add_argument("--keep", metavar="DIR", help="keep the scenarios, model and databases here")
    ap.add_argument("--jobs", type=int, default=2, help="seqalloc processes at a time (default 2)")
    a = ap.parse_args()
    if a.jobs < 1 or a.jobs > 256:
        fail_usage(f"--jobs {a.jobs}: must be a whole number in [1, 256]")
    for name, folder in (("OLD_BUILD", a.old), ("NEW_BUILD", a.new)):
        exe = os.path.join(folder, "seqalloc")
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            fail_usage(f"{name} {folder}: no executable seqalloc in it (a build folder)")
    if a.keep and os.path.exists(a.keep) and not os.path.isdir(a.keep):
        fail_usage(f"--keep {a.keep}: exists and is not a folder")
    return a


def environment():
    env = dict(os.environ)
    env.pop("SEQALLOC_PLUGIN_PATH", None)  # each build's own plugin folder only
    return env


def expand(command, files):
    return [arg.format(**files) if arg.startswith("{") else arg for arg in command]


def seqalloc(build, args, cwd):
    """Runs build's seqalloc; returns (exit code, stdout, first stderr line)."""
    p = subprocess.run([os.path.join(os.path.abspath(build), "seqalloc")] + args, cwd=cwd,
                       env=environment(), capture_output=True, text=True)
    err = next((line for line in p.stderr.splitlines() if line.strip()), "")
    return p.returncode, p.stdout, err


def train_args(files, out, quick):
    return expand(TRAIN_COMMAND, files) + (TRAIN_QUICK if quick else TRAIN) + [
        "--no-store", "--json", "-q", "--out", out]


def task_args(cfg, files, db, quick):
    """The argument vector of one configuration's seqalloc run into db."""
    if cfg["key"] == "dqn_training":
        return train_args(files, db[:-3] + ".dqn", quick)
    runs = cfg["quick"] if quick else cfg["runs"]
    threads = [] if cfg["command"][0] == "optimum" else ["--threads", "1"]
    return expand(cfg["command"], files) + ["--runs", str(runs), "--db", db, "--json",
                                            "-q"] + threads


def run_task(build, side, cfg, files, scratch, quick):
    """One build's run of one configuration; returns (side, key, outcome)."""
    db = os.path.join(scratch, side, cfg["key"] + ".db")
    for stale in (db, db + "-wal", db + "-shm", db + "-journal", db[:-3] + ".dqn"):
        if os.path.exists(stale):
            os.remove(stale)
    rc, out, err = seqalloc(build, task_args(cfg, files, db, quick), scratch)
    return side, cfg["key"], {"rc": rc, "stdout": out, "stderr": err, "db": db}


def read_runs(db):
    """{key: {field: value}} of every run in db; fields: the result columns, scalar:NAME and
    bound:NAME."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        cols = ", ".join(["run_id"] + KEY_COLUMNS + RESULT_COLUMNS + ["policy_path"])
        runs, by_id, plugins = {}, {}, set()
        for row in con.execute(f"SELECT {cols} FROM run"):
            key = tuple(row[1:1 + len(KEY_COLUMNS)])
            fields = dict(zip(RESULT_COLUMNS, row[1 + len(KEY_COLUMNS):-1]))
            if row[-1]:
                plugins.add(os.path.dirname(row[-1]))
            runs[key] = by_id[row[0]] = fields
        for table, prefix in (("scalar", "scalar:"), ("lower_bound", "bound:")):
            for run_id, name, value in con.execute(f"SELECT run_id, name, value FROM {table}"):
                if name not in VOLATILE_SCALARS and run_id in by_id:
                    by_id[run_id][prefix + name] = value
        return runs, plugins
    finally:
        con.close()


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def compare_fields(old, new):
    """(differences as 'field: old -> new', fields only NEW has)."""
    diffs = [f"{f}: {old[f]!r} -> {new[f]!r}" if f in new else f"{f}: {old[f]!r} -> (missing)"
             for f in old if f not in new or not same(old[f], new[f])]
    return diffs, {f for f in new if f not in old}


def describe(key):
    scenario, policy, policy_config, seed, run_number = key
    shown = f" [{policy_config}]" if policy_config else ""
    return f"run {run_number} ({scenario}, {policy}{shown}, seed {seed})"


def compare_runs(old_db, new_db):
    """(runs, identical, differences, notes, plugin folders) of one configuration."""
    (old, old_plugins), (new, new_plugins) = read_runs(old_db), read_runs(new_db)
    differences, notes, identical = [], set(), 0
    for key in sorted(set(old) | set(new)):
        if key not in new or key not in old:
            differences.append(f"{describe(key)}: only in {'OLD' if key in old else 'NEW'}")
            continue
        diffs, extra = compare_fields(old[key], new[key])
        notes |= extra
        if diffs:
            differences.append(f"{describe(key)}: " + "; ".join(diffs))
        else:
            identical += 1
    return len(set(old) | set(new)), identical, differences, notes, (old_plugins, new_plugins)


def compare_training(old_summary, new_summary):
    diffs = [f"{f}: {old_summary.get(f)!r} -> {new_summary.get(f)!r}" for f in TRAIN_FIELDS
             if not same(old_summary.get(f), new_summary.get(f))]
    return 1, 0 if diffs else 1, ["model: " + "; ".join(diffs)] if diffs else [], set(), None


def outcome_error(side, result):
    if result["rc"] == 0:
        return None
    return f"{side} exited {result['rc']}: {result['stderr'] or '(no message)'}"


def compare_config(cfg, old, new, model_summary):
    """One configuration's row: (runs, identical, differences, notes, plugins)."""
    errors = [e for e in (outcome_error("OLD", old), outcome_error("NEW", new)) if e]
    if errors:
        return 0, 0, errors, set(), None
    try:
        if cfg["key"] == "dqn_training":
            return compare_training(model_summary, json.loads(new["stdout"]))
        return compare_runs(old["db"], new["db"])
    except (sqlite3.Error, ValueError) as e:  # a database or summary a build left unreadable
        return 0, 0, [f"cannot read the results: {e}"], set(), None


def write_scenarios(scratch):
    folder = os.path.join(scratch, "scenarios")
    os.makedirs(folder, exist_ok=True)
    files = {}
    for name, text in SCENARIOS.items():
        files[name] = os.path.join(folder, name + ".ini")
        with open(files[name], "w", encoding="utf-8") as f:
            f.write(text)
    return files


def train_model(build, files, scratch, quick):
    """Trains the DQN model with OLD once; returns its --json summary, or exits 1."""
    model = os.path.join(scratch, "model.dqn")
    rc, out, err = seqalloc(build, train_args(files, model, quick), scratch)
    if rc != 0:
        print(f"compare_builds.py: training the DQN model with OLD failed (exit {rc}): {err}",
              file=sys.stderr)
        sys.exit(1)
    files["model"] = model
    return json.loads(out)


def cost(cfg):
    """A rough share of the wall time, to start the long configurations first."""
    per_run = {"rollout_h32": 40, "rollout_partition": 40, "rollout_dqn": 8,
               "rollout_failures": 8, "dqn_training": 100}
    return cfg["runs"] * per_run.get(cfg["key"], 2 if "rollout" in cfg["key"] else 1)


def run_all(a, files, scratch):
    """Both builds' runs of every configuration, --jobs at a time; {(side, key): outcome}."""
    # OLD's training is the model's (train_model); the longest runs start first.
    tasks = [(build, side, cfg) for cfg in sorted(CONFIGS, key=cost, reverse=True)
             for build, side in ((a.old, "old"), (a.new, "new"))
             if not (side == "old" and cfg["key"] == "dqn_training")]
    results = {("old", "dqn_training"): {"rc": 0}}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(run_task, build, side, cfg, files, scratch, a.quick)
                   for build, side, cfg in tasks]
        for fut in concurrent.futures.as_completed(futures):
            side, key, result = fut.result()
            results[(side, key)] = result
    return results


def report(rows, seconds):
    """Prints the table and the first differences; returns the differing runs and failed
    configurations."""
    width = max(len(cfg["label"]) for cfg, _ in rows) + len("  [policy streams]")
    print(f"{'configuration':<{width}}  {'runs':>5}  {'identical':>9}  {'differing':>9}")
    total = [0, 0, 0]
    shown, hidden, errors, failed, notes = [], 0, [], 0, []
    for cfg, (runs, identical, differences, extra, _) in rows:
        label = cfg["label"] + ("  [policy streams]" if cfg["streams"] else "")
        differing = runs - identical
        failed += 0 if runs else 1
        tail = "  FAILED" if not runs else ""
        print(f"{label:<{width}}  {runs:>5}  {identical:>9}  {differing:>9}{tail}")
        total = [total[0] + runs, total[1] + identical, total[2] + differing]
        if runs:
            shown.extend(f"{cfg['key']}: {d}" for d in differences[:SHOWN_DIFFERENCES])
            hidden += max(0, len(differences) - SHOWN_DIFFERENCES)
        else:
            errors.extend(f"{cfg['key']}: {d}" for d in differences)
        if extra:
            notes.append(f"{cfg['key']}: NEW also stores {', '.join(sorted(extra))}")
    print(f"{'total':<{width}}  {total[0]:>5}  {total[1]:>9}  {total[2]:>9}"
          f"   ({len(rows)} configurations, {failed} failed, {seconds:.1f} s)")
    if errors:
        print("\nfailed:\n" + "\n".join("  " + line for line in errors))
    if shown:
        print(f"\nfirst differences (up to {SHOWN_DIFFERENCES} a configuration, "
              f"{hidden} more not shown):")
        for line in shown:
            print("  " + line)
    for line in notes:
        print("note: " + line)
    return total[2] + failed


def plugin_lines(rows):
    folders = [set(), set()]
    for _, row in rows:
        if row[4]:
            folders[0] |= row[4][0]
            folders[1] |= row[4][1]
    return [f"{side} plugins: {', '.join(sorted(f)) or '-'}"
            for side, f in zip(("OLD", "NEW"), folders)]


def main():
    a = parse_args()
    start = time.monotonic()
    scratch = os.path.abspath(a.keep) if a.keep else tempfile.mkdtemp(prefix="compare_builds.")
    try:
        for side in ("old", "new"):
            os.makedirs(os.path.join(scratch, side), exist_ok=True)
        files = write_scenarios(scratch)
        model_summary = train_model(a.old, files, scratch, a.quick)
        results = run_all(a, files, scratch)
        rows = [(cfg, compare_config(cfg, results[("old", cfg["key"])],
                                     results[("new", cfg["key"])], model_summary))
                for cfg in CONFIGS]
        print(f"OLD {os.path.abspath(a.old)}\nNEW {os.path.abspath(a.new)}")
        print("\n".join(plugin_lines(rows)) + "\n")
        differing = report(rows, time.monotonic() - start)
    finally:
        if not a.keep:
            shutil.rmtree(scratch, ignore_errors=True)
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
