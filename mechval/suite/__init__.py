"""The benchmark suite users run: ``pytest --pyargs mechval.suite``.

Accuracy checks (``test_accuracy.py``): one test per band of
:mod:`mechval.scenarios.bands`, i.e. per scenario × observable × engine (× option set,
dt range, case), each a short real run of the installed engine judged by
:func:`mechval.verdicts.verdict`: a record outside its band FAILS. The scenarios an
engine cannot express (pymunk is 2-D, say) are ``xfail`` with the reason, strictly: the
day the engine can, the test reports it. ``--mechval-engine NAME`` (repeatable) selects
engines; an engine that is not installed is skipped, saying how to install it.

Speed (``test_speed.py``): one pytest-benchmark per engine on the pendulum.

Each check runs every case of the scenario's report plans (its dt and duration) inside
the band's parameter ranges, at the plan's dt where the band covers it, else the quick
plan's, else none (the check says so), and judges each where the observable exists (a
block that sticks has no sliding acceleration), as the report does. Runs are shared
between the checks that need the same one.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mechval.engines import ENGINES
from mechval.runner import RunRecord, RunSpec, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.bands import Band, all_bands


@dataclass(frozen=True)
class Check:
    """One accuracy check: a band and the runs that can test it."""

    band: Band
    """The band judged."""
    number: int
    """The band's number in the table (B1 first), as the report names it."""
    specs: tuple[RunSpec, ...]
    """The runs, one per case of the plans inside the band's ranges, in plan order; each
    whose observable exists is judged. Empty: see ``why``."""
    why: str = ""
    """Why there is no run."""

    @property
    def id(self) -> str:
        """The test id: scenario-observable-engine[-option values]-B<number>."""
        band = self.band
        options = "".join(f"-{value}" for value in band.options.values())
        return f"{band.scenario}-{band.observable}-{band.engine}{options}-B{self.number}"


def _inside(band: Band, params: Mapping[str, float]) -> bool:
    return all(low <= params[name] <= high for name, (low, high) in band.params.items())


def check_of(band: Band, number: int) -> Check:
    """The runs that can test ``band`` (see the module's docstring for how they are
    chosen)."""
    scenario = SCENARIOS[band.scenario]
    full, quick = scenario.report_plan(), scenario.report_plan(quick=True)
    dt = next(
        (dt for dt in (full.dt, quick.dt) if band.dt_min <= dt <= band.dt_max),
        None,
    )
    if dt is None:
        return Check(band, number, (), "neither plan's dt nor its own lies in its dt range")
    specs: dict[str, RunSpec] = {}
    for case in (*full.cases, *quick.cases):
        if not _inside(band, scenario.make_params(case.params).as_dict()):
            continue
        spec = make_spec(
            band.scenario,
            band.engine,
            dt=dt,
            duration=full.duration,
            params=case.params,
            options=band.options,
        )
        specs.setdefault(spec.params_key(), spec)
    if not specs:
        return Check(band, number, (), "no case of the report plans lies in its ranges")
    return Check(band, number, tuple(specs.values()))


def checks(engines: tuple[str, ...] | None = None) -> list[Check]:
    """Every band's check, of ``engines`` (all if None), in the band table's order."""
    return [
        check_of(band, number)
        for number, band in enumerate(all_bands(), start=1)
        if engines is None or band.engine in engines
    ]


def known_limits(engines: tuple[str, ...] | None = None) -> list[tuple[str, str, str]]:
    """(scenario, engine, reason) of every scenario an engine cannot express at all."""
    return [
        (name, engine, reason)
        for name, scenario in SCENARIOS.items()
        for engine, reason in scenario.unsupported.items()
        if engine in ENGINES and (engines is None or engine in engines)
    ]


@functools.cache
def _run(key: str) -> RunRecord:
    fields: dict[str, Any] = json.loads(key)
    return execute(make_spec(**fields))


def run(spec: RunSpec) -> RunRecord:
    """The record of ``spec``, run once per process however many checks share it."""
    key = json.dumps(
        {
            "scenario": spec.scenario,
            "engine": spec.engine,
            "dt": spec.dt,
            "duration": spec.duration,
            "params": dict(spec.params),
            "options": dict(spec.options),
        },
        sort_keys=True,
    )
    return _run(key)
