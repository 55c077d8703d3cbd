"""seqalloc from Python: scenarios, lower bounds, Monte Carlo runs as pandas DataFrames, the
results of any seqalloc database, and a PettingZoo-style multi-agent environment
(seqalloc.env.PipelineEnv). See docs/python.md.

    import seqalloc
    sc = seqalloc.Scenario.from_file("scenarios/case1.ini", robots=7)
    df = seqalloc.run(sc, policy="greedy", runs=20)      # one row per run
    df.completion_time.mean(), seqalloc.bounds(sc)["greedy"]
"""
import numbers as _numbers
import os as _os
import shlex as _shlex
import tempfile as _tempfile

from . import _core
from ._core import Observation, Robot, InputError, PluginError

__all__ = ["Scenario", "bounds", "run", "read_results", "Observation", "Robot", "InputError",
           "PluginError", "action_index", "FREE", "ASSIGNED", "DONE"]

FREE, ASSIGNED, DONE = 0, 1, 2  # Observation.status / task_status


def action_index(forward, take_task):
    """The index of action (forward, take_task) among the 2(k+1) actions: forward * 2 + take."""
    return int(forward) * 2 + (1 if take_task else 0)


def _path(field, p):
    """A file name as text (str, bytes or os.PathLike)."""
    try:
        text = _os.fsdecode(p)
    except TypeError:
        raise TypeError(f"{field}: a file name, not {type(p).__name__}") from None
    _utf8(field, text)
    return text


def _utf8(field, text):
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"{field} = {text!r}: must be UTF-8 text") from None
    return text


def _text(key, value):
    """A scenario key's value as the CLI's text: a number (int, float, numpy's) or text."""
    if isinstance(value, bool):
        raise ValueError(f"{key} = {value!r}: scenario keys take numbers or text, not bool")
    if isinstance(value, str):
        return _utf8(key, value)
    if isinstance(value, _numbers.Integral):
        return str(int(value))
    if isinstance(value, _numbers.Real):
        return repr(float(value))
    raise TypeError(f"{key} = {value!r}: scenario keys take numbers or text, not "
                    f"{type(value).__name__}")


class Scenario:
    """A validated scenario: the defaults (case 1 of Table II), a file, and keys over them,
    parsed and checked by the same code as the CLI (a bad value raises ValueError naming the
    key and its range)."""

    def __init__(self, path="", **overrides):
        pairs = [(k, _text(k, v)) for k, v in overrides.items()]
        self._core = _core.Scenario(_path("path", path) if path else "", pairs)

    @classmethod
    def from_file(cls, path, **overrides):
        """The file `path` (not None or empty: Scenario() gives the defaults), then the keys."""
        if path is None:
            raise TypeError("path: a scenario file name, not None (Scenario() gives the defaults)")
        if not _path("path", path):
            raise ValueError("path: an empty file name (Scenario() gives the defaults)")
        return cls(path, **overrides)

    def with_(self, **overrides):
        """The same scenario with more keys set."""
        merged = dict(self._core.overrides)
        merged.update({k: _text(k, v) for k, v in overrides.items()})
        return Scenario(self._core.path, **merged)

    name = property(lambda self: self._core.name)
    seed = property(lambda self: self._core.seed)
    robots = property(lambda self: self._core.robots)
    segments = property(lambda self: self._core.segments)
    reach = property(lambda self: self._core.reach)
    comm = property(lambda self: self._core.comm)
    hash = property(lambda self: self._core.hash)
    path = property(lambda self: self._core.path)
    info = property(lambda self: self._core.info)

    def params(self):
        """Every key and its value as text, in the order of the key tables."""
        return dict(self._core.params())

    def cli_args(self):
        """The `seqalloc run` arguments that give this scenario."""
        args = ["--scenario", self._core.path] if self._core.path else []
        for k, v in self._core.overrides:
            args += [f"--{k}", v]
        return args

    def __repr__(self):
        extra = "".join(f", {k}={v}" for k, v in self._core.overrides)
        return f"Scenario({self._core.path or 'case 1 defaults'!r}{extra})"


def bounds(scenario):
    """The lower bounds of eqs. (2), (3), (13) (ideal, greedy, dqn) and their parts; with robot
    failures also 'failure', the expected-value bound with failures (docs/model.md, "A bound
    with failures"): inf when the expected robot-time never covers the work, nan when not
    derived."""
    return _core.bounds(_as_scenario(scenario)._core)


def _as_scenario(s):
    if isinstance(s, Scenario):
        return s
    if isinstance(s, (str, _os.PathLike)):
        return Scenario.from_file(s)
    raise TypeError(f"scenario: a seqalloc.Scenario or a file name, not {type(s).__name__}")


def _sql_text(s):
    return "'" + str(s).replace("'", "''") + "'"


