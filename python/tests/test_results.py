"""seqalloc.run and read_results give the CLI's rows; export gives the SQL's; bad input is a
ValueError naming the field."""
import csv
import io
import json
import sqlite3
import subprocess

import pytest

import seqalloc

# What differs between two stores of the same runs: ids, provenance and timing.
VOLATILE = {"run_id", "campaign", "campaign_id", "wall_time"}


def cli_run(cli, db, *args):
    subprocess.run([cli, "run", "--db", str(db), *args], check=True, capture_output=True)


def test_run_and_read_results_equal_the_cli_rows(cli, case1, tmp_path):
    db = tmp_path / "cli.db"
    cli_run(cli, db, "--scenario", case1.path, "--robots", "7", "--policy", "greedy", "--runs", "12",
            "--seed", "5", "--threads", "2")
    ours = seqalloc.run(case1.with_(robots=7), policy="greedy", runs=12, seed=5, threads=1)
    theirs = seqalloc.read_results(db)
    assert len(ours) == 12 and list(ours.columns) == list(theirs.columns)
    keep = [c for c in ours.columns if c not in VOLATILE]
    assert ours[keep].to_dict("records") == theirs[keep].to_dict("records")
    # Typed columns: parameters and scalars keep their SQLite types.
    assert ours.segments.dtype.kind == "i" and ours.alpha.dtype.kind == "f"
    assert ours.comm.iloc[0] == "ideal" and ours.robots.iloc[0] == 7
    # read_results(where=...) over the wide columns; the frame of one run of the database.
    one = seqalloc.read_results(db, where="run_number = 3")
    assert list(one.run_number) == [3]


def test_run_with_db_appends_and_options_reach_the_policy(case1, tmp_path):
    db = tmp_path / "py.db"
    a = seqalloc.run(case1.with_(segments=50), policy="rollout", runs=2, db=db,
                     options={"candidates": 2})
    b = seqalloc.run(case1.with_(segments=50), policy="greedy", runs=2, db=db)
    both = seqalloc.read_results(db)
    assert len(both) == 4 and set(both.policy) == {"rollout", "greedy"}
    assert "candidates=2" in a.policy_config.iloc[0]
    assert list(b.campaign_id.unique()) != list(a.campaign_id.unique())


def test_export_equals_the_sql(cli, case1, tmp_path):
    db = tmp_path / "e.db"
    cli_run(cli, db, "--policy", "greedy", "--runs", "5", "--segments", "40")
    cli_run(cli, db, "--policy", "greedy", "--runs", "3", "--segments", "40", "--comm", "chain")
    out_csv, out_jsonl = tmp_path / "e.csv", tmp_path / "e.jsonl"
    subprocess.run([cli, "export", "--db", str(db), "--out", str(out_csv)], check=True, capture_output=True)
    subprocess.run([cli, "export", "--db", str(db), "--format", "jsonl", "--out", str(out_jsonl)],
                   check=True, capture_output=True)
    con = sqlite3.connect(db)
    runs = con.execute("SELECT run_id, run_number, completion_time, trace_hash, policy FROM run ORDER BY run_id").fetchall()
    params = {(r, n): v for r, n, v in con.execute("SELECT run_id, name, value FROM run_param")}
    scalars = {(r, n): v for r, n, v in con.execute("SELECT run_id, name, value FROM scalar")}
    bounds = {(r, n): v for r, n, v in con.execute("SELECT run_id, name, value FROM lower_bound")}
    lines = [json.loads(l) for l in out_jsonl.read_text().splitlines()]
    rows = list(csv.DictReader(io.StringIO(out_csv.read_text())))
    assert len(lines) == len(rows) == len(runs) == 8
    for (run_id, number, completion, trace, policy), j, c in zip(runs, lines, rows):
        assert (j["run_id"], j["run_number"], j["completion_time"], j["trace_hash"], j["policy"]) == \
            (run_id, number, completion, trace, policy)
        assert int(c["run_id"]) == run_id and float(c["completion_time"]) == completion
        for (r, name), v in params.items():
            if r == run_id and name not in ("robots", "seed", "name"):
                assert j[name] == v and type(j[name]) is type(v), name
        for (r, name), v in scalars.items():
            if r == run_id:
                assert j[name] == v, name
        for (r, name), v in bounds.items():
            if r == run_id:
                assert j["bound_" + name] == v
    frame = seqalloc.read_results(db)
    assert list(frame.columns) == list(lines[0].keys()) == list(rows[0].keys())
    chain = subprocess.run([cli, "export", "--db", str(db), "--where", "comm = 'chain'", "--out", "-"],
                           check=True, capture_output=True, text=True).stdout
    assert len(chain.strip().splitlines()) == 1 + 3


