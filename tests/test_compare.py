"""``mechval compare``: matching, threshold, floors, exit status, one and two stores, JSON
and the page, on real runs of the textbook integrators stored in real SQLite files.

The settings tests at the end compare real MuJoCo sweeps of the pendulum that differ in
one option (``tolerance`` 0, which changes nothing there; the RK4 integrator); a verdict
flip is forced by a monkeypatched band, the only way to make these real records fail.

Sweep ``rk4`` and its rerun ``rk4-again`` are real runs of the same specs: textbook RK4 is
deterministic, so they must compare equal. A second engine version cannot be installed
in a test, so the store ``relabelled.sqlite`` holds sweep ``new``: the real records of
textbook *explicit Euler* at the same dt, written under RK4's spec with engine version
``relabelled explicit_euler``. Every error in it was measured; only its label is changed,
and only here, to test the matching logic on an engine that got worse.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json

import pytest

from mechval.cli import main
from mechval.compare import (
    BETTER,
    DEFAULT_FLOOR,
    FAILING,
    PASSING,
    WORSE,
    Side,
    change_text,
    classify,
    compare_sweeps,
    error_for,
    floor_of,
    observable_spec,
    run_key,
)
from mechval.runner import OK
from mechval.scenarios import SCENARIOS
from mechval.scenarios.bands import _by_coordinates
from mechval.store import ResultsStore
from mechval.verdicts import verdict

RUN = ["run", "--scenario", "pendulum", "--engine", "textbook", "--dt", "0.02", "0.01"]
RUN += ["--duration", "4", "--quiet", "--format", "json"]
RELABELLED = "relabelled explicit_euler"


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """``one.sqlite`` (sweeps rk4, rk4-again, euler) and ``relabelled.sqlite`` (sweep new)."""
    root = tmp_path_factory.mktemp("compare")
    one, two = root / "one.sqlite", root / "relabelled.sqlite"
    for sweep, method in (("rk4", "rk4"), ("rk4-again", "rk4"), ("euler", "explicit_euler")):
        argv = [*RUN, "--option", f"textbook.method={method}", "--db", str(one)]
        assert main([*argv, "--sweep", sweep]) == 0
    argv = [*RUN, "--option", "textbook.method=velocity_verlet", "--db", str(one)]
    assert main([*argv, "--sweep", "verlet"]) == 0
    with ResultsStore(one) as store:
        rk4 = {run.record.spec.dt: run.record for run in store.runs(sweep="rk4")}
        euler = {run.record.spec.dt: run.record for run in store.runs(sweep="euler")}
        for record in (*rk4.values(), *euler.values()):  # two option sets in one sweep
            store.add_run(record, sweep="mixed")
    with ResultsStore(two) as store:
        for dt, record in rk4.items():
            relabelled = dataclasses.replace(euler[dt], spec=record.spec, engine_version=RELABELLED)
            store.add_run(relabelled, sweep="new")
    return {"one": str(one), "two": str(two), "rk4": rk4, "euler": euler, "root": root}


def _compare(capsys, *argv) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main(["compare", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_classify_threshold_and_floor():
    # 10 % threshold: 1.05 is within it, 1.2 is beyond, both ways.
    assert classify(1.0, 1.05, threshold=0.1, floor=0) is None
    assert classify(1.0, 1.2, threshold=0.1, floor=0) == WORSE
    assert classify(1.2, 1.0, threshold=0.1, floor=0) == BETTER
    # Two round-off errors (x3 apart) do not count once raised to the floor...
    assert classify(1e-16, 3e-16, threshold=0.1, floor=1e-12) is None
    # ...but a change from the floor to above it does.
    assert classify(1e-16, 1e-9, threshold=0.1, floor=1e-12) == WORSE
    assert classify(1e-16, 3e-16, threshold=0.1, floor=0) == WORSE
    # A flag (0 match, 1 mismatch) going wrong, an error becoming unavailable.
    assert classify(0.0, 1.0, threshold=0.1, floor=DEFAULT_FLOOR) == WORSE
    assert classify(0.5, None, threshold=0.1, floor=0) == WORSE
    assert classify(None, 0.5, threshold=0.1, floor=0) == BETTER
    assert classify(None, None, threshold=0.1, floor=0) is None


def test_floor_is_the_larger_of_the_absolute_and_the_convergence_floor():
    period = observable_spec("pendulum", "period")  # convergence floor 5e-14
    drift = observable_spec("pendulum", "energy_drift")  # none
    assert floor_of(period, 1e-15) == period.convergence_floor
    assert floor_of(period, 1e-12) == 1e-12
    assert floor_of(drift, 1e-12) == 1e-12


def test_rerun_of_the_same_specs_in_one_store_changes_nothing(stores, capsys):
    status, out, _ = _compare(capsys, "rk4", "rk4-again", "--db", stores["one"])
    assert status == 0
    assert "2 runs matched" in out and "0 worse, 0 better" in out
    assert "A: sweep rk4 in" in out and "textbook" in out


def test_worse_in_a_second_store_exits_1_and_says_what(stores, capsys):
    status, out, _ = _compare(capsys, "rk4", "new", "--db", stores["one"], "--db", stores["two"])
    assert status == 1
    # Explicit Euler's energy drift at dt = 0.02 over 4 s is far above RK4's: listed with
    # both errors and both versions.
    spec = observable_spec("pendulum", "energy_drift")
    old = error_for(spec, stores["rk4"][0.02].observables["energy_drift"])
    new = error_for(spec, stores["euler"][0.02].observables["energy_drift"])
    assert new > 10 * old
    (line,) = [line for line in out.splitlines() if "dt=0.02 " in line and "energy_drift" in line]
    assert line.startswith("worse")
    assert f"{old:.3g} -> {new:.3g}" in line
    assert RELABELLED in line and stores["rk4"][0.02].engine_version in line


def test_the_other_way_round_only_got_better_and_exits_0(stores, capsys):
    status, out, _ = _compare(capsys, "new", "rk4", "--db", stores["two"], "--db", stores["one"])
    assert status == 0
    assert out.count("\nbetter") >= 1 and "\nworse" not in out and " 0 worse" in out


def test_json_lists_every_change_as_classify_reads_the_stored_errors(stores, capsys):
    status, out, _ = _compare(
        capsys, "rk4", "new", "--db", stores["one"], "--db", stores["two"], "--format", "json"
    )
    report = json.loads(out)
    assert status == report["exit_status"] == 1
    assert report["a"]["engine_versions"] == {"textbook": stores["rk4"][0.02].engine_version}
    assert report["b"]["engine_versions"] == {"textbook": RELABELLED}
    expected = {WORSE: set(), BETTER: set()}
    compared = 0
    for dt, before in stores["rk4"].items():
        after = stores["euler"][dt]
        for name in before.observables:
            spec = observable_spec("pendulum", name)
            old, new = (
                error_for(spec, before.observables[name]),
                error_for(spec, after.observables[name]),
            )
            if old is None and new is None:
                continue
            compared += 1
            direction = classify(old, new, threshold=0.1, floor=floor_of(spec, DEFAULT_FLOOR))
            # judged as RK4 (the spec it is stored under): a flip is worse whatever the ratio
            if verdict(before, name).verdict in PASSING and verdict(after, name).verdict in (
                FAILING
            ):
                direction = WORSE
            if direction:
                expected[direction].add((dt, name))
    assert report["compared"] == compared and report["matched"] == 2
    for direction in (WORSE, BETTER):
        assert {(c["dt"], c["observable"]) for c in report[direction]} == expected[direction]
    assert expected[WORSE], "explicit Euler must be worse than RK4 somewhere"


def test_threshold_decides_at_the_measured_ratio(stores):
    with ResultsStore(stores["one"]) as one, ResultsStore(stores["two"]) as two:
        a, b = Side.load(one, "rk4"), Side.load(two, "new")
    ratios = [c.ratio for c in compare_sweeps(a, b).worse if c.ratio is not None]
    largest = max(ratios)
    # Just below the largest measured ratio that one change still counts, just above none
    # but the verdict flips, which count whatever the threshold.
    assert compare_sweeps(a, b, threshold=largest * 0.99 - 1).worse
    above = compare_sweeps(a, b, threshold=largest * 1.01 - 1)
    assert not [c for c in above.worse if c.ratio and not c.flip]
    assert {id(c.old) for c in above.flips} == {id(c.old) for c in compare_sweeps(a, b).flips}


def test_status_change_counts_as_worse(stores, tmp_path):
    """A run that raised in B where A's was ok: worse, whatever its errors."""
    path = tmp_path / "errored.sqlite"
    with ResultsStore(path) as store:
        for record in stores["rk4"].values():
            broken = dataclasses.replace(
                record,
                status="error",
                message="relabelled: an engine that raised",
                observables={
                    n: type(c)(None, None, None, None) for n, c in record.observables.items()
                },
            )
            store.add_run(broken, sweep="broken")
        b = Side.load(store, "broken")
    with ResultsStore(stores["one"]) as one:
        result = compare_sweeps(Side.load(one, "rk4"), b)
    assert result.exit_status == 1
    assert {(c.observable, c.new.record.status) for c in result.worse} == {(None, "error")}
    assert len(result.worse) == 2 and result.compared == 0
    assert all(c.old.record.status == OK for c in result.worse)
    # A raised run fails every band it had: each passing observable of A's run flipped.
    for change in result.worse:
        names = change.old.record.observables
        assert change.flipped == tuple(
            n
            for n in names
            if verdict(change.old.record, n).verdict in PASSING
            and verdict(change.new.record, n).verdict in FAILING
        )
        assert change.flipped and change.new_verdict == "fail"
    assert result.flipped == sum(len(c.flipped) for c in result.worse)
    with ResultsStore(stores["one"]) as one:
        assert compare_sweeps(Side.load(one, "rk4"), b, gate="verdict").exit_status == 1


