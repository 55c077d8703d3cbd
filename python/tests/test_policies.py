"""Policies written in Python, run by the `python` plugin."""
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys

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


REENTER = (
    "import seqalloc\n"
    "def inner():\n"
    "    seqalloc.run(seqalloc.Scenario(segments=30), runs=1)\n"
    "class InRank:\n    def rank(self, obs):\n        inner()\n        return [0]\n"
    "class InBeginRun:\n    def begin_run(self, ctx):\n        inner()\n"
    "    def rank(self, obs):\n        return [0]\n"
    "class InInit:\n    def __init__(self):\n        inner()\n"
    "    def rank(self, obs):\n        return [0]\n"
    "class Caught:\n    seen = []\n    def rank(self, obs):\n"
    "        try:\n            inner()\n        except RuntimeError as e:\n"
    "            Caught.seen.append(str(e))\n        return [0]\n")


def test_a_policy_cannot_start_a_run_inside_its_run(tmp_path):
    """seqalloc.run from a policy's rank, begin_run or constructor is refused with a
    RuntimeError (it ran a whole run per decision, or crashed with 2 threads), under Python."""
    (tmp_path / "reenter.py").write_text(REENTER)
    script = (
        "import sys, seqalloc\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "import reenter\n"
        "sc = seqalloc.Scenario(segments=30)\n"
        "def run(cls):\n"
        "    return seqalloc.run(sc, policy='python', runs=2, threads=2,\n"
        "                        options={'path': sys.argv[1], 'module': 'reenter', 'class': cls})\n"
        "for cls, where in (('InRank', 'rank()'), ('InBeginRun', 'begin_run()'),\n"
        "                   ('InInit', 'import and making')):\n"
        "    try:\n"
        "        run(cls)\n"
        "        sys.exit(cls + ': not refused')\n"
        "    except ValueError as e:\n"
        "        assert 'RuntimeError: seqalloc.run: refused: called from the ' + where in str(e), e\n"
        "run('Caught')\n"
        "assert reenter.Caught.seen, 'rank never called'\n"
        "assert all('python policy reenter.Caught' in m for m in reenter.Caught.seen)\n"
        "print(len(reenter.Caught.seen))\n")
    p = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert int(p.stdout.split()[-1]) > 0


