"""Verdicts: the one verdict function on constructed records, the band table's integrity,
and the index's matrix on a small real sweep."""

from __future__ import annotations

import math
from dataclasses import replace
from html.parser import HTMLParser

import pytest

from mechval.engines import ENGINES
from mechval.report import build_report
from mechval.runner import CRASHED, DIVERGED, ERROR, OK, UNSUPPORTED, RunRecord, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.bands import Band, BandRun, _by_coordinates, all_bands, find_band
from mechval.scenarios.base import Comparison, Kind
from mechval.verdicts import (
    COARSE,
    FAIL,
    KNOWN_LIMIT,
    NO_BAND,
    OFF,
    PASS,
    UNAVAILABLE,
    UNSUPPORTED_VERDICT,
    verdict,
    worst,
)

PERIOD = 2.0
"""A period, s, for the constructed records (any positive value reads the same)."""


def _record(status=OK, *, rel_error=1e-7, bound=1e-15, dt=1e-3, options=None, message=""):
    """A textbook pendulum record whose period has relative error ``rel_error`` and whose
    reference has absolute bound ``bound`` s (None: not stored)."""
    spec = make_spec(
        "pendulum", "textbook", dt=dt, duration=1.0, options=options or {"method": "rk4"}
    )
    measured = PERIOD * (1 + rel_error)
    period = Comparison(measured, PERIOD, abs(measured - PERIOD), rel_error, "", bound)
    observables = {
        name: Comparison.unavailable("the textbook ODE has none")
        for name in SCENARIOS["pendulum"].observable_names
    }
    observables["period"] = period
    return RunRecord(spec, "3", "t", status, observables, message=message)


BAND = Band(
    "pendulum",
    "period",
    "textbook",
    reason="a test band",
    options={"method": "rk4"},
    predicted=lambda run: 1e-6 / 3 * (run.dt / 1e-3) ** 4,
    model="(h / 1 ms)⁴ x 3.3e-7",
)
"""Predicts 3.3e-7 at dt = 1 ms; tolerance 3 x that = 1e-6."""


@pytest.mark.parametrize(
    "record, band, expected",
    [
        (_record(rel_error=5e-7), BAND, PASS),
        (_record(rel_error=1e-6), BAND, PASS),  # the band's edge is inside
        (_record(rel_error=3e-6), BAND, FAIL),
        (_record(rel_error=5e-7), None, NO_BAND),
        # bound 1e-9 s of 2 s = 5e-10 relative: >= 1e-6 / 100? no: 5e-10 < 1e-8, a pass
        (_record(rel_error=5e-7, bound=1e-9), BAND, PASS),
        # bound 1e-7 s = 5e-8 relative, above band / 100 = 1e-8: too coarse to certify
        (_record(rel_error=5e-7, bound=1e-7), BAND, COARSE),
        # outside the band by more than the bound: a failure whatever the reference's error
        (_record(rel_error=3e-6, bound=1e-7), BAND, FAIL),
        # outside the band, but by less than the coarse bound: cannot tell
        (_record(rel_error=1.02e-6, bound=1e-7), BAND, COARSE),
        (_record(rel_error=5e-7, bound=None), BAND, COARSE),  # an older store kept none
        (_record(rel_error=3e-6, bound=None), BAND, FAIL),
        (_record(UNSUPPORTED, message="not here"), BAND, UNSUPPORTED_VERDICT),
        (_record(UNSUPPORTED, message="not here"), None, UNSUPPORTED_VERDICT),
        (_record(DIVERGED, message="blew up"), BAND, FAIL),
        (_record(ERROR, message="engine raised"), BAND, FAIL),
        (_record(CRASHED, message="SIGSEGV"), BAND, FAIL),
        (_record(DIVERGED, message="blew up"), None, NO_BAND),
    ],
    ids=[
        "inside",
        "at-the-edge",
        "outside",
        "no-band",
        "fine-reference",
        "coarse-reference",
        "fail-beyond-the-bound",
        "fail-within-the-bound",
        "bound-not-stored",
        "fail-bound-not-stored",
        "unsupported",
        "unsupported-no-band",
        "diverged",
        "error",
        "crashed",
        "diverged-no-band",
    ],
)
def test_each_verdict(record, band, expected):
    judged = verdict(record, "period", band=band)
    assert judged.verdict == expected
    if record.status in (DIVERGED, ERROR, CRASHED, UNSUPPORTED):
        assert record.message in judged.why
    if expected in (PASS, FAIL) and record.status == OK:
        assert judged.error == pytest.approx(record.observables["period"].rel_error)
        assert judged.tolerance == pytest.approx(1e-6)
        assert judged.predicted == pytest.approx(1e-6 / 3)


def test_an_unavailable_observable_is_not_judged_and_says_why():
    judged = verdict(_record(), "tension", band=BAND)
    assert judged.verdict == UNAVAILABLE and judged.why == "the textbook ODE has none"