def test_runs_on_one_side_are_listed_not_counted(stores, tmp_path, capsys):
    db = str(tmp_path / "partial.sqlite")
    argv = [*RUN, "--option", "textbook.method=rk4", "--db", db, "--sweep", "part"]
    argv[argv.index("0.02") : argv.index("0.01") + 1] = ["0.01", "0.005"]
    assert main(argv) == 0
    status, out, _ = _compare(capsys, "rk4", "part", "--db", stores["one"], "--db", db)
    assert status == 0
    assert "1 runs matched" in out and "1 runs only in A, 1 only in B" in out
    assert "only in A: pendulum [textbook rk4]" in out and "dt=0.02 " in out
    assert "only in B: " in out and "dt=0.005 " in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["rk4", "nosuch"], "holds no sweep 'nosuch'; it holds rk4, rk4-again, euler, verlet"),
        (["mixed", "verlet"], "the option sets differ for textbook (A 2, B 1): runs pair"),
        (["rk4", "rk4", "--threshold", "-1"], "--threshold must be a finite number >= 0"),
        (["rk4", "rk4", "--floor", "x"], "--floor must be a number, got 'x'"),
    ],
)
def test_bad_input_exits_2_with_one_line(stores, capsys, argv, message):
    status, out, err = _compare(capsys, *argv, "--db", stores["one"])
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1 and not out


