"""The scenario ``harmonic``: a mass on a spring, x(t) = x0 cos ωt + (v0/ω) sin ωt, ω = √(k/m).

A scenario module may import mechval's submodules and its own engine's module, not the
registries (``mechval.scenarios.SCENARIOS``), which are being built while it loads.
"""

import math
from dataclasses import dataclass

import numpy as np

from mechval.engines.textbook import SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.base import (
    Builders,
    ChannelSpec,
    Comparison,
    Kind,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    param,
)
from mechval.scenarios.plan import Case, ReportPlan
from mechval_example.engine import ForceModel


@dataclass(frozen=True)
class HarmonicParams(ScenarioParams):
    """Parameters of the mass on a spring: each a default, a unit and a meaning."""

    mass: float = param(0.5, "kg", "mass m (> 0)", positive=True)
    stiffness: float = param(10.0, "N/m", "spring constant k (> 0)", positive=True)
    x0: float = param(0.1, "m", "initial displacement from rest")
    v0: float = param(0.0, "m/s", "initial velocity")

    def validate(self):  # a rule across fields: ValueError naming the fields and values
        if self.x0 == 0 and self.v0 == 0:
            raise ValueError("parameters x0 and v0 must not both be 0, got x0 = 0, v0 = 0")


def _period(run) -> Comparison:
    """Mean spacing of upward crossings of x = 0 against the exact 2π√(m/k)."""
    t = run.trajectory
    measured = measure.oscillation_period(t.times, t["x"], t["v"])
    if measured is None:
        return Comparison.unavailable("fewer than two upward crossings of x = 0")
    return measure.relative(measured, run.reference)


def _energy_drift(run) -> Comparison:
    """Largest |E(t) − E(0)| over the run in units of E(0) (exactly 0: no damping)."""
    energy = run.scenario.energy(run.params, run.trajectory)
    drift = measure.largest_drift(energy, energy[0], run.scenario.energy_scale(run.params))
    return Comparison.of(drift, 0.0, kind=Kind.DEVIATION)


def _write(q, v, row):
    row[0], row[1] = q[0], v[0]


def _textbook(p, options) -> SecondOrderODE:
    return SecondOrderODE([p.x0], [p.v0], lambda q, v: -p.stiffness / p.mass * q, _write)


def _leapfrog(p, options) -> ForceModel:
    return ForceModel(p.mass, [p.x0], [p.v0], lambda q: -p.stiffness * q, _write)


NO_MODEL = "the mechval-example distribution brings models for textbook and leapfrog only"


class Harmonic(Scenario):
    """A mass on a linear spring, undamped."""

    name = "harmonic"  # the entry point's name
    version = "1"  # stored with every run: bump it when the model or reference changes
    summary = "mass on a linear spring, x(t) = x0 cos ωt + (v0/ω) sin ωt (mechval-example)"
    params_type = HarmonicParams
    channels = (ChannelSpec("x", "m", "displacement"), ChannelSpec("v", "m/s", "velocity"))
    observables = (
        ObservableSpec(
            "period",
            "s",
            "period from x's upward crossings",
            _period,
            requires=("x", "v"),
            convergence_floor=1e-12,
        ),
        ObservableSpec(
            "energy_drift",
            "1",
            "largest |E − E0| / E0",
            _energy_drift,
            kind=Kind.DEVIATION,
            requires=("x", "v"),
            convergence_floor=1e-13,
        ),
    )
    default_duration = 5.0
    builders = Builders(textbook=_textbook, others={"leapfrog": _leapfrog})
    unsupported = {"mujoco": NO_MODEL, "bullet": NO_MODEL, "pymunk": NO_MODEL}

    def reference(self, p, model_info):
        return 2 * math.pi * math.sqrt(p.mass / p.stiffness)  # handed to _period

    def initial_channels(self, p):
        return {"x": p.x0, "v": p.v0}

    def energy(self, p, trajectory) -> np.ndarray:
        return 0.5 * p.mass * trajectory["v"] ** 2 + 0.5 * p.stiffness * trajectory["x"] ** 2

    def energy_scale(self, p) -> float:
        return 0.5 * p.mass * p.v0**2 + 0.5 * p.stiffness * p.x0**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        # T = 1.405 s: the period needs two upward crossings (0.75 T, 1.75 T), in 4 s.
        dts = (0.02, 0.01, 0.005) if quick else (0.02, 0.01, 0.005, 0.0025, 0.00125)
        case = Case("x0 = 0.1 m at rest")
        methods = ("symplectic_euler", "explicit_euler", "velocity_verlet", "rk4")
        return ReportPlan(
            option_sets=(
                *(("textbook", {"method": method}) for method in methods),
                ("leapfrog", {}),
                ("leapfrog", {"substeps": 4}),
            ),
            dt=min(dts),
            duration=4.0 if quick else 10.0,
            cases=(case,),
            figure_case=case,
            dts=dts,
            convergence_cases=(case,),
        )