def test_the_band_table_is_looked_up_when_none_is_given():
    record = _record(rel_error=5e-11)
    band = find_band(
        "pendulum", "period", "textbook", record.spec.options, 1e-3, record.spec.params
    )
    assert band is not None and verdict(record, "period").band == band
    # Past every band's dt range (RK4's are written up to a few ms) none is written.
    assert verdict(_record(dt=0.1), "period").verdict == NO_BAND


@pytest.mark.parametrize(
    ("rel_error", "expected"),
    [(5e-7, PASS), (3.4e-9, PASS), (3.2e-9, OFF), (1e-12, OFF), (1.1e-6, FAIL)],
    ids=["near", "100x-below", "past-100x-below", "far-below", "above"],
)
def test_a_prediction_fails_both_ways(rel_error, expected):
    """Tolerance 1e-6, prediction 3.3e-7: an error over 100 times below the prediction
    means the error model is wrong (the band could not fail)."""
    judged = verdict(_record(rel_error=rel_error), "period", band=BAND)
    assert judged.verdict == expected, judged.why


def test_a_prediction_scales_with_the_run():
    """The model is a formula in dt: at 2 ms it predicts 16 times more."""
    judged = verdict(_record(rel_error=5e-6, dt=2e-3), "period", band=BAND)
    assert judged.verdict == PASS
    assert judged.predicted == pytest.approx(16e-6 / 3) and judged.tolerance == pytest.approx(16e-6)


def test_an_exact_prediction_passes_only_an_exact_result():
    """A prediction of exactly 0 (a conserved quantity an engine keeps to the bit) passes
    an error of 0 or within the reference's own rounding, and fails anything more."""
    exact = replace(BAND, predicted=lambda run: 0.0, model="exactly 0")
    assert verdict(_record(rel_error=0.0, bound=0.0), "period", band=exact).verdict == PASS
    assert verdict(_record(rel_error=1e-16, bound=1e-15), "period", band=exact).verdict == PASS
    assert verdict(_record(rel_error=1e-12, bound=1e-15), "period", band=exact).verdict == FAIL


def test_a_known_limit_is_its_own_verdict():
    limit = replace(BAND, known_limit="the engine's measured shortfall")
    assert verdict(_record(rel_error=5e-7), "period", band=limit).verdict == KNOWN_LIMIT
    assert verdict(_record(rel_error=3e-6), "period", band=limit).verdict == FAIL


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"safety": 4.0}, "safety must be in"),
        ({"safety": 0.5}, "safety must be in"),
        ({"model": ""}, "needs its model"),
        ({"reason": ""}, "needs its reason"),
        ({"predicted": None}, "needs its error model"),
    ],
)
def test_a_band_refuses_what_is_not_a_prediction(changes, message):
    with pytest.raises(ValueError, match=message):
        replace(BAND, **changes)


def test_worst_puts_a_failure_first():
    assert worst([PASS, NO_BAND, FAIL, UNAVAILABLE]) == FAIL
    assert worst([PASS, NO_BAND]) == PASS
    assert worst([NO_BAND, UNAVAILABLE]) == NO_BAND
    assert worst([]) is None


# --- the band table ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "band", all_bands(), ids=lambda b: f"{b.scenario}-{b.observable}-{b.engine}"
)
def test_every_band_names_real_things_and_says_why(band):
    scenario = SCENARIOS[band.scenario]
    assert band.observable in scenario.observable_names
    assert band.engine in ENGINES
    assert band.engine not in scenario.unsupported, "a band for an engine that cannot run it"
    # Its option values are ones the engine accepts (raises naming the option otherwise).
    resolved = ENGINES[band.engine].check_options(band.options)
    assert all(resolved[key] == value for key, value in band.options.items())
    words = len(f"{band.reason} {band.model}".split())
    assert words >= 8, "a reason and model a user can check, not a label"
    assert 0 <= band.dt_min < band.dt_max
    params = scenario.params_type.field_names()
    assert all(name in params and low <= high for name, (low, high) in band.params.items())
    assert band.claim == "" or band.claim in {c.name for c in scenario.all_claims()}, (
        "a band cites a claim its scenario declares"
    )
    kind = scenario.observable(band.observable).kind
    # Its prediction for a case of the report inside its ranges, on the scale the kind
    # reads: a flag must match; a relative error past 1 and a wrapped angle past π mean
    # nothing (0 is allowed: a case where the observable does not arise, an exact result).
    plan = scenario.report_plan()
    cases = [
        case
        for case in plan.cases
        if all(
            low <= scenario.make_params(case.params).as_dict()[name] <= high
            for name, (low, high) in band.params.items()
        )
    ]
    if not cases:
        return  # judged on the report's sweeps only
    dt = min(max(plan.dt, band.dt_min), band.dt_max)
    run = BandRun(scenario.make_params(cases[0].params), dt, plan.duration, resolved, {})
    try:
        predicted = band.prediction(run)
    except (KeyError, ValueError, ZeroDivisionError):
        return  # a model that needs the built model's facts: judged on real runs only
    if math.isinf(predicted):
        return  # the model has nothing for a case where the observable does not arise
    assert predicted >= 0
    if kind is Kind.FLAG:
        assert predicted == 0
    elif kind is Kind.RELATIVE:
        assert predicted <= 1  # 1: the observable is lost altogether (no rebound)
    elif kind is Kind.ANGLE:
        assert predicted < math.pi