def test_three_stores_are_refused(stores, capsys):
    status, _, err = _compare(capsys, "a", "b", *["--db", stores["one"]] * 3)
    assert status == 2 and "--db is given 3 times" in err


def test_page_says_what_got_worse(stores, tmp_path, capsys):
    out_dir = tmp_path / "page"
    argv = ["rk4", "new", "--db", stores["one"], "--db", stores["two"], "--out", str(out_dir)]
    status, _, _ = _compare(capsys, *argv)
    assert status == 1
    markdown = (out_dir / "README.md").read_text(encoding="utf-8")
    assert "Gate error: `mechval compare --gate error` exits with status 1" in markdown
    worse = markdown.split("## 2. Got worse")[1].split("## 3.")[0]
    assert "energy_drift (deviation (reference 0))" in worse and RELABELLED in worse
    assert "verdict A" in worse and "verdict B" in worse
    assert (out_dir / "compare-pendulum.png").read_bytes().startswith(b"\x89PNG")
    assert "data:image/png;base64," in (out_dir / "index.html").read_text(encoding="utf-8")


def test_user_folder_is_refused_before_reading_anything(stores, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    status, _, err = _compare(capsys, "rk4", "rk4-again", "--db", stores["one"], "--out", str(mine))
    assert status == 2 and "--out:" in err and "was not written by mechval" in err


def test_run_key_ignores_versions_and_sweep(stores):
    with ResultsStore(stores["one"]) as one, ResultsStore(stores["two"]) as two:
        (old, *_), (new, *_) = one.runs(sweep="rk4"), two.runs(sweep="new")
    assert old.record.engine_version != new.record.engine_version
    assert run_key(old) == run_key(new)


def test_a_changed_scenario_version_is_named_beside_the_change(stores, tmp_path):
    """A reference that changed between the sweeps may explain a change: it is said."""
    path = tmp_path / "rescenario.sqlite"
    with ResultsStore(path) as store:
        for dt, record in stores["rk4"].items():
            moved = dataclasses.replace(
                stores["euler"][dt], spec=record.spec, scenario_version="relabelled-2"
            )
            store.add_run(moved, sweep="moved")
        b = Side.load(store, "moved")
    with ResultsStore(stores["one"]) as one:
        result = compare_sweeps(Side.load(one, "rk4"), b)
    old_version = stores["rk4"][0.02].scenario_version
    assert result.worse
    for change in result.worse:
        assert f"scenario v{old_version} -> vrelabelled-2: " in change_text(change)
        assert change.to_json()["new_scenario_version"] == "relabelled-2"


# Settings changes on real MuJoCo runs: sweeps "euler" (the default option set), "tol0"
# (solver tolerance 0: the pendulum is a hinge with no constraint rows, so the solver has
# nothing to iterate on and the option changes nothing) and "rk4" (the RK4 integrator).
MUJOCO = ["run", "--scenario", "pendulum", "--engine", "mujoco", "--dt", "0.01", "0.005"]
MUJOCO += ["--duration", "4", "--quiet", "--format", "json"]


@pytest.fixture(scope="module")
def mujoco_store(tmp_path_factory):
    db = str(tmp_path_factory.mktemp("compare-mujoco") / "mujoco.sqlite")
    for sweep, options in (
        ("euler", []),
        ("tol0", ["--option", "mujoco.tolerance=0"]),
        ("rk4", ["--option", "mujoco.integrator=RK4"]),
    ):
        assert main([*MUJOCO, *options, "--db", db, "--sweep", sweep]) == 0
    return db


def _sides(db, a, b):
    with ResultsStore(db) as store:
        return Side.load(store, a), Side.load(store, b)


@contextlib.contextmanager
def _euler_period_band(predicted):
    """The pendulum's MuJoCo Euler period band with its prediction replaced by
    ``predicted(run, original)``: the way to make a real record fail a band (every real
    band holds on these runs). The band lookup's cache is cleared on the way in and out."""
    pendulum = SCENARIOS["pendulum"]
    patched = tuple(
        dataclasses.replace(b, predicted=lambda run, original=b.predicted: predicted(run, original))
        if (b.observable, b.engine, dict(b.options))
        == ("period", "mujoco", {"integrator": "Euler"})
        else b
        for b in pendulum.bands
    )
    assert patched != pendulum.bands, "the pendulum has a MuJoCo Euler period band"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pendulum, "bands", patched)
        _by_coordinates.cache_clear()
        try:
            yield
        finally:
            _by_coordinates.cache_clear()


