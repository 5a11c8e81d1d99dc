"""A table of bad inputs: each is refused with one line naming the field and the value.

Through the CLI (``mechval.cli.main``, in this process: the same code as the console
script, a hundred times faster than a subprocess per row; tests/test_cli.py and
tests/test_reliability.py run the real subprocess), the Python API
(``mechval.runner.make_spec``) and the pytest plugin's ``mechval_run`` (through
pytester). Results files are real SQLite files (or real non-SQLite ones), locks are
held by real connections, read-only files really are read-only.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from mechval.cli import main
from mechval.runner import execute, make_spec
from mechval.store import SCHEMA_VERSION, ResultsStore

pytest_plugins = ["pytester"]

# ----------------------------------------------------------------------------------------
# CLI: `mechval run` and `mechval report`. Each row: arguments, then the pieces the one
# line must contain (the field, and the value where there is one).

RUN = [
    (["--scenario", "nope"], ("scenario", "'nope'")),
    (["--scenario", "pendulum", "--scenario", "pendulum"], ("--scenario", "twice")),
    (["--engine", "ode"], ("engine", "'ode'")),
    (["--engine", "mujoco", "--engine", "mujoco"], ("--engine mujoco", "twice")),
    (["--param", "theta0=abc"], ("theta0", "'abc'")),
    # float() takes these; a user who typed them meant something else (issue 19).
    (["--param", "theta0=0_5"], ("theta0", "'0_5'")),
    (["--param", "theta0=\uff10.5"], ("theta0", "'\uff10.5'")),
    (["--duration", "1_0"], ("duration", "'1_0'")),
    (["--lock-timeout", "1", "--lock-timeout", "2"], ("--lock-timeout", "twice")),
    (["--duration", "1", "--duration", "2"], ("--duration", "twice")),
    (["--option", "mujoco.iterations=1_00"], ("iterations", "'1_00'")),
    (["--param", "theta0=inf"], ("theta0", "finite", "'inf'")),
    (["--param", "theta0="], ("theta0", "''")),
    (["--param", "=1"], ("--param", "NAME=VALUE")),
    (["--param", "bob=1"], ("parameter", "'bob'")),
    (["--param", "g=0"], ("parameter g", "0.0")),
    (["--param", "length=1e400"], ("parameter length", "1e400")),
    (["--dt", "0"], ("dt", "'0'")),
    (["--dt", "nan"], ("dt", "'nan'")),
    (["--dt", "abc"], ("dt", "'abc'")),
    (["--dt", "1e-400"], ("dt", "'1e-400'")),  # rounds to 0.0
    (["--dt", "5e-324"], ("dt = 5e-324", "inf steps")),  # duration/dt overflows
    (["--dt", "1e-300"], ("dt = 1e-300", "steps; at most")),
    (["--dt", "0.003", "--duration", "20"], ("dt = 0.003", "does not divide", "duration = 20")),
    (["--dt", "0.01", "1e-2"], ("--dt 0.01", "twice")),
    (["--duration", "-1"], ("duration", "'-1'")),
    (["--duration", "1e309"], ("duration", "'1e309'")),
    (["--option", "bullet.erp=1.5"], ("bullet.erp", "<= 1", "'1.5'")),
    (["--option", "bullet.erp=-0.1"], ("bullet.erp", ">= 0", "'-0.1'")),
    (["--option", "bullet.erp=nan"], ("bullet.erp", "'nan'")),
    (["--option", "bullet.solver_iterations=2.5"], ("solver_iterations", "'2.5'")),
    (["--option", "pymunk.iterations=0"], ("pymunk.iterations", "'0'")),
    (["--option", "textbook.method=leapfrog"], ("textbook.method", "'leapfrog'")),
    (["--option", "mujoco.tolerance=-1e-9"], ("mujoco.tolerance", ">= 0", "'-1e-9'")),
    (["--option", "mujoco.tolerance=nan"], ("mujoco.tolerance", "finite", "'nan'")),
    (["--option", "mujoco.tolerance=tight"], ("mujoco.tolerance", "number", "'tight'")),
    (["--option", "mujoco.iterations=0"], ("mujoco.iterations", ">= 1", "'0'")),
    (["--option", "mujoco.iterations=2.5"], ("mujoco.iterations", "whole number", "'2.5'")),
    (["--option", "bullet.solver_analytics=2"], ("bullet.solver_analytics", "<= 1", "'2'")),
    (["--option", "mujoco=RK4"], ("--option", "ENGINE.KEY=VALUE")),
    (["--jobs", "0"], ("--jobs", "0")),
    (["--jobs", "100000"], ("--jobs", "100000")),
    (["--jobs", "two"], ("--jobs", "'two'")),
    (["--lock-timeout", "0"], ("--lock-timeout", "'0'")),
    (["--lock-timeout", "nan"], ("--lock-timeout", "'nan'")),
    (["--lock-timeout", "soon"], ("--lock-timeout", "'soon'")),
    (["--sweep", ""], ("--sweep", "''")),
    (["--sweep", "a\nb"], ("--sweep", "'a\\nb'")),
    (["--db", ""], ("--db", "''")),
    (["--db", "  "], ("--db", "'  '")),
    (["--format", "xml"], ("--format", "'xml'")),
    (["--frobnicate"], ("--frobnicate",)),
    # Scoped parameters of the contact and friction scenarios: refused before any engine.
    (["--param", "bounce.restitution=1.5"], ("parameter restitution", "[0, 1]", "1.5")),
    (["--param", "bounce.restitution=-0.1"], ("parameter restitution", "-0.1")),
    (["--param", "bounce.height=-0.5"], ("parameter height", ">= 0", "-0.5")),
    (["--param", "bounce.radius=0"], ("parameter radius", "> 0", "0.0")),
    (["--param", "incline.friction=-0.2"], ("parameter friction", ">= 0", "-0.2")),
    (["--param", "incline.angle=1.6"], ("parameter angle", "1.6")),
    (["--param", "slide.friction=-1"], ("parameter friction", "-1")),
    (["--param", "slide.speed=0"], ("parameter speed", "0")),
    (["--param", "loop.friction=-0.1"], ("parameter friction", "-0.1")),
    (["--param", "loop.pieces=2"], ("parameter pieces", ">= 3", "2")),
    (["--param", "cycloid.pieces=2"], ("parameter pieces", ">= 3", "2")),
    (["--param", "cycloid.pieces=40.5"], ("parameter pieces", "whole number", "'40.5'")),
    (["--param", "circle_track.pieces=1"], ("parameter pieces", ">= 3", "1")),
    (["--param", "circle_track.ball_radius=-0.1"], ("parameter ball_radius", "-0.1")),
    (["--param", "pendulum.bob=1"], ("scenario 'pendulum'", "'bob'")),
    (["--scenario", "pendulum", "--param", "bounce.height=1"], ("bounce", "not selected")),
    (["--param", "friction=-1"], ("parameter friction", "-1")),  # unscoped: every scenario with it
]

REPORT = [
    (["--name", ""], ("report name", "''")),
    (["--name", "."], ("report name", "'.'")),
    (["--name", ".."], ("report name", "'..'")),
    (["--name", "a/b"], ("report name", "'a/b'")),
    (["--name", "../escape"], ("report name", "'../escape'")),
    (["--name", "/etc"], ("report name", "'/etc'")),
    (["--name", "tab\there"], ("report name", "'tab\\there'")),
    (["--name", "x" * 151], ("report name", "at most 150")),  # its sweep would be refused
    (["--name", "zero\u200bwidth"], ("report name", "unprintable")),
    (["--sweep", "bell\x7f"], ("--sweep", "printable")),
    (["--out", ""], ("--out", "''")),
    (["--out", "a-file.txt"], ("--out", "report folder", "a-file.txt", "not a folder")),
    (["--out", "a-file.txt/sub"], ("--out", "report output folder", "a-file.txt", "not a folder")),
    (["--out", "users-folder"], ("--out", "users-folder", "not written by mechval", "--force")),
    (["--out", "."], ("--out", "'.'", "not written by mechval")),  # would write ./README.md
    (["--out", "with-users-pendulum"], ("with-users-pendulum/pendulum", "not written by")),
    (["--scenario", "nope"], ("scenario", "'nope'")),
    (["--jobs", "0"], ("--jobs", "0")),
    (["--lock-timeout", "-1"], ("--lock-timeout", "'-1'")),
]


def _refused(capsys, argv: list[str]) -> str:
    """Run the CLI on ``argv``: exit status 2, nothing on stdout, one line on stderr."""
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("mechval: error: ")
    return lines[0]


@pytest.mark.parametrize(("args", "expected"), RUN, ids=[" ".join(a) for a, _ in RUN])
def test_run_refuses(tmp_path, monkeypatch, capsys, args, expected):
    monkeypatch.chdir(tmp_path)
    line = _refused(capsys, ["run", *args])
    for piece in expected:
        assert piece in line, line
    assert list(tmp_path.iterdir()) == []  # before any store was opened or run computed


@pytest.mark.parametrize(("args", "expected"), REPORT, ids=[" ".join(a) for a, _ in REPORT])
def test_report_refuses(tmp_path, monkeypatch, capsys, args, expected):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-file.txt").write_text("a user's file\n")
    (tmp_path / "users-folder").mkdir()
    (tmp_path / "users-folder" / "notes.md").write_text("a user's notes\n")
    # A folder marked as mechval's, holding a user's folder where a scenario's page would go.
    (tmp_path / "with-users-pendulum" / "pendulum").mkdir(parents=True)
    (tmp_path / "with-users-pendulum" / ".mechval-report").write_text("marked\n")
    (tmp_path / "with-users-pendulum" / "pendulum" / "data.csv").write_text("1,2\n")
    before = _snapshot(tmp_path)
    line = _refused(capsys, ["report", "--quiet", *args])
    for piece in expected:
        assert piece in line, line
    assert _snapshot(tmp_path) == before  # nothing written, no store created


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


# ----------------------------------------------------------------------------------------
# The results file: `mechval run --db PATH` with a valid run, so a file wrongly accepted
# would show as exit status 0. Each maker builds the bad file and returns its path (and,
# where it holds a lock or a flag, the way to release it).

V1_SCHEMA = """
CREATE TABLE runs (
    id INTEGER PRIMARY KEY, sweep TEXT NOT NULL, stored_at TEXT NOT NULL,
    scenario TEXT NOT NULL, scenario_version TEXT NOT NULL, engine TEXT NOT NULL,
    engine_version TEXT NOT NULL, params TEXT NOT NULL, dt REAL NOT NULL,
    duration REAL NOT NULL, n_steps INTEGER NOT NULL, options TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'diverged', 'error', 'unsupported')),
    message TEXT NOT NULL, diverged_at REAL, wall_time REAL NOT NULL, model_info TEXT NOT NULL
);
CREATE TABLE observables (
    run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE, name TEXT NOT NULL,
    measured REAL, reference REAL, abs_error REAL, rel_error REAL, note TEXT NOT NULL,
    PRIMARY KEY (run_id, name)
);
CREATE TABLE trajectories (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
    channels TEXT NOT NULL, data BLOB NOT NULL
);
CREATE TABLE convergence (
    id INTEGER PRIMARY KEY, sweep TEXT NOT NULL, scenario TEXT NOT NULL, engine TEXT NOT NULL,
    engine_version TEXT NOT NULL, options TEXT NOT NULL, params TEXT NOT NULL,
    observable TEXT NOT NULL, order_ REAL NOT NULL, order_stderr REAL,
    n_points INTEGER NOT NULL, dt_min REAL NOT NULL, dt_max REAL NOT NULL
);
CREATE INDEX runs_by_sweep ON runs (sweep, scenario, engine);
"""
"""mechval's store before schema versions (version 1, commit 4024b1c), verbatim in content."""


