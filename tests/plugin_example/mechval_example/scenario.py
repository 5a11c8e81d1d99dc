"""The scenario ``harmonic``: a mass on a linear spring, x(t) = x0 cos ωt + (v0/ω) sin ωt.

Built for the textbook integrators (mechval's own) and for this distribution's engine
``leapfrog``; MuJoCo, Bullet and pymunk are listed as unsupported with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mechval.engines.textbook import SecondOrderODE
from mechval.scenarios import measure
from mechval.scenarios.base import (
    ChannelSpec,
    Comparison,
    Kind,
    ObservableSpec,
    Scenario,
    ScenarioParams,
    Trajectory,
    param,
)
from mechval.scenarios.plan import Case, ReportPlan
from mechval_example.engine import ForceModel


@dataclass(frozen=True)
class HarmonicParams(ScenarioParams):
    """Parameters of the mass on a spring."""

    mass: float = param(0.5, "kg", "mass m (> 0)")
    stiffness: float = param(10.0, "N/m", "spring constant k (> 0)")
    x0: float = param(0.1, "m", "initial displacement from rest")
    v0: float = param(0.0, "m/s", "initial velocity")

    def __post_init__(self):
        self.require_positive("mass", self.mass)
        self.require_positive("stiffness", self.stiffness)
        if self.x0 == 0 and self.v0 == 0:
            raise ValueError("parameters x0 and v0 must not both be 0, got x0 = 0, v0 = 0")


@dataclass(frozen=True)
class HarmonicReference:
    """The closed form of the motion."""

    omega: float
    """Angular frequency √(k/m), rad/s."""
    x0: float
    """Initial displacement, m."""
    v0: float
    """Initial velocity, m/s."""

    @property
    def period(self) -> float:
        """2π/ω, s."""
        return 2 * math.pi / self.omega

    def position(self, times: np.ndarray) -> np.ndarray:
        """x(t), m."""
        return self.x0 * np.cos(self.omega * times) + self.v0 / self.omega * np.sin(
            self.omega * times
        )


def _period(m) -> Comparison:
    t = m.trajectory
    measured = measure.oscillation_period(t.times, t["x"], t["v"])
    if measured is None:
        return Comparison.unavailable("fewer than two upward crossings of x = 0")
    return measure.relative(measured, m.reference.period)


def _position_error(m) -> Comparison:
    t = m.trajectory
    return measure.deviation(t.times, np.abs(t["x"] - m.reference.position(t.times)))


def _energy_drift(m) -> Comparison:
    energy = m.scenario.energy(m.params, m.trajectory)
    drift = measure.largest_drift(energy, energy[0], m.scenario.energy_scale(m.params))
    return Comparison.of(drift, 0.0, kind=Kind.DEVIATION)


def _ode(params: HarmonicParams, options) -> SecondOrderODE:
    omega2 = params.stiffness / params.mass

    def write_channels(q, v, row):
        row[0], row[1] = q[0], v[0]

    return SecondOrderODE(
        np.array([params.x0]), np.array([params.v0]), lambda q, v: -omega2 * q, write_channels
    )


def _leapfrog(params: HarmonicParams, options) -> ForceModel:
    def write_channels(q, v, row):
        row[0], row[1] = q[0], v[0]

    return ForceModel(
        params.mass,
        np.array([params.x0]),
        np.array([params.v0]),
        lambda q: -params.stiffness * q,
        write_channels,
    )


NO_MODEL = "the mechval-example distribution brings models for textbook and leapfrog only"


class Harmonic(Scenario):
    """A mass on a linear spring, undamped."""

    name = "harmonic"
    version = "1"
    summary = "mass on a linear spring, x(t) = x0 cos ωt + (v0/ω) sin ωt (mechval-example)"
    params_type = HarmonicParams
    channels = (
        ChannelSpec("x", "m", "displacement from rest"),
        ChannelSpec("v", "m/s", "velocity"),
    )
    observables = (
        ObservableSpec(
            "period",
            "s",
            "mean spacing of upward crossings of x = 0, against 2π√(m/k)",
            _period,
            requires=("x", "v"),
            convergence_floor=1e-12,
        ),
        ObservableSpec(
            "position_error",
            "m",
            "largest |x(t) − x_exact(t)| over the run",
            _position_error,
            kind=Kind.DEVIATION,
            requires=("x",),
            convergence_floor=1e-13,
        ),
        ObservableSpec(
            "energy_drift",
            "1",
            "largest |E(t) − E(0)| over the run, in units of E(0)",
            _energy_drift,
            kind=Kind.DEVIATION,
            requires=("x", "v"),
            convergence_floor=1e-13,
        ),
    )
    default_duration = 5.0
    builders = {"textbook": _ode, "leapfrog": _leapfrog}
    unsupported = {"mujoco": NO_MODEL, "bullet": NO_MODEL, "pymunk": NO_MODEL}

    def reference(self, params, model_info):
        omega = math.sqrt(params.stiffness / params.mass)
        return HarmonicReference(omega, params.x0, params.v0)

    def initial_channels(self, params):
        return {"x": params.x0, "v": params.v0}

    def energy(self, params, trajectory: Trajectory) -> np.ndarray:
        x, v = trajectory["x"], trajectory["v"]
        return 0.5 * params.mass * v**2 + 0.5 * params.stiffness * x**2

    def energy_scale(self, params) -> float:
        return 0.5 * params.mass * params.v0**2 + 0.5 * params.stiffness * params.x0**2

    def report_plan(self, *, quick: bool = False) -> ReportPlan:
        """Every textbook method and leapfrog (1 and 4 substeps), dt from 0.02 to 1.25 ms
        (quick: 0.02 to 5 ms), 10 s runs (quick: 4 s, 2.8 periods of T = 1.405 s: the
        period needs two upward crossings, at 0.75 T and 1.75 T)."""
        dts = (0.02, 0.01, 0.005) if quick else (0.02, 0.01, 0.005, 0.0025, 0.00125)
        case = Case("x0 = 0.1 m at rest")
        return ReportPlan(
            option_sets=(
                ("textbook", {"method": "symplectic_euler"}),
                ("textbook", {"method": "explicit_euler"}),
                ("textbook", {"method": "velocity_verlet"}),
                ("textbook", {"method": "rk4"}),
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