def test_a_policy_cannot_start_a_run_under_the_cli(cli, tmp_path):
    (tmp_path / "reenter.py").write_text(REENTER)
    p = subprocess.run([cli, "run", "--policy", "python", "--runs", "2", "--threads", "2",
                        "--segments", "30", "--db", str(tmp_path / "p.db"), "--policy-opt",
                        f"path={tmp_path}", "--policy-opt", "module=reenter", "--policy-opt",
                        "class=InRank"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "RuntimeError: seqalloc.run: refused: called from the rank() of python policy " \
           "reenter.InRank" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "p.db").exists()


def test_campaign_dry_run_runs_no_policy_code(cli, tmp_path):
    """A dry run checks a policy's options against its declarations and creates no policy:
    module os, class system, args 'touch X' would run a shell command if it made one."""
    marker = tmp_path / "X"
    text = ("[campaign]\nname = dry\nreplications = 1\nsegments = 30\npolicy = python\n"
            f"python.module = os\npython.class = system\npython.args = touch {marker}\n")
    (tmp_path / "c.ini").write_text(text)
    db = tmp_path / "d.db"
    p = subprocess.run([cli, "campaign", str(tmp_path / "c.ini"), "--dry-run", "--db", str(db)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "1 runs" in p.stdout
    assert not marker.exists() and not db.exists()
    # The options are still checked, from the declarations.
    (tmp_path / "bad.ini").write_text(text + "python.bogus = 1\n")
    p = subprocess.run([cli, "campaign", str(tmp_path / "bad.ini"), "--dry-run", "--db", str(db)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "python.bogus: unknown option" in p.stderr, p.stderr
    assert not marker.exists() and not db.exists()


def test_campaign_python_path_is_relative_to_the_campaign_file(cli, tmp_path):
    sub = tmp_path / "sub"
    (sub / "pol").mkdir(parents=True)
    (sub / "pol" / "first.py").write_text("class First:\n    def rank(self, obs):\n"
                                          "        return [0]\n")
    (sub / "c.ini").write_text("[campaign]\nname = rel\nreplications = 1\nsegments = 30\n"
                               "policy = python\npython.path = pol\npython.module = first\n"
                               "python.class = First\n")
    p = subprocess.run([cli, "campaign", "sub/c.ini", "--db", "d.db", "--quiet"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "1 run now" in p.stdout, p.stdout


def test_python_plugin_takes_the_package_only_from_its_build_or_install(cli, tmp_path):
    """The plugin put <plugin dir>/../../../lib/python3.X/dist-packages first on sys.path: for a
    plugin three folders below a world-writable folder, anybody's seqalloc package."""
    build = pathlib.Path(cli).parent
    here = tmp_path / "a" / "b" / "plugins"
    here.mkdir(parents=True)
    shutil.copy(build / "plugins" / "seqalloc_python.so", here)
    marker = tmp_path / "imported"
    site = tmp_path / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "dist-packages"
    (site / "seqalloc").mkdir(parents=True)
    (site / "seqalloc" / "__init__.py").write_text(
        f"import pathlib\npathlib.Path({str(marker)!r}).write_text('x')\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    p = subprocess.run([cli, "run", "--policy", str(here / "seqalloc_python.so"), "--runs", "1",
                        "--segments", "30", "--no-store", "--policy-opt", f"path={EXAMPLES}",
                        "--policy-opt", "module=greedy", "--policy-opt", "class=Greedy"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert not marker.exists(), "imported a seqalloc package from a place nobody named"
    assert p.returncode == 0, p.stderr
# The Python begin_run seed is the first output of the run's policy stream. Up to db2f6ee that
# stream was the world's own derivation (SplitMix, invertible): walking back from the seed gave
# the run's key and with it every task load (5,984 of 5,984). Now it is one-way (SHA-256).
M64 = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15
PURPOSE = 0xA0761D6478BD642F


def _mix(x):
    z = (x + GAMMA) & M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


def _unshift(y, k):
    x = y
    for _ in range(64 // k + 1):
        x = y ^ (x >> k)
    return x


def _unmix(z):  # _mix inverted
    z = _unshift(z, 31) * pow(0x94D049BB133111EB, -1, 1 << 64) & M64
    z = _unshift(z, 27) * pow(0xBF58476D1CE4E5B9, -1, 1 << 64) & M64
    return (_unshift(z, 30) - GAMMA) & M64


class _Xoshiro:  # seqalloc::Rng (xoshiro256**, seeded by SplitMix64, Marsaglia polar normals)
    def __init__(self, seed):
        self.s = [_mix((seed + i * GAMMA) & M64) for i in range(4)]
        self.spare = None

    def next(self):
        s = self.s
        rot = lambda x, k: ((x << k) | (x >> (64 - k))) & M64
        out = (rot((s[1] * 5) & M64, 7) * 9) & M64
        t = (s[1] << 17) & M64
        s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3]; s[2] ^= t
        s[3] = rot(s[3], 45)
        return out

    def uniform(self):
        return (self.next() >> 11) * 2.0 ** -53

    def normal(self):
        if self.spare is not None:
            z, self.spare = self.spare, None
            return z
        while True:
            u, v = 2.0 * self.uniform() - 1.0, 2.0 * self.uniform() - 1.0
            s = u * u + v * v
            if 0.0 < s < 1.0:
                break
        f = math.sqrt(-2.0 * math.log(s) / s)
        self.spare = v * f
        return u * f


def _loads_from_seed(seed, info):
    """The task field if `seed` were the first output of the world stream of purpose policy."""
    r = (seed * pow(9, -1, 1 << 64)) & M64
    s1 = (((r >> 7) | (r << 57)) & M64) * pow(5, -1, 1 << 64) & M64
    key = (_unmix(s1) - GAMMA) & M64  # the engine's seed: s1 is its second SplitMix output
    run_key = _unmix(key) ^ (3 * PURPOSE & M64)
    leak, load = _Xoshiro(_mix(run_key ^ (2 * PURPOSE & M64))), _Xoshiro(_mix(run_key ^ PURPOSE))
    out = [0]
    for s in range(1, info["segments"] + 1):
        leaks = leak.uniform() < info["p_leak"]
        high = info["high_every"] > 0 and s % info["high_every"] == 0
        mean = info["mu_leak"] if leaks else (info["mu_high"] if high else info["mu_low"])
        out.append(max(1, int(math.floor(mean + info["alpha"] * mean * load.normal() + 0.5))))
    return out


def test_begin_run_seed_does_not_reveal_the_task_field(tmp_path):
    (tmp_path / "spy.py").write_text(
        "import json\n"
        "class Spy:\n"
        "    def __init__(self, out):\n        self.out = out\n"
        "    def begin_run(self, ctx):\n        self.seed = ctx['seed']\n"
        "    def rank(self, obs):\n"
        "        with open(self.out, 'a') as f:\n"
        "            f.write(json.dumps([self.seed, [float(x) for x in obs.done_load]]) + '\\n')\n"
        "        p = obs.position\n"
        "        for s in obs.free_tasks_within_reach():\n            return [(s - p, True)]\n"
        "        return [(obs.last_in_reach - p, False)] if p < obs.segments else []\n")
    out = tmp_path / "seen.jsonl"
    sc = seqalloc.Scenario(segments=60)
    opts = {"path": str(tmp_path), "module": "spy", "class": "Spy", "args": str(out)}
    seqalloc.run(sc, policy="python", runs=4, options=opts, threads=1)
    last = {}
    for line in out.read_text().splitlines():
        seed, done = json.loads(line)
        last[seed] = done  # the run's last decision: the most tasks done
    assert len(last) == 4
    info = sc.info
    done = hits = prior = 0
    for seed, loads in last.items():
        guess = _loads_from_seed(seed, info)
        for s in range(1, len(loads)):
            if loads[s] > 0:
                high = info["high_every"] > 0 and s % info["high_every"] == 0
                done += 1
                hits += guess[s] == int(loads[s])
                prior += round(info["mu_high"] if high else info["mu_low"]) == int(loads[s])
    assert done >= 4 * 20
    # No better than the prior's mode (db2f6ee: hits == done, 239 of 239).
    assert hits <= prior + done // 20, (hits, prior, done)