def test_bad_input_is_a_value_error_naming_the_field(case1, tmp_path):
    with pytest.raises(ValueError, match="robots"):
        seqalloc.Scenario.from_file(case1.path, robots=1)
    with pytest.raises(ValueError, match="no_such_key"):
        seqalloc.Scenario(no_such_key=3)
    with pytest.raises(ValueError, match="no such file"):
        seqalloc.Scenario.from_file(tmp_path / "missing.ini")
    db = tmp_path / "never.db"
    with pytest.raises(ValueError, match="runs"):
        seqalloc.run(case1, runs=0, db=db)
    with pytest.raises(ValueError, match="policy"):
        seqalloc.run(case1, policy="no_such_policy", runs=2, db=db)
    assert not db.exists(), "nothing is written on bad input"
    with pytest.raises(ValueError, match="no such file"):
        seqalloc.read_results(tmp_path / "missing.db")
    with pytest.raises(ValueError, match="no such column"):
        seqalloc.run(case1.with_(segments=20), runs=1, db=db)
        seqalloc.read_results(db, where="nope = 1")


def test_bounds_are_the_cli_bounds(cli, case1):
    out = subprocess.run([cli, "bounds", "--scenario", case1.path, "--json"], check=True,
                         capture_output=True, text=True).stdout
    want = json.loads(out)
    got = seqalloc.bounds(case1)
    for name in ("ideal", "greedy", "dqn"):
        assert got[name] == pytest.approx(want[name] if name in want else want["bounds"][name])


def test_hostile_inputs_are_one_line_errors(case1, tmp_path):
    bad_name = tmp_path / "bin.ini"
    bad_name.write_bytes(b"name = \xff\xfe\nrobots = 3\n")
    with pytest.raises(ValueError, match="printable UTF-8"):
        seqalloc.Scenario.from_file(bad_name)
    with pytest.raises(ValueError) as e:
        seqalloc.Scenario(**{"robots\n": 3})
    assert "\n" not in str(e.value)
    with pytest.raises(TypeError, match="options"):
        seqalloc.run(case1, options=[("a", "b")], db=tmp_path / "x.db")
    with pytest.raises(ValueError, match="without '='"):
        seqalloc.run(case1, options={"a=b": "c"}, db=tmp_path / "x.db")
    assert not (tmp_path / "x.db").exists()
    with pytest.raises(ValueError, match="a folder"):
        seqalloc.read_results(tmp_path)
    db = tmp_path / "ok.db"
    seqalloc.run(case1.with_(segments=20), runs=1, db=str(db).encode())  # a bytes path is a path
    with pytest.raises(ValueError, match="UTF-8"):
        seqalloc.read_results(db, where="scenario = '\udcff'")