def _store_with_runs(path: Path, n: int = 20) -> Path:
    record = execute(make_spec("pendulum", "textbook", dt=0.01, duration=1), keep_trajectory=True)
    with ResultsStore(path) as store:
        for _ in range(n):
            store.add_run(record, "filled")
    return path


def _sqlite(path: Path, script: str) -> Path:
    with sqlite3.connect(path) as connection:
        connection.executescript(script)
    connection.close()
    return path


def _immutable(path: Path):
    """Make ``path`` read-only for this user, root included; return how to undo it."""
    if os.geteuid() == 0:  # root writes through any mode bits: use the immutable flag
        if shutil.which("chattr") is None:
            pytest.skip("running as root without chattr: cannot make a file read-only")
        if subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode != 0:
            pytest.skip("running as root on a file system without chattr +i")
        return lambda: subprocess.run(["chattr", "-i", str(path)], check=True)
    mode = path.stat().st_mode
    path.chmod(0o555 if path.is_dir() else 0o444)
    return lambda: path.chmod(mode)


def make_directory(d: Path):
    (d / "db").mkdir()
    return d / "db", None


def make_missing_folder(d: Path):
    return d / "no-such-folder" / "results.sqlite", None


def make_folder_is_a_file(d: Path):
    (d / "plain").write_text("x")
    return d / "plain" / "results.sqlite", None


