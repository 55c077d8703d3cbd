#!/usr/bin/python3
"""The comparison harness sees a changed result and a failing build (ctest compare_builds_detects).

    /usr/bin/python3 tests/compare_builds_detects.py SCRIPT BUILD

NEW is BUILD's seqalloc behind a wrapper that changes case 2's high load (--mu_high 26: other
pipelines, same keys) and refuses the ALOHA runs (exit 2); every other configuration is BUILD
against itself. scripts/compare_builds.py --quick must exit 1, count case 2's runs as
differing with their trace hashes shown, mark ALOHA failed, and find the rest identical.
"""
import os
import re
import subprocess
import sys
import tempfile

WRAPPER = """#!/bin/sh
case "$*" in
  *"--comm aloha"*) echo "seqalloc: refused by the test wrapper" >&2; exit 2 ;;
  *case2.ini*) exec {exe} "$@" --mu_high 26 ;;
esac
exec {exe} "$@"
"""


def row(out, label):
    """(runs, identical, differing, failed) of the table row named label."""
    m = re.search(r"^" + re.escape(label) + r"(?:  \[policy streams\])?\s+(\d+)\s+(\d+)\s+(\d+)"
                  r"(  FAILED)?$", out, re.M)
    assert m, f"no row {label!r} in:\n{out}"
    return int(m[1]), int(m[2]), int(m[3]), bool(m[4])


def main():
    script, build = sys.argv[1], os.path.abspath(sys.argv[2])
    with tempfile.TemporaryDirectory(prefix="compare_builds_detects.") as tmp:
        wrapper = os.path.join(tmp, "seqalloc")
        with open(wrapper, "w", encoding="utf-8") as f:
            f.write(WRAPPER.format(exe=os.path.join(build, "seqalloc")))
        os.chmod(wrapper, 0o755)
        p = subprocess.run([sys.executable, script, build, tmp, "--quick"], capture_output=True,
                           text=True)
    out = p.stdout
    print(out, p.stderr, sep="\n")
    assert p.returncode == 1, f"exit {p.returncode}, expected 1"
    runs, identical, differing, failed = row(out, "greedy, case 2")
    assert runs > 0 and identical == 0 and differing == runs and not failed
    assert row(out, "greedy, slotted ALOHA") == (0, 0, 0, True)
    for label in ("greedy, case 1", "greedy, chain protocol", "dqn", "rollout, DQN base",
                  "optimum, 12 segments, 2 robots", "dqn training (model bytes)"):
        runs, identical, differing, failed = row(out, label)
        assert runs > 0 and identical == runs and differing == 0 and not failed, label
    total = re.search(r"^total\s+(\d+)\s+(\d+)\s+(\d+)\s+\(\d+ configurations, 1 failed", out,
                      re.M)
    assert total and int(total[3]) == row(out, "greedy, case 2")[0], "total"
    assert re.search(r"greedy_case2: run 0 \(case2, greedy, seed 1\): .*trace_hash: '[0-9a-f]{16}'"
                     r" -> '[0-9a-f]{16}'", out), "case 2's first difference"
    assert "aloha: NEW exited 2: seqalloc: refused by the test wrapper" in out, "failure shown"


if __name__ == "__main__":
    main()