def test_a_runaway_where_can_be_interrupted(case1, tmp_path):
    """A query that never ends stops at the next signal (Ctrl-C), as KeyboardInterrupt."""
    import signal
    db = tmp_path / "w.db"
    seqalloc.run(case1.with_(segments=20), runs=1, db=db)
    old = signal.signal(signal.SIGALRM, signal.default_int_handler)
    signal.setitimer(signal.ITIMER_REAL, 0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            seqalloc.read_results(db, where="(WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL "
                                            "SELECT x + 1 FROM c) SELECT count(*) FROM c) > 0")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def test_run_stores_each_run_once_unless_again(case1, tmp_path):
    db = tmp_path / "once.db"
    sc = case1.with_(segments=20)
    first = seqalloc.run(sc, runs=6, db=db)
    again = seqalloc.run(sc, runs=6, db=db)      # stored already: not run, returned as stored
    assert len(seqalloc.read_results(db)) == 6
    assert list(again.run_id) == list(first.run_id)
    more = seqalloc.run(sc, runs=8, db=db)       # 2 new, 6 as stored
    assert sorted(more.run_number) == list(range(8)) and len(seqalloc.read_results(db)) == 8
    copies = seqalloc.run(sc, runs=3, db=db, again=True)
    assert len(copies) == 3 and set(copies.attempt) == {2}
    assert len(seqalloc.read_results(db)) == 11
    with pytest.raises(TypeError, match="again"):
        seqalloc.run(sc, runs=1, db=db, again="yes")


def test_a_damaged_database_is_a_runtime_error_naming_it(case1, tmp_path):
    db = tmp_path / "bad.db"
    seqalloc.run(case1.with_(segments=60), runs=3000, db=db)
    size = db.stat().st_size
    with open(db, "r+b") as f:
        f.seek(size // 2 // 4096 * 4096)
        f.write(b"\x5a" * 3 * 4096)
    with pytest.raises(RuntimeError, match="bad.db"):
        seqalloc.read_results(db)
    with pytest.raises(RuntimeError, match="damaged|malformed"):
        seqalloc.run(case1, runs=1, db=db)


def test_a_model_for_another_k_is_a_value_error(cli, case1, tmp_path):
    model = tmp_path / "k4.dqn"
    subprocess.run([cli, "train", "--policy", "dqn", "--scenario", case1.path, "--experiences",
                    "300", "--updates", "50", "-q", "--no-store", "--out", str(model)],
                   check=True, capture_output=True)
    with pytest.raises(ValueError, match="trained for k"):
        seqalloc.run(case1.with_(comm_range=9), policy="dqn", runs=1,
                     options={"model": str(model)})


def _typed_db(cli, tmp_path):
    """A database whose wide table has whole reals (completion_time 119.0, comm_range 12.0),
    '' text (greedy's policy_config), NULL columns (comm = ideal's scalars) and integers."""
    db = tmp_path / "typed.db"
    cli_run(cli, db, "--policy", "greedy", "--runs", "3", "--segments", "40")
    cli_run(cli, db, "--policy", "greedy", "--runs", "2", "--segments", "40", "--comm", "chain")
    return db, seqalloc.read_results(db)


def _export(cli, db, path, *args):
    subprocess.run([cli, "export", "--db", str(db), *args, "--out", str(path)], check=True,
                   capture_output=True)


def test_csv_and_jsonl_read_by_pandas_keep_the_values_and_types(cli, tmp_path):
    import pandas as pd
    db, want = _typed_db(cli, tmp_path)
    assert want.completion_time.dtype == "float64" and want.comm_range.dtype == "float64"
    assert want.events.dtype == "int64" and (want.policy_config == "").all()
    assert want.messages_sent.isna().any() and want.messages_sent.dtype == "float64"
    # The read_csv call of docs/results.md: pandas reads an empty field and "" alike, so the
    # text columns are named (no NA there) and numbers are parsed exactly.
    out_csv = tmp_path / "t.csv"
    _export(cli, db, out_csv)
    text = [c for c in want.columns if want[c].dtype == object]
    back = pd.read_csv(out_csv, keep_default_na=False, float_precision="round_trip",
                       na_values={c: [""] for c in want.columns if c not in text})
    pd.testing.assert_frame_equal(back, want, check_exact=True)
    raw = out_csv.read_text()
    assert ',"",' in raw and ",119.0," in raw  # '' is "", a whole real keeps its ".0"
    out_jsonl = tmp_path / "t.jsonl"
    _export(cli, db, out_jsonl, "--format", "jsonl")
    back = pd.read_json(out_jsonl, lines=True, dtype=False, convert_dates=False,
                        precise_float=True)
    pd.testing.assert_frame_equal(back, want, check_exact=True)
    for line in out_jsonl.read_text().splitlines():  # reals always with a point or exponent
        row = json.loads(line)
        assert type(row["completion_time"]) is float and type(row["comm_range"]) is float


def _empty_and_null_text_db(cli, tmp_path):
    """A wide table with a text column that is '' in some runs and NULL in others: three
    parameter sets (comm ideal, chain, aloha) and a text key `note` added to them by SQL, ''
    in the first, 'x' in the second, none in the third (no scenario key stores '' today)."""
    db = tmp_path / "notes.db"
    for comm in ("ideal", "chain", "aloha"):
        cli_run(cli, db, "--policy", "greedy", "--runs", "2", "--segments", "20", "--comm", comm)
    with sqlite3.connect(db) as con:
        ids = [r[0] for r in con.execute("SELECT param_set_id FROM setup ORDER BY setup_id")]
        con.executemany("INSERT INTO param_set_row VALUES (?, 'note', ?)",
                        [(ids[0], ""), (ids[1], "x")])
    con.close()
    want = seqalloc.read_results(db)
    assert list(want.note) == ["", "", "x", "x", None, None]
    return db, want


def test_jsonl_round_trips_empty_text_and_null_csv_cannot(cli, tmp_path):
    """JSON lines are the exact round trip: '' and NULL of one text column come back as ''
    and None. The CSV file tells them apart too ("" and an empty field), but pandas' read_csv
    does not, whatever its settings (docs/results.md): with the documented call both are ''."""
    import pandas as pd
    db, want = _empty_and_null_text_db(cli, tmp_path)
    out = tmp_path / "n.jsonl"
    _export(cli, db, out, "--format", "jsonl")
    back = pd.read_json(out, lines=True, dtype=False, convert_dates=False, precise_float=True)
    pd.testing.assert_frame_equal(back, want, check_exact=True)
    assert [json.loads(line)["note"] for line in out.read_text().splitlines()] == [
        "", "", "x", "x", None, None]
    out = tmp_path / "n.csv"
    _export(cli, db, out)
    notes = [row["note"] for row in csv.DictReader(io.StringIO(out.read_text()))]
    assert notes == ["", "", "x", "x", "", ""]  # Python's csv module cannot either
    raw = out.read_text().splitlines()
    col = next(csv.reader([raw[0]])).index("note")
    assert [next(csv.reader([line], quoting=csv.QUOTE_NONE))[col] for line in raw[1:]] == [
        '""', '""', "x", "x", "", ""]  # ... but the file has the difference
    text = [c for c in want.columns if want[c].dtype == object]
    back = pd.read_csv(out, keep_default_na=False, float_precision="round_trip",
                       na_values={c: [""] for c in want.columns if c not in text})
    assert list(back.note) == ["", "", "x", "x", "", ""]
    pd.testing.assert_frame_equal(back.drop(columns="note"), want.drop(columns="note"),
                                  check_exact=True)


@pytest.mark.parametrize("engine", ["c", "python"])
def test_no_read_csv_setting_tells_a_quoted_empty_text_from_an_empty_field(engine):
    """What docs/results.md says of pandas (1.5.3 here, pandas-dev/pandas#15669): read_csv
    decides NA after removing the quotes, so "" and an empty field read alike under every
    setting tried; only quoting=QUOTE_NONE sees the quotes, by not parsing them at all (a
    quoted field's commas and quotes then break it)."""
    import pandas as pd
    data = 'n,t\n1,""\n2,\n'
    settings = [{}, dict(keep_default_na=False), dict(na_filter=False),
                dict(keep_default_na=False, na_values=['""']), dict(quoting=csv.QUOTE_ALL),
                dict(converters={"t": repr}), dict(keep_default_na=False, dtype={"t": str}),
                dict(dtype={"t": "string"}), dict(keep_default_na=False, doublequote=False,
                                                  escapechar="\\")]
    for kw in settings:
        t = pd.read_csv(io.StringIO(data), engine=engine, **kw).t
        assert t.isna().tolist() in ([True, True], [False, False]), kw
        assert t.isna().all() or t.iloc[0] == t.iloc[1], kw
    raw = pd.read_csv(io.StringIO(data), engine=engine, quoting=csv.QUOTE_NONE).t
    assert raw.iloc[0] == '""' and pd.isna(raw.iloc[1])
    split = pd.read_csv(io.StringIO('n,t\n1,"a,b"\n'), engine=engine, quoting=csv.QUOTE_NONE)
    assert split.t.iloc[0] != "a,b"


def test_run_frames_have_float_nan_null_columns_and_distinct_names(case1, tmp_path):
    db = tmp_path / "names.db"
    seqalloc.run(case1.with_(segments=20, comm="chain"), runs=1, db=db)  # stores messages_sent
    a = seqalloc.run(case1.with_(segments=20), runs=2, db=db)
    b = seqalloc.run(case1.with_(segments=20, robots=7), runs=2, db=db)
    # comm = ideal: the communication scalars are NULL in each of its runs, read as float NaN.
    assert a.messages_sent.isna().all() and a.messages_sent.dtype == "float64"
    assert all(a[c].dtype != object for c in a.columns if a[c].isna().all())
    assert a.campaign.iloc[0] != b.campaign.iloc[0]
    assert len(seqalloc.read_results(db, campaign=a.campaign.iloc[0])) == 2
    c = seqalloc.run(case1.with_(segments=20), runs=1, seed=9, db=db, name="my batch")
    assert list(c.campaign) == ["my batch"]
    assert list(seqalloc.read_results(db, campaign="my batch").run_id) == list(c.run_id)
    with pytest.raises(TypeError, match="name"):
        seqalloc.run(case1, runs=1, db=db, name=3)
    with pytest.raises(ValueError, match="campaign-name"):
        seqalloc.run(case1, runs=1, db=db, name="")