def make_text_file(d: Path):
    (d / "notes.sqlite").write_text("my notes, not a database\n" * 10)
    return d / "notes.sqlite", None


def make_png(d: Path):
    (d / "figure.sqlite").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(200))
    return d / "figure.sqlite", None


def make_fifo(d: Path):
    os.mkfifo(d / "pipe.sqlite")
    return d / "pipe.sqlite", None


def make_header_only(d: Path):
    full = _store_with_runs(d / "full.sqlite", 1).read_bytes()
    (d / "r.sqlite").write_bytes(full[:60])
    return d / "r.sqlite", None


def make_truncated(d: Path):
    full = _store_with_runs(d / "full.sqlite").read_bytes()
    (d / "r.sqlite").write_bytes(full[: len(full) // 2])
    return d / "r.sqlite", None


def make_corrupted(d: Path):
    data = bytearray(_store_with_runs(d / "full.sqlite").read_bytes())
    page = int.from_bytes(data[16:18], "big")
    data[page : page + 64] = b"\xa5" * 64  # page 2's b-tree header and cell pointers
    (d / "r.sqlite").write_bytes(bytes(data))
    return d / "r.sqlite", None


def make_other_program(d: Path):
    return _sqlite(
        d / "r.sqlite", "CREATE TABLE users (name TEXT); INSERT INTO users VALUES ('a');"
    ), None


def make_only_a_view(d: Path):
    # No table, yet not empty: another program's view (it would once get mechval's tables).
    return _sqlite(d / "r.sqlite", "CREATE VIEW answer AS SELECT 42 AS value;"), None


def make_other_application_id(d: Path):
    return _sqlite(d / "r.sqlite", "PRAGMA application_id = 1234;"), None


def make_other_user_version(d: Path):
    return _sqlite(d / "r.sqlite", "PRAGMA user_version = 7;"), None


def make_schema_1(d: Path):
    return _sqlite(d / "r.sqlite", V1_SCHEMA), None


def make_newer_schema(d: Path):
    path = _store_with_runs(d / "r.sqlite", 1)
    return _sqlite(path, f"PRAGMA user_version = {SCHEMA_VERSION + 1};"), None


def make_missing_table(d: Path):
    # mechval's store that lost a table: refused at opening, before any run is computed.
    path = _store_with_runs(d / "r.sqlite", 1)
    return _sqlite(path, "DROP TABLE diagnostics;"), None


def make_read_only(d: Path):
    path = _store_with_runs(d / "r.sqlite", 1)
    return path, _immutable(path)


def make_read_only_folder(d: Path):
    (d / "ro").mkdir()
    path = _store_with_runs(d / "ro" / "r.sqlite", 1)
    return path, _immutable(d / "ro")


def make_locked_by_reader(d: Path):
    path = _store_with_runs(d / "r.sqlite", 1)
    reader = sqlite3.connect(path, isolation_level=None)
    reader.execute("BEGIN")
    reader.execute("SELECT COUNT(*) FROM runs").fetchone()  # holds a shared lock
    return path, reader.close


def make_locked_by_writer(d: Path):
    path = _store_with_runs(d / "r.sqlite", 1)
    writer = sqlite3.connect(path, isolation_level=None)
    writer.execute("BEGIN EXCLUSIVE")
    return path, writer.close


STORE = [
    (make_directory, ("is a directory",)),
    (make_missing_folder, ("no-such-folder", "does not exist")),
    (make_folder_is_a_file, ("plain", "is not a folder")),
    (make_text_file, ("is not an SQLite database", "my notes")),
    (make_png, ("is not an SQLite database", "PNG")),
    (make_fifo, ("is not a regular file",)),
    (make_header_only, ("is truncated", "60 bytes")),
    (make_truncated, ("is truncated", "its header says")),
    (make_corrupted, ("is corrupted",)),
    (make_other_program, ("another program", "holding: users", "will not add its tables")),
    (make_only_a_view, ("another program", "holding: view answer", "will not add its tables")),
    (make_other_application_id, ("another program", "application_id 0x4d2")),
    (make_other_user_version, ("another program", "user_version 7")),
    (make_schema_1, ("schema version 1", "mechval migrate --db")),
    (make_newer_schema, (f"schema version {SCHEMA_VERSION + 1}", "upgrade mechval")),
    (make_missing_table, ("schema version", "no table diagnostics", "damaged")),
    (make_read_only, ("read-only",)),
    (make_read_only_folder, ("cannot be opened for writing", "folder")),
    (make_locked_by_reader, ("is locked by another process", "waited 0.2 s")),
    (make_locked_by_writer, ("is locked by another process", "waited 0.2 s")),
]


@pytest.mark.parametrize(("make", "expected"), STORE, ids=[m.__name__[5:] for m, _ in STORE])
def test_run_refuses_the_results_file(tmp_path, capsys, make, expected):
    path, release = make(tmp_path)
    before = path.read_bytes() if path.is_file() else None
    try:
        line = _refused(
            capsys,
            [
                "run",
                "--scenario",
                "pendulum",
                "--engine",
                "textbook",
                "--dt",
                "0.01",
                "--duration",
                "1",
                "--lock-timeout",
                "0.2",
                "--db",
                str(path),
            ],
        )
    finally:
        if release is not None:
            release()
    assert "--db" in line and str(path) in line, line  # the field and the file
    for piece in expected:
        assert piece in line, line
    if before is not None:  # a foreign or broken file is left exactly as it was
        assert path.read_bytes() == before
    else:
        assert not path.exists() or path.is_dir() or not path.is_file()
    assert not list(tmp_path.rglob("*-journal"))


# ----------------------------------------------------------------------------------------
# The Python API: make_spec raises ValueError, one line naming the field and the value.

API = [
    (dict(scenario="nope"), ("scenario", "'nope'")),
    (dict(engine="havok"), ("engine", "'havok'")),
    (dict(dt="fast"), ("dt", "'fast'")),
    (dict(dt=None), ("dt", "None")),
    (dict(dt=0.0), ("dt", "0.0")),
    (dict(dt=-1e-3), ("dt", "-0.001")),
    (dict(dt=math.nan), ("dt", "nan")),
    (dict(dt=math.inf), ("dt", "inf")),
    (dict(dt=5e-324), ("dt = 5e-324", "steps")),
    (dict(dt=1e-12), ("dt = 1e-12", "at most")),
    (dict(dt=0.003), ("dt = 0.003", "does not divide", "duration = 20")),
    (dict(dt=30.0), ("dt = 30.0", "larger than the duration")),
    (dict(duration=0.0), ("duration", "0.0")),
    (dict(duration=math.nan), ("duration", "nan")),
    (dict(duration=1e300), ("duration = 1e+300", "steps")),
    (dict(duration=1.0005), ("duration = 1.0005", "does not divide")),
    (dict(params={"bob": 1}), ("parameter", "'bob'")),
    (dict(params={"theta0": "x"}), ("theta0", "'x'")),
    (dict(params={"theta0": math.inf}), ("theta0", "inf")),
    (dict(params={"length": 0}), ("length", "0")),
    (dict(params={"mass": -1}), ("mass", "-1")),
    (dict(params={"g": -9.81}), ("parameter g", "-9.81")),
    (dict(params={"theta0": math.pi}), ("theta0", "upright")),
    (dict(options={"speed": 2}), ("option", "'speed'")),
    (dict(options={"integrator": "Verlet"}), ("mujoco.integrator", "'Verlet'")),
    (dict(options={"stepping": "turbo"}), ("mujoco.stepping", "'turbo'")),
    (dict(options={"tolerance": -1.0}), ("mujoco.tolerance", ">= 0", "-1.0")),
    (dict(options={"tolerance": math.inf}), ("mujoco.tolerance", "finite", "inf")),
    (dict(options={"iterations": -3}), ("mujoco.iterations", ">= 1", "-3")),
    (dict(options={"iterations": 10.5}), ("mujoco.iterations", "whole number", "10.5")),
    (dict(engine="bullet", options={"erp": 1.5}), ("bullet.erp", "<= 1", "1.5")),
    (dict(engine="bullet", options={"erp": -0.5}), ("bullet.erp", ">= 0", "-0.5")),
    (dict(engine="bullet", options={"erp": "high"}), ("bullet.erp", "'high'")),
    (dict(engine="bullet", options={"solver_iterations": 0}), ("solver_iterations", "0")),
    (dict(engine="bullet", options={"coordinates": "polar"}), ("coordinates", "'polar'")),
    (dict(engine="pymunk", options={"iterations": 1.5}), ("pymunk.iterations", "1.5")),
    (dict(engine="textbook", options={"method": "euler"}), ("textbook.method", "'euler'")),
]


@pytest.mark.parametrize(
    ("changes", "expected"), API, ids=[",".join(f"{k}={v!r}" for k, v in c.items()) for c, _ in API]
)
def test_make_spec_refuses(changes, expected):
    arguments = {"scenario": "pendulum", "engine": "mujoco", "dt": 0.001, **changes}
    with pytest.raises(ValueError) as refused:
        make_spec(arguments.pop("scenario"), arguments.pop("engine"), **arguments)
    line = str(refused.value)
    assert "\n" not in line
    for piece in expected:
        assert piece in line, line


# ----------------------------------------------------------------------------------------
# The pytest plugin's mechval_run: a user's suite gets the same ValueError (pytester runs
# that suite in a real pytest subprocess, with the plugin loaded from its entry point).

PLUGIN = [
    ('"pendulum", "mujoco", dt=0.0', ("dt", "0.0")),
    ('"pendulum", "mujoco", dt=0.003, duration=1', ("dt = 0.003", "does not divide")),
    ('"pendulum", "mujoco", dt=1e-3, params={"mass": 0}', ("parameter mass", "0")),
    ('"pendulum", "bullet", dt=1e-3, options={"erp": 2}', ("bullet.erp", "2")),
    ('"pendulum", "mujoco", dt=5e-324', ("dt = 5e-324", "steps")),
    ('"pendulum", "warp", dt=1e-3', ("engine", "'warp'")),
    ('"cartpole", "mujoco", dt=1e-3', ("scenario", "'cartpole'")),
    ('"pendulum", "textbook", dt=1e-3, options={"method": "magic"}', ("method", "'magic'")),
]


def test_mechval_run_fixture_refuses(pytester):
    pytester.makepyfile(test_refusals=_plugin_suite())
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "test_refusals.py")
    result.assert_outcomes(passed=len(PLUGIN))


def _plugin_suite() -> str:
    rows = "\n".join(f"    (lambda run: run({call}), {expected!r})," for call, expected in PLUGIN)
    return f"""
import pytest

CASES = [
{rows}
]


@pytest.mark.parametrize(("call", "expected"), CASES)
def test_refused(mechval_run, call, expected):
    with pytest.raises(ValueError) as refused:
        call(mechval_run)
    line = str(refused.value)
    assert "\\n" not in line
    for piece in expected:
        assert piece in line, line
"""


def test_the_table_has_at_least_sixty_rows():
    assert len(RUN) + len(REPORT) + len(STORE) + len(API) + len(PLUGIN) >= 60


@pytest.mark.parametrize(
    "args",
    [
        ["compare", "a", "b", "--db", "{db}"],
        ["migrate", "--db", "{db}"],
        ["report", "--sweep", "x", "--db", "{db}", "--out", "{out}"],
    ],
    ids=["compare", "migrate", "report --sweep"],
)
def test_commands_that_read_refuse_a_missing_results_file_and_create_none(tmp_path, capsys, args):
    db, out = tmp_path / "missing.sqlite", tmp_path / "pages"
    filled = [a.format(db=db, out=out) for a in args]
    assert main(filled) == 2
    assert f"no results file at '{db}'" in capsys.readouterr().err
    assert not db.exists()


def test_teach_does_not_write_over_a_users_notebook(tmp_path, capsys):
    mine = tmp_path / "mine.ipynb"
    mine.write_text('{"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 4}\n')
    args = ["teach", "--out", str(tmp_path / "lesson"), "--notebook", str(mine)]
    assert main(args) == 2
    assert "not written by mechval" in capsys.readouterr().err
    assert json.loads(mine.read_text())["cells"] == []  # untouched, and nothing was computed
    assert not (tmp_path / "lesson").exists()


MECHVAL = str(Path(sys.executable).with_name("mechval"))


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
def test_a_full_stdout_is_one_line_and_exit_1():
    with open("/dev/full", "w") as full:
        done = subprocess.run([MECHVAL, "list"], stdout=full, stderr=subprocess.PIPE, text=True)
    assert done.returncode == 1
    assert done.stderr.strip().endswith("could not write to stdout: No space left on device")
    assert "Traceback" not in done.stderr


def test_a_reader_that_closes_stdout_early_is_one_line_and_exit_1():
    # `mechval list --format json | head -c 10`: the JSON is larger than a pipe's buffer.
    process = subprocess.Popen(
        [MECHVAL, "list", "--format", "json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    process.stdout.read(10)
    process.stdout.close()
    stderr = process.stderr.read().decode()
    assert process.wait() == 1
    assert "could not write to stdout: the reader closed it" in stderr
    assert "Traceback" not in stderr