def _default_name(sc, policy, runs, seed, first_run, options):
    """The campaign name of a run() call without name=: the CLI's "run SCENARIO POLICY xRUNS"
    and what tells calls apart (scenario hash, seed, first run, options)."""
    items = sorted((options or {}).items(), key=lambda kv: str(kv[0]))
    opts = ",".join(f"{k}={v}" for k, v in items)
    return (f"run {sc.name} {policy} x{runs} scenario {sc.hash[:8]} seed "
            f"{sc.seed if seed is None else seed} first {first_run}" + (f" {opts}" if opts else ""))


def run(scenario, policy="greedy", runs=20, seed=None, threads=1, options=None, db=None,
        first_run=0, again=False, name=None):
    """`seqalloc run` in this process: the same runs, stored the same way (in `db`, or in a
    temporary database when None), returned as the wide DataFrame of read_results (one row per
    run). Runs `db` holds already are not run again but returned as stored, unless `again`
    (then stored again, attempt 2, 3, ..., and the new copies returned). `name` is the campaign
    row's name (read_results(campaign=name)); by default it names the scenario (and its hash),
    policy, runs, seed, first run and options, so two different calls differ. Bad input raises
    ValueError with the CLI's message; nothing is written then."""
    if not isinstance(again, bool):
        raise TypeError(f"again: True or False, not {type(again).__name__}")
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name: a campaign name as text, not {type(name).__name__}")
    sc = _as_scenario(scenario)
    # The equivalent `seqalloc run` command line, stored with the campaign as its provenance.
    args = sc.cli_args() + ["--policy", str(policy), "--runs", str(runs), "--threads",
                            str(threads), "--first-run", str(first_run), "--json"]
    if seed is not None:
        args += ["--seed", str(seed)]
    if options is not None and not hasattr(options, "items"):
        raise TypeError(f"options: a dict of policy options, not {type(options).__name__}")
    opts = []
    for k, v in (options or {}).items():
        if not isinstance(k, str) or not k or "=" in k:
            raise ValueError(f"options: key {k!r} must be a non-empty name without '='")
        opts.append((k, _utf8("options", f"{v}")))
        args += ["--policy-opt", _utf8("options", f"{k}={v}")]
    if name is None:
        name = _default_name(sc, policy, runs, seed, first_run, options)
    run_core = sc._core
    if seed is not None:  # as --seed over the scenario
        run_core = _core.Scenario(sc._core.path, [kv for kv in sc._core.overrides
                                                  if kv[0] != "seed"] + [("seed", str(seed))])
    with _tempfile.TemporaryDirectory(prefix="seqalloc-") as tmp:
        path = _path("db", db) if db is not None else _os.path.join(tmp, "runs.db")
        args += ["--db", path, "--campaign-name", _utf8("name", name)]
        args += ["--again"] if again else []
        summary = _core.run_batch(run_core, str(policy), opts, str(runs), str(first_run),
                                  str(threads), path, name, again,
                                  "seqalloc.run: seqalloc run " + _shlex.join(args))
        campaign = summary.get("campaign_id", 0)
        if again or not summary.get("runs_skipped"):
            return read_results(path, where=f"campaign_id = {int(campaign)}")
        # Some runs were stored already: the requested runs as stored (first copies).
        where = " AND ".join([
            f"scenario_hash = {_sql_text(summary['scenario_hash'])}",
            f"scenario = {_sql_text(summary['scenario'])}",
            f"policy = {_sql_text(summary['policy'])}",
            f"policy_config = {_sql_text(summary['policy_config'])}",
            f"robots = {int(summary['robots'])}",
            f"seed = {int(summary['seed'])}",
            f"run_number BETWEEN {int(first_run)} AND {int(first_run) + int(runs) - 1}"])
        df = read_results(path, where=where)
        if "attempt" in df.columns:
            df = df[df["attempt"].isna()].reset_index(drop=True)
        return df


def read_results(db, where=None, campaign=None):
    """Every run of a results database as one wide DataFrame: the run columns, every parameter,
    every scalar and every lower bound (bound_<name>) as columns, typed as stored; `where` is an
    SQL condition over those columns, `campaign` a campaign name. The table of `seqalloc export`."""
    import pandas as pd
    if where is not None and not isinstance(where, str):
        raise TypeError(f"where: an SQL condition as text, not {type(where).__name__}")
    if campaign is not None and not isinstance(campaign, str):
        raise TypeError(f"campaign: a campaign name, not {type(campaign).__name__}")
    cols, rows = _core.read_wide(_path("db", db), _utf8("campaign", campaign or ""),
                                 _utf8("where", where or ""))
    df = pd.DataFrame.from_records(rows, columns=cols)
    # A column NULL in every row (e.g. the communication scalars of comm = ideal): float NaN,
    # as pandas gives a numeric column with NULLs, not an object column of None.
    if len(df):
        empty = [c for c in df.columns if df[c].dtype == object and df[c].isna().all()]
        if empty:
            df[empty] = df[empty].astype("float64")
    return df
