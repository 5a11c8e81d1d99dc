"""A frictionless ball in a cycloid valley of flat pieces: isochronism (PHYSICS.md §5).

The pieces are laid (:mod:`mechval.scenarios.tracks`) so that the ball's centre runs on
the polygon inscribed in the cycloid x = R(ψ + sin ψ), z = R(1 − cos ψ), |ψ| < π, its
vertices equally spaced in ψ over the whole arch (so every junction turns the tangent
by about π/N: 0.889 π/N at the end corners, 0.9999 π/N in the middle at N = 101; exactly
π/N only for the circle). On the smooth cycloid s = 4R sin(ψ/2), s̈ = −(g/4R) s and the period
is 4π√(R/g) for every amplitude: what an engine's period differs by is the faceting
and its contact handling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mechval.analytic import curves
from mechval.engines.textbook import SecondOrderODE
from mechval.scenarios import tracks
from mechval.scenarios.base import ScenarioParams, param


@dataclass(frozen=True)
class CycloidParams(ScenarioParams):
    """Parameters of the ball in the cycloid valley."""

    radius: float = param(0.25, "m", "R of the cycloid's generating circle (> 0)")
    psi0: float = param(1.5, "rad", "release point's generating angle ψ0, 0 < |ψ0| < π")
    ball_radius: float = param(0.02, "m", "radius of the ball (> 0)")
    pieces: int = param(101, "1", "number of flat pieces over the arch (>= 3)", integer=True)
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)")

    def __post_init__(self):
        for name in ("radius", "ball_radius", "g"):
            self.require_positive(name, getattr(self, name))
        self.require_at_least("pieces", self.pieces, 3)
        if not 0 < abs(self.psi0) < math.pi:
            raise ValueError(f"parameter psi0 must satisfy 0 < |psi0| < pi, got {self.psi0!r}")


def _point(params: CycloidParams, psi: float) -> tuple[float, float]:
    r = params.radius
    return r * (psi + math.sin(psi)), r * (1.0 - math.cos(psi))


def _period(params: CycloidParams) -> float:
    return curves.cycloid_period(params.radius, params.g)


def _ode(params: CycloidParams) -> SecondOrderODE:
    """s̈ = −(g/4R) s in the arc length s = 4R sin(ψ/2); the centre's velocity is
    ṡ (cos ψ/2, sin ψ/2), along the tangent of inclination ψ/2."""
    r, stiffness = params.radius, params.g / (4.0 * params.radius)

    def position_velocity(s, s_dot):
        # As _point, element-wise: numpy's sin and cos give math's bits here, its arcsin
        # not always (a last-bit difference in 8% of arguments), so math.asin per sample.
        psi = 2.0 * np.array(list(map(math.asin, (s / (4.0 * r)).tolist())))
        x, z = r * (psi + np.sin(psi)), r * (1.0 - np.cos(psi))
        return x, z, s_dot * np.cos(psi / 2), s_dot * np.sin(psi / 2)

    return tracks.smooth_ode(
        4.0 * r * math.sin(params.psi0 / 2), lambda s: -stiffness * s, position_velocity
    )


# T = 4π√(R/g) with R = 0.25 m: ω = 2π/T = 3.13 rad/s.
BANDS = tracks.track_bands("cycloid", 2 * math.pi / (4 * math.pi * math.sqrt(0.25 / 9.81)))


class Cycloid(tracks.TrackScenario):
    """A frictionless ball in a cycloid valley of flat pieces."""

    name = "cycloid"
    bands = BANDS
    version = "1"
    summary = (
        "ball sliding in a cycloid valley of flat pieces; period 4π√(R/g) at every amplitude (§5)"
    )
    params_type = CycloidParams
    default_duration = 6.0

    def curve_point(self, params, p):
        return _point(params, p)

    def parameter_range(self, params):
        return -math.pi, math.pi

    def release_parameter(self, params):
        return params.psi0

    def smooth_period(self, params):
        return _period(params)

    def smooth_ode(self, params):
        return _ode(params)

    def report_plan(self, *, quick: bool = False):
        """Periods at ψ0 from 0.3 to 3 rad beside the circle's (isochronism), the energy
        lost against the number of pieces (see :func:`tracks.track_plan`)."""
        return tracks.track_plan(PLAN, quick=quick)


# T = 2.006 s at every release: crossings of the bottom at 0.75 T and 1.75 T = 3.5 s,
# turns at T/2 and 3T/2; 3.8 s leaves 0.3 s for an engine's slower swing.
DURATION = 3.8

PLAN = tracks.PlanSpec(
    amplitude="psi0",
    symbol="ψ0",
    # R = 0.25 m: T = 4π√(R/g) = 2.006 s, the circle track's small-swing period at ρ = 4R.
    physics={"radius": 0.25, "ball_radius": 0.02, "g": 9.81},
    figure=1.5,
    small=0.3,
    amplitudes=(0.3, 0.75, 1.5, 2.25, 3.0),
    period=_period,
    duration=DURATION,
    title="Isochronism: period against amplitude, cycloid and circle",
    caption=(
        "The cycloid's period is 4π√(R/g) at every amplitude (flat line); the circle's "
        "(the circle_track scenario, radius ρ = 4R, the same small-swing period) rises "
        "with amplitude as the pendulum's. The x axis is the release angle in radians: "
        "for the cycloid its generating angle ψ0 (the track's slope at release is "
        "ψ0/2), for the circle its angle θ0 from the bottom (the slope itself). Each "
        "engine's points sit on both curves within the faceting, which grows at small "
        "amplitudes, where the ball crosses few pieces."
    ),
    companion=("circle_track", "theta0"),
    notes=(
        "The cycloid's pieces are equally spaced in ψ over the whole arch −π < ψ < π, so "
        "the track is the same for every release; the textbook models integrate "
        "s̈ = −(g/4R) s in the arc length s = 4R sin(ψ/2) on the smooth cycloid.",
    ),
)
