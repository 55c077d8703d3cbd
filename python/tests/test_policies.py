"""Policies written in Python, run by the `python` plugin."""
import subprocess

import seqalloc

EXAMPLES = str(__import__("conftest").ROOT / "examples" / "python")
PY_GREEDY = {"path": EXAMPLES, "module": "greedy", "class": "Greedy"}


def test_python_greedy_plugin_gives_the_greedy_trace_hashes(case1):
    for sc in (case1, case1.with_(comm="chain", segments=120)):
        want = seqalloc.run(sc, policy="greedy", runs=20)
        got = seqalloc.run(sc, policy="python", runs=20, options=PY_GREEDY, threads=2)
        assert list(got.trace_hash) == list(want.trace_hash)
        assert list(got.completion_time) == list(want.completion_time)
        assert (got.policy == "python").all()


def run_cli(cli, tmp_path, *opts):
    return subprocess.run([cli, "run", "--policy", "python", "--runs", "2", "--segments", "30",
                           "--db", str(tmp_path / "p.db"), "--policy-opt", f"path={tmp_path}", *opts],
                          capture_output=True, text=True)


def test_python_policy_errors_are_one_line_and_exit_2(cli, tmp_path):
    (tmp_path / "bad.py").write_text(
        "class Raises:\n    def rank(self, obs):\n        raise RuntimeError('boom')\n"
        "class Returns:\n    def rank(self, obs):\n        return 'left'\n"
        "class OutOfRange:\n    def rank(self, obs):\n        return [99]\n"
        "class NoRank:\n    pass\n"
        "class Pair:\n    def rank(self, obs):\n        return [(-1, False)]\n"
        "class Huge:\n    def rank(self, obs):\n        return [10 ** 30]\n"
        "class Truth:\n    def rank(self, obs):\n        import numpy\n        return [(1, numpy.ones(3))]\n")
    cases = {
        ("module=nope", "class=X"): "No module named 'nope'",
        ("module=bad", "class=Missing"): "has no attribute 'Missing'",
        ("module=bad", "class=Pair"): "forward = -1",
        ("module=bad", "class=Truth"): "rank's answer",
        ("module=bad", "class=Huge"): "(too large)",
        ("module=bad", "class=Raises"): "RuntimeError: boom",
        ("module=bad", "class=Returns"): "rank returned str",
        ("module=bad", "class=OutOfRange"): "the index 99",
        ("module=bad", "class=NoRank"): "no rank(obs) method",
        ("module=bad",): "class=NAME",
    }
    for opts, message in cases.items():
        args = []
        for o in opts:
            args += ["--policy-opt", o]
        p = run_cli(cli, tmp_path, *args)
        assert p.returncode == 2, (opts, p.stderr)
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert message in p.stderr, (opts, p.stderr)
    assert not (tmp_path / "p.db").exists()


def test_begin_run_gets_a_seed_of_the_run(tmp_path):
    (tmp_path / "seeded.py").write_text(
        "import random\n"
        "class Seeded:\n"
        "    def begin_run(self, ctx):\n        self.rng = random.Random(ctx['seed'])\n"
        "    def rank(self, obs):\n"
        "        return [self.rng.randrange(2 * (obs.reach + 1)) for _ in range(3)]\n")
    sc = seqalloc.Scenario(segments=30)
    opts = {"path": str(tmp_path), "module": "seeded", "class": "Seeded"}
    a = seqalloc.run(sc, policy="python", runs=4, options=opts, threads=1)
    b = seqalloc.run(sc, policy="python", runs=4, options=opts, threads=2)
    assert list(a.trace_hash) == list(b.trace_hash)
    assert len(set(a.trace_hash)) == 4