def test_an_option_that_changes_nothing_pairs_and_passes_both_gates(mujoco_store, capsys):
    a, b = _sides(mujoco_store, "euler", "tol0")
    # Tolerance 0 changes no error of the pendulum: measured, every error equal.
    for before, after in compare_sweeps(a, b).pairs:
        assert before.record.spec.options["tolerance"] == 1e-8
        assert after.record.spec.options["tolerance"] == 0
        for name, comparison in before.record.observables.items():
            spec = observable_spec("pendulum", name)
            assert error_for(spec, comparison) == error_for(spec, after.record.observables[name])
    for gate in ("error", "verdict"):
        status, out, _ = _compare(capsys, "euler", "tol0", "--db", mujoco_store, "--gate", gate)
        assert status == 0
        assert "2 runs matched" in out and "0 worse, 0 better" in out
        assert (
            "options of mujoco differ, its runs matched across them: A mujoco Euler "
            "(tolerance=1e-08) -> B mujoco Euler tolerance=0 (tolerance=0.0)" in out
        )
        assert f"gate {gate}: exit 0" in out
    status, out, _ = _compare(capsys, "euler", "tol0", "--db", mujoco_store, "--format", "json")
    report = json.loads(out)
    assert status == report["exit_status"] == 0 and report["matched"] == 2
    changed = report["options_changed"]
    assert changed["engine"] == "mujoco" and changed["differences"] == {"tolerance": [1e-8, 0.0]}
    assert changed["a"]["tolerance"] == 1e-8 and changed["b"]["tolerance"] == 0.0
    assert (changed["a_label"], changed["b_label"]) == ("mujoco Euler", "mujoco Euler tolerance=0")


def test_worse_errors_with_the_same_verdicts_fail_only_the_error_gate(mujoco_store, capsys):
    """RK4 -> Euler: every error grows by orders of magnitude, yet each stays in its band."""
    a, b = _sides(mujoco_store, "rk4", "euler")
    result = compare_sweeps(a, b)
    assert result.worse and not result.flips and result.matched == 2
    for change in result.changes:  # both verdicts, as mechval.verdicts judges the records
        assert change.old_verdict == verdict(change.old.record, change.observable).verdict
        assert change.new_verdict == verdict(change.new.record, change.observable).verdict
        assert change.old_verdict in PASSING and change.new_verdict in PASSING
    status, out, _ = _compare(capsys, "rk4", "euler", "--db", mujoco_store)
    assert status == 1 and "gate error: exit 1" in out  # the default gate
    status, out, _ = _compare(capsys, "rk4", "euler", "--db", mujoco_store, "--gate", "verdict")
    assert status == 0 and "gate verdict: exit 0" in out
    assert "pendulum [mujoco RK4 -> mujoco Euler]" in out and "; verdict pass -> pass" in out
    status, out, _ = _compare(
        capsys, "rk4", "euler", "--db", mujoco_store, "--format", "json", "--gate", "verdict"
    )
    report = json.loads(out)
    assert status == report["exit_status"] == 0 and report["gate"] == "verdict"
    assert report["flips"] == 0 and len(report["worse"]) == len(result.worse)
    for change in report["worse"]:
        assert change["old_verdict"] == change["new_verdict"] == "pass" and not change["flip"]
        assert change["options"]["integrator"] == "RK4"
        assert change["new_options"]["integrator"] == "Euler"


