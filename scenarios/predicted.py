"""A band's prediction read as a run is read: an error model's samples through the
observables' own estimators (the pendulum's and the spherical pendulum's bands).

An error model gives the samples a method or engine should produce (the exact solution of
its modified equation, or the exact motion plus its local error carried along); those
samples and the exact motion's are both read by the scenario's observables, and the
predicted error of each observable is the difference of the two readings, plus the
estimator's own error on the exact samples, plus the rounding of the run's steps (ε √N: a
random walk of one rounding a step). That is what the run's error should be, within a
factor of a few. :class:`ErrorModels` turns a scenario's cached table of such errors into
its bands.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import measure
from .bands import Band, BandRun
from .base import Kind, Scenario, ScenarioParams, Trajectory


def run_times(dt: float, duration: float) -> np.ndarray:
    """The sample times of a run (the runner's n_steps + 1 rows)."""
    return dt * np.arange(max(1, round(duration / dt)) + 1)


def step_rounding(times: np.ndarray) -> float:
    """ε √N: the rounding a run of N steps carries, one rounding a step as a random walk
    (relative to the size of what is read)."""
    return measure.EPSILON * math.sqrt(len(times) - 1)


def difference(kind: Kind, a: float, b: float, reference: float) -> float:
    """How far reading ``a`` is from reading ``b``, on the scale the observable's kind reads
    (relative to ``reference``, wrapped for an angle, absolute otherwise)."""
    if kind is Kind.RELATIVE:
        return abs(a - b) / abs(reference)
    if kind is Kind.ANGLE:
        return float(measure.wrapped_angle_error(a, b))
    return abs(a - b)


def read_errors(
    scenario: Scenario,
    params: ScenarioParams,
    predicted: Trajectory,
    exact: Trajectory,
    rounding_scale: Callable[[str], float],
) -> dict[str, float]:
    """Each observable's predicted error: its reading of ``predicted`` against its reading
    of ``exact`` (the same times), plus its reading's own error on ``exact``, plus the
    steps' rounding at ``rounding_scale(name)``, the size of what it reads. An observable
    either reading leaves undefined has none."""
    readings = scenario.compare(params, predicted)
    exact_readings = scenario.compare(params, exact)
    rounding = step_rounding(exact.times)
    errors = {}
    for spec in scenario.observables:
        on_model, on_exact = readings[spec.name], exact_readings[spec.name]
        if on_model.measured is None or on_exact.measured is None:
            continue
        floor = difference(spec.kind, on_exact.measured, on_exact.reference, on_exact.reference)
        errors[spec.name] = (
            difference(spec.kind, on_model.measured, on_exact.measured, on_exact.reference)
            + floor
            + rounding * rounding_scale(spec.name)
        )
    return errors


@dataclass(frozen=True)
class ErrorModels:
    """A scenario's error models, as its bands use them.

    ``errors(model, params_items, dt, duration, rho)`` is the scenario's (cached) table of
    predicted errors by observable, for the run's sorted parameter items and its bob's
    inertia ratio ρ (the model's ``inertia_ratio``); ``words`` says each model in words."""

    scenario: str
    """Scenario name of the bands."""
    errors: Callable[[str, tuple, float, float, float], Mapping[str, float]]
    """The predicted errors of a model for one run, by observable."""
    words: Mapping[str, str]
    """Each model as a formula in words."""
    dt_max: float
    """s: the models' range, unless a band says less."""

    def predicted(self, model: str, observable: str, run: BandRun) -> float:
        """The error ``model`` predicts for ``observable`` of ``run`` (inf where it has none:
        a band then cannot pass, and says so)."""
        rho = float(run.model_info.get("inertia_ratio", 0.0))
        found = self.errors(
            model, tuple(sorted(run.p.as_dict().items())), run.dt, run.duration, rho
        )
        return found.get(observable, math.inf)

    def text(self, model: str) -> str:
        """The band's model: the model's words and how they are read."""
        return (
            f"{self.words[model]}; read by this observable's estimator beside the exact "
            "samples' reading, + that reading's own error, + ε √N of rounding"
        )

    def band(
        self,
        observable: str,
        engine: str,
        options: Mapping[str, Any],
        model: str,
        reason: str,
        claim: str,
        *,
        params: Mapping[str, tuple[float, float]] | None = None,
        safety: float = 2.0,
        dt_max: float | None = None,
    ) -> Band:
        """The band of ``observable`` for ``engine`` under ``options``, predicted by
        ``model``."""
        return Band(
            self.scenario,
            observable,
            engine,
            reason=reason,
            options=options,
            dt_max=self.dt_max if dt_max is None else dt_max,
            params=params or {},
            predicted=functools.partial(self.predicted, model, observable),
            model=self.text(model),
            safety=safety,
            claim=claim,
        )
