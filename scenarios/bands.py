"""Tolerance bands: what a careful user should expect of each engine, as predictions.

A :class:`Band` says, for one (scenario, observable, engine), optionally narrowed to
option values, a range of dt and ranges of parameters, what error the run should have
and *why*: an error model (:attr:`Band.predicted`, in words :attr:`Band.model`) from dt,
the parameters and the engine's documented settings, or from a property of the engine
that one of the scenario's claims measures (:attr:`Band.claim`); the tolerance is the
prediction times a safety factor of at most :data:`MAX_SAFETY`. The error is the one the
observable's kind reads (relative for ``Kind.RELATIVE``, absolute in the observable's
unit otherwise; a flag's prediction is 0: it must match). A band is checked both ways
(:mod:`mechval.verdicts`): above the tolerance fails; over :data:`PREDICTION_OFF` times
below the prediction is "prediction off", a model that is wrong.

Each scenario keeps its own table beside its physics (``Scenario.bands``, the module's
``BANDS``); :func:`all_bands` gathers them in registry order, which numbers them (B1
first) for the report and the suite. Within a scenario the first band that matches a
record is its band: write a narrowed band (an option value, a dt range) before the
engine-wide one it refines. The verdict is computed whenever a record is read, so a band
edited changes every report re-rendered from the store without re-running anything.

Why Python rather than a TOML file: each band sits beside its reason, its error model is
the arithmetic it is (``(ω h)² / 24``), ruff and the integrity tests
(``tests/test_verdicts.py``, ``tests/test_band_predictions.py``) check it, and it needs
no parser.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple


class BandRun(NamedTuple):
    """What a band's error model is given: the coordinates of the run it predicts."""

    p: Any
    """The run's validated parameters (the scenario's params dataclass)."""
    dt: float
    """Time step, s."""
    duration: float
    """Simulated time, s."""
    options: Mapping[str, Any]
    """Every engine option (defaults filled in)."""
    model_info: Mapping[str, float]
    """Facts of the built model (a rotor's inertia ratio, the pieces' turn angle)."""


MAX_SAFETY = 3.0
"""The largest safety factor a band may take: a band is its prediction times at most this."""

PREDICTION_OFF = 100.0
"""A measured error this many times below its band's prediction means the error model is
wrong (the verdict ``prediction off``): a band that cannot fail is not a prediction."""


@dataclass(frozen=True)
class Band:
    """How large an observable's error may be for one engine, and why: a prediction.

    The error model (:attr:`predicted`, described by :attr:`model`) gives the error the
    run should have, from dt, the parameters and the engine's documented settings, or
    from a property of the engine that a scenario's claim measures (:attr:`claim`); the
    tolerance is that prediction times :attr:`safety` (at most :data:`MAX_SAFETY`).
    """

    scenario: str
    """Scenario name."""
    observable: str
    """Observable name."""
    engine: str
    """Engine name."""
    reason: str = ""
    """Why this is what a careful user should expect, in words a user can check."""
    options: Mapping[str, Any] = field(default_factory=dict)
    """Option values a run must have (after the engine's defaults are filled in); empty:
    every option set of the engine."""
    dt_max: float = math.inf
    """Largest dt it applies to, s (a first-order band holds only for small enough dt)."""
    dt_min: float = 0.0
    """Smallest dt it applies to, s."""
    params: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """Parameter ranges (inclusive) a run must lie in; empty: every case."""
    predicted: Callable[[BandRun], float] | None = None
    """The error model: the error this run should have, on the scale the observable's kind
    reads (relative for RELATIVE, absolute in its unit otherwise; 0 for a flag)."""
    model: str = ""
    """The error model as a formula in words, e.g. ``(ω h)²/24, ω = √(g/l)``."""
    safety: float = MAX_SAFETY
    """Tolerance / prediction, in [1, :data:`MAX_SAFETY`]."""
    known_limit: str = ""
    """Non-empty: the prediction is a known limit of the engine (a finding the harness
    measured, not an error it expects to vanish), in words."""
    claim: str = ""
    """The name of the scenario's claim that checks the property the model cites."""

    def __post_init__(self) -> None:
        where = f"band {self.scenario}/{self.observable}/{self.engine}"
        if not self.reason:
            raise ValueError(f"{where}: a band needs its reason")
        if self.predicted is None:
            raise ValueError(f"{where}: a band needs its error model (predicted)")
        if not self.model:
            raise ValueError(f"{where}: a prediction needs its model in words")
        if not 1.0 <= self.safety <= MAX_SAFETY:
            raise ValueError(f"{where}: safety must be in [1, {MAX_SAFETY:g}], got {self.safety!r}")

    def prediction(self, run: BandRun) -> float:
        """The error the model predicts for ``run``."""
        return float(self.predicted(run))

    def tolerance_for(self, run: BandRun) -> float:
        """The largest error that passes for ``run``: safety x prediction."""
        return self.safety * self.prediction(run)

    def matches(
        self,
        scenario: str,
        observable: str,
        engine: str,
        options: Mapping[str, Any],
        dt: float,
        params: Mapping[str, float],
    ) -> bool:
        """Whether a run of these coordinates is judged by this band."""
        return (
            (self.scenario, self.observable, self.engine) == (scenario, observable, engine)
            and all(options.get(key) == value for key, value in self.options.items())
            and self.dt_min <= dt <= self.dt_max
            and all(
                name in params and low <= params[name] <= high
                for name, (low, high) in self.params.items()
            )
        )

    @property
    def scope(self) -> str:
        """Where it applies, in words: its option values, dt range and parameter ranges."""
        parts = [", ".join(f"{k}={v}" for k, v in self.options.items()) or "every option set"]
        if self.dt_max < math.inf:
            parts.append(f"dt <= {self.dt_max:g} s")
        if self.dt_min > 0:
            parts.append(f"dt >= {self.dt_min:g} s")
        parts += [f"{low:g} <= {name} <= {high:g}" for name, (low, high) in self.params.items()]
        return "; ".join(parts)