def test_a_flip_within_the_threshold_is_worse_listed_first_and_fails_the_verdict_gate(
    mujoco_store, capsys
):
    """Euler -> tolerance 0 changes no error (ratio 1), but with the period band made to
    predict 1e-20 at tolerance 0 (its real prediction elsewhere) B's periods fail it: a
    pass -> fail flip, worse whatever the threshold, and the one thing --gate verdict
    exits 1 on."""

    def predicted(run, original):
        return 1e-20 if run.options["tolerance"] == 0 else original(run)

    with _euler_period_band(predicted):
        a, b = _sides(mujoco_store, "euler", "tol0")
        result = compare_sweeps(a, b, threshold=1e9, gate="verdict")
        assert result.exit_status == 1
        assert [(c.observable, c.ratio, c.old_verdict, c.new_verdict) for c in result.worse] == [
            ("period", 1.0, "pass", "fail")
        ] * 2
        assert result.worse == result.flips and not result.better
        for gate in ("verdict", "error"):
            status, out, _ = _compare(
                capsys, "euler", "tol0", "--db", mujoco_store, "--gate", gate, "--threshold", "1e9"
            )
            assert status == 1 and f"gate {gate}: exit 1" in out
        flips = [line for line in out.splitlines() if line.startswith("worse")]
        assert len(flips) == 2
        assert all("(x1); verdict pass -> fail FLIP" in line for line in flips)
        assert "2 verdicts flipped from pass to fail" in out
    assert not compare_sweeps(a, b, gate="verdict").changes  # the real band: nothing flips


def test_flips_come_first_among_larger_changes(mujoco_store, capsys, tmp_path):
    """RK4 -> Euler with Euler's period band predicting 1e-20 (RK4's band untouched): the
    period changes flip and are listed before the larger energy and phase changes."""
    with _euler_period_band(lambda run, original: 1e-20):
        a, b = _sides(mujoco_store, "rk4", "euler")
        result = compare_sweeps(a, b)
        assert {c.observable for c in result.flips} == {"period"} and len(result.flips) == 2
        assert result.worse[:2] == result.flips and len(result.worse) > 2
        assert max(c.ratio for c in result.worse[2:]) > max(c.ratio for c in result.flips)
        out_dir = tmp_path / "page"
        argv = ["rk4", "euler", "--db", mujoco_store, "--gate", "verdict", "--out", str(out_dir)]
        status, out, _ = _compare(capsys, *argv)
        assert status == 1
        worse = [line for line in out.splitlines() if line.startswith("worse")]
        assert all("period" in line and "FLIP" in line for line in worse[:2])
        assert not any("FLIP" in line for line in worse[2:])
        markdown = (out_dir / "README.md").read_text(encoding="utf-8")
        assert "2 verdicts flipped from pass to fail. Gate verdict" in markdown
        table = markdown.split("## 2. Got worse")[1].split("## 3.")[0]
        rows = [row for row in table.splitlines() if row.startswith("| pendulum")]
        assert len(rows) == len(result.worse)
        assert all("flip: period" in row for row in rows[:2])
        assert not any("flip:" in row for row in rows[2:])
        assert "mujoco RK4 → mujoco Euler" in rows[0]


def test_two_option_sets_on_one_side_are_not_paired_across(stores):
    """Which of A's two textbook methods would stand for B's one is a guess: refused."""
    with ResultsStore(stores["one"]) as store:
        mixed, verlet, rk4 = (Side.load(store, s) for s in ("mixed", "verlet", "rk4"))
    with pytest.raises(ValueError, match=r"textbook \(A 2, B 1\)"):
        compare_sweeps(mixed, verlet)
    # The sweeps in one method each do pair, by scenario, params, engine, dt and duration.
    result = compare_sweeps(rk4, verlet)
    assert result.matched == 2 and result.options.engine == "textbook"
    assert result.options.differences() == {"method": ("rk4", "velocity_verlet")}