def test_no_band_is_written_twice():
    keys = [
        (
            b.scenario,
            b.observable,
            b.engine,
            tuple(sorted(b.options.items())),
            b.dt_min,
            b.dt_max,
            tuple(sorted(b.params.items())),
        )
        for b in all_bands()
    ]
    assert len(keys) == len(set(keys))


def test_no_band_is_hidden_behind_an_earlier_one():
    """First match wins: an earlier band at least as wide in every respect would make a
    later one dead text."""
    for later_index, later in enumerate(all_bands()):
        for earlier in all_bands()[:later_index]:
            covers = (
                (earlier.scenario, earlier.observable, earlier.engine)
                == (later.scenario, later.observable, later.engine)
                and all(later.options.get(k) == v for k, v in earlier.options.items())
                and earlier.dt_min <= later.dt_min
                and earlier.dt_max >= later.dt_max
                and all(
                    name in later.params
                    and low <= later.params[name][0]
                    and later.params[name][1] <= high
                    for name, (low, high) in earlier.params.items()
                )
            )
            assert not covers, f"{later} is hidden behind {earlier}"


# --- the index's matrix, on a small real sweep ------------------------------------------


class _Cells(HTMLParser):
    """The <td> cells of an HTML page: their attributes, link and text; and every id."""

    def __init__(self):
        super().__init__()
        self.cells: list[dict] = []
        self.ids: set[str] = set()
        self._cell: dict | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "td":
            self._cell = {
                "class": attrs.get("class", ""),
                "title": attrs.get("title", ""),
                "href": None,
                "text": "",
            }
        elif tag == "a" and self._cell is not None:
            self._cell["href"] = attrs.get("href")

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self.cells.append(self._cell)
            self._cell = None


def _parse(path) -> _Cells:
    parser = _Cells()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def _wrong_pymunk_period(band: Band) -> Band:
    """pymunk's period band made to predict 1e-12: far below what its pin joint does."""
    if (band.observable, band.engine) != ("period", "pymunk"):
        return band
    return replace(band, predicted=lambda run: 1e-12, model="1e-12 (a test's wrong model)")


@pytest.fixture(scope="module")
def quick_pendulum(tmp_path_factory):
    """The pendulum's quick report (dt = 5 ms, 5 s; about 15 s on two cores), with pymunk's
    period band made wrong so that the matrix has a failure to show (every real band
    holds: tests/test_band_predictions.py)."""
    root = tmp_path_factory.mktemp("verdicts")
    pendulum = SCENARIOS["pendulum"]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pendulum, "bands", tuple(map(_wrong_pymunk_period, pendulum.bands)))
        _by_coordinates.cache_clear()
        try:
            out = build_report(
                ["pendulum"], name="v", db=root / "r.sqlite", out_dir=root / "out", quick=True
            )
        finally:
            _by_coordinates.cache_clear()
    return out


def test_the_index_matrix_shows_failures_with_number_and_band_and_links_to_rows(quick_pendulum):
    index = _parse(quick_pendulum / "index.html")
    page = _parse(quick_pendulum / "pendulum" / "index.html")
    # The matrix's cells link to the rows they judge; the settings table's below do not.
    matrix = [c for c in index.cells if c["class"].startswith("verdict-") and c["href"]]
    assert len(matrix) == len(ENGINES)  # one scenario, one cell per engine
    failing = [c for c in matrix if c["class"] == "verdict-fail"]
    assert failing, "the quick pendulum has a failing engine (pymunk's period, made wrong)"
    for cell in failing:
        assert "> band" in cell["text"]
        error, band = (
            cell["text"].split(" > band ")[0].split()[-1],
            cell["text"].split(" > band ")[1].split()[0],
        )
        assert float(error) > float(band)
    for cell in matrix:
        page_name, anchor = cell["href"].split("#")
        assert page_name == "pendulum/index.html"
        assert anchor in page.ids, f"the matrix links to a row that does not exist: {anchor}"
    verdict_cells = [c for c in page.cells if c["class"].startswith("verdict-")]
    assert {c["class"] for c in verdict_cells} >= {"verdict-pass", "verdict-fail"}
    assert all(c["title"] for c in verdict_cells), "every verdict says on hover what decided it"
    markdown = (quick_pendulum / "README.md").read_text(encoding="utf-8")
    assert "| scenario | mujoco | bullet | pymunk | textbook |" in markdown
    assert "(pendulum/README.md)" in markdown