def find_band(
    scenario: str,
    observable: str,
    engine: str,
    options: Mapping[str, Any],
    dt: float,
    params: Mapping[str, float],
) -> Band | None:
    """The first of the scenario's bands that matches, or None (the record has no band)."""
    candidates = _by_coordinates().get((scenario, observable, engine), ())
    return next(
        (b for b in candidates if b.matches(scenario, observable, engine, options, dt, params)),
        None,
    )


def all_bands() -> tuple[Band, ...]:
    """Every scenario's bands, in registry order: a band's number (B1 first) is its place
    here. Each scenario keeps its own table beside its physics (``Scenario.bands``)."""
    from . import SCENARIOS  # the scenarios import this module

    return tuple(
        band
        for scenario in SCENARIOS.values()
        for band in scenario.bands
        if band.scenario == scenario.name  # a subclass inherits its parent's table
    )


@functools.cache
def _by_coordinates() -> dict[tuple[str, str, str], list[Band]]:
    """Every band grouped by (scenario, observable, engine), in table order: a report
    looks up thousands of records."""
    grouped: dict[tuple[str, str, str], list[Band]] = {}
    for band in all_bands():
        grouped.setdefault((band.scenario, band.observable, band.engine), []).append(band)
    return grouped


# --- the table -------------------------------------------------------------------------

# Option values that name a method. MuJoCo's Euler and Bullet's reduced (multibody)
# coordinates are symplectic Euler on smooth scenarios (the pendulum's same-update
# claims check it to 1e-11 rad).
SYMPLECTIC = {"method": "symplectic_euler"}
EXPLICIT = {"method": "explicit_euler"}
VERLET = {"method": "velocity_verlet"}
RK4 = {"method": "rk4"}
MUJOCO_EULER = {"integrator": "Euler"}
MUJOCO_RK4 = {"integrator": "RK4"}
REDUCED = {"coordinates": "reduced"}
MAXIMAL = {"coordinates": "maximal"}
FLOATING = {"coordinates": "floating_base"}
MS = 1e-3
"""The report's dt of most scenarios, s: the first-order bands hold up to it."""


def same_method(
    scenario: str, observable: str, tolerance: float, reason: str, *, dt_max: float = MS, **narrow
) -> tuple[Band, ...]:
    # dt_max: where the estimate in the reason was made; order (in narrow): how it scales.
    """One band for symplectic Euler in its three guises: the textbook method, MuJoCo's
    Euler and Bullet's reduced coordinates (the same update, bit for bit)."""
    return tuple(
        Band(scenario, observable, engine, tolerance, reason, options, dt_max=dt_max, **narrow)
        for engine, options in (
            ("textbook", SYMPLECTIC),
            ("mujoco", MUJOCO_EULER),
            ("bullet", REDUCED),
        )
    )


def flag_band(scenario: str, observable: str, engines: tuple[str, ...], reason: str):
    """A flag's band, 0 (it must match), for every option set of ``engines``."""
    return tuple(Band(scenario, observable, engine, 0.0, reason) for engine in engines)


ALL = ("mujoco", "bullet", "pymunk", "textbook")

HARD_CONTACT = ("bullet", "pymunk")
"""Engines whose contacts are hard (impulses), for the friction scenarios' exact bands."""
TEXTBOOK_METHODS = (SYMPLECTIC, EXPLICIT, VERLET, RK4)


@functools.lru_cache(maxsize=4096)
def validated_params(scenario: str, params_key: str):
    """The validated params dataclass of a run's params, given as canonical JSON (made
    once per case: a report builds and judges thousands of runs of a few cases)."""
    from . import get_scenario  # the registry imports every scenario

    return get_scenario(scenario).make_params(json.loads(params_key))


def band_run(record) -> BandRun:
    """The coordinates a band's error model is given for a run record (the runner's
    RunRecord: its ``spec`` and ``model_info``)."""
    spec = record.spec
    return BandRun(
        validated_params(spec.scenario, spec.params_key()),
        spec.dt,
        spec.duration,
        spec.options,
        record.model_info,
    )
