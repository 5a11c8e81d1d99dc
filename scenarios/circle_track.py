"""A frictionless ball in a circular valley of flat pieces: a pendulum on a contact track
(docs/physics.md §5, §6).

The pieces are laid (:mod:`mechval.scenarios.tracks`) so that the ball's centre runs on
the polygon inscribed in the circle x = ρ sin θ, z = ρ(1 − cos θ) over the lower half,
|θ| <= π/2, its vertices equally spaced in θ (every junction turns the track by π/N).
On the smooth circle the centre is the pendulum of length ρ: its period is the
elliptic 4√(ρ/g) K(sin²(θ0/2)) (analytic/pendulum.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analytic import pendulum
from ..engines.textbook import SecondOrderODE
from . import tracks
from .base import ScenarioParams, param
from .claims import Claim, Setup

HALF_ARC = math.pi / 2
"""The pieces cover |θ| <= π/2, the lower half of the circle: beyond it the track
would overhang and no longer be a valley."""


@dataclass(frozen=True)
class CircleTrackParams(ScenarioParams):
    """Parameters of the ball in the circular valley."""

    radius: float = param(
        1.0, "m", "radius ρ of the circle the ball's centre runs on (> 0)", positive=True
    )
    theta0: float = param(0.75, "rad", "release angle from the bottom, 0 < |θ0| < π/2")
    ball_radius: float = tracks.ball_radius_param()
    pieces: int = tracks.pieces_param("over the half circle")
    piece_thickness: float = tracks.piece_thickness_param()
    piece_overlap: float = tracks.piece_overlap_param()
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)

    def validate(self) -> None:
        if not 0 < abs(self.theta0) < HALF_ARC:
            raise ValueError(
                f"parameter theta0 must satisfy 0 < |theta0| < pi/2 (the track covers the "
                f"lower half circle), got {self.theta0!r}"
            )


def _point(params: CircleTrackParams, theta: float) -> tuple[float, float]:
    return params.radius * math.sin(theta), params.radius * (1.0 - math.cos(theta))


def _period(params: CircleTrackParams) -> float:
    return float(pendulum.period(params.theta0, length=params.radius, g=params.g))


def _ode(params: CircleTrackParams) -> SecondOrderODE:
    """θ̈ = −(g/ρ) sin θ: the pendulum of length ρ on the smooth circle."""
    rho, stiffness = params.radius, params.g / params.radius

    def position_velocity(theta, theta_dot):
        # As _point, element-wise (numpy's sin and cos gave math's bits on every sample compared).
        sin, cos = np.sin(theta), np.cos(theta)
        x, z = rho * sin, rho * (1.0 - cos)
        return x, z, rho * theta_dot * cos, rho * theta_dot * sin

    return tracks.smooth_ode(params.theta0, lambda q: -stiffness * math.sin(q), position_velocity)


BANDS = tracks.track_bands(
    "circle_track",
    lambda p: math.sqrt(p.g / p.radius),  # the small-swing rate of the pendulum of length ρ
    rigid={"bullet": {}, "pymunk": {}},
    # The circle's faceting error (2e-3 and more) hides the step's share of the period.
    step=False,
)


def _period_errors(records) -> tuple[float, float, float]:
    """MuJoCo's relative period error in the one record, the faceted model's with its
    junction cost (the record's rest penetration) and the rigid faceted track's, over the
    record's duration."""
    (record,) = records
    scenario = tracks.registered("circle_track")
    params = scenario.make_params(record.spec.params)
    smooth = scenario.smooth_period(params)
    sink = record.model_info["rest_penetration"]
    measured = record.observables["period"].measured / smooth - 1
    soft = tracks.model_period(scenario.motion(params, sink), record.spec.duration) / smooth - 1
    rigid = tracks.model_period(scenario.motion(params), record.spec.duration) / smooth - 1
    return measured, soft, rigid


def _period_is_the_loss(records) -> tuple[bool, str]:
    """MuJoCo's period error against the faceted model's with its junction cost and the
    rigid track's: within [2/3, 3/2] of the first, more than twice the second."""
    measured, soft, rigid = _period_errors(records)
    holds = 2 / 3 <= measured / soft <= 1.5 and abs(measured) > 2 * abs(rigid)
    return holds, (
        f"period error {measured:.3g}; faceted model with MuJoCo's junction cost {soft:.3g}; "
        f"rigid faceted track {rigid:.3g}"
    )


def _small_swing_cancels(records) -> tuple[bool, str]:
    """At a small swing the rigid faceting lengthens the period, the junction cost's loss
    shortens it, and MuJoCo's error is under a tenth of either."""
    measured, soft, rigid = _period_errors(records)
    holds = rigid > 0 > soft and abs(measured) < 0.1 * min(rigid, -soft)
    return holds, (
        f"period error {measured:.3g}; rigid faceted track {rigid:.3g}; faceted model with "
        f"the junction cost {soft:.3g}"
    )


CLAIM_SPEC = tracks.ClaimSpec("circle_track", "theta0", 0.75, 0.3, 1.5, 4.4)

CLAIMS = (
    *tracks.track_claims(CLAIM_SPEC),
    Claim(
        "mujoco-period-is-the-loss",
        "MuJoCo's period on the circle falls short because its junction cost shrinks the "
        "swing, and a smaller swing of a pendulum is quicker: the faceted model with that "
        "cost gives the error within a half, more than twice the rigid track's",
        Setup("mujoco", 1e-3, 4.4, {"theta0": 0.75}),
        judge=_period_is_the_loss,
    ),
    Claim(
        "mujoco-small-swing-cancels",
        "at θ0 = 0.3 rad MuJoCo's two period errors cancel: the faceting lengthens the period, "
        "its junction cost's loss shortens it, and the sum is under a tenth of either",
        Setup("mujoco", 1e-3, 4.4, {"theta0": 0.3}),
        judge=_small_swing_cancels,
    ),
)


# The slowest swing of the plan, θ0 = 1.5 rad, has T = 2.331 s (pendulum.period):
# crossings of the bottom at 0.75 T and 1.75 T = 4.1 s; 4.4 s leaves a margin.
DURATION = 4.4

PLAN = tracks.PlanSpec(
    amplitude="theta0",
    symbol="θ0",
    # ρ = 1 m = 4R of the cycloid scenario: the same small-swing period, 2.006 s.
    physics={"radius": 1.0, "ball_radius": 0.02, "g": 9.81},
    figure=0.75,
    small=0.3,
    amplitudes=(0.3, 0.75, 1.1, 1.5),
    period=_period,
    duration=DURATION,
    title="Period against amplitude on the circle",
    caption=(
        "The circle is not isochronous: its period rises with the release angle θ0 as "
        "the pendulum's, 4√(ρ/g) K(sin²(θ0/2)). Each engine's points follow the curve "
        "within the faceted model of its contact (the period bands): its junction losses "
        "shrink the swing, and a smaller swing is quicker (claim mujoco-period-is-the-loss)."
    ),
    companion=None,
    notes=(
        "The circle's pieces are equally spaced in θ over the lower half circle "
        "|θ| <= π/2; releases beyond it are refused. The textbook models integrate the "
        "pendulum θ̈ = −(g/ρ) sin θ on the smooth circle.",
        "On the circle the swing MuJoCo's junction cost takes shortens the period, as the "
        "faceted model with that cost gives (claim mujoco-period-is-the-loss). At θ0 = 0.3 "
        "rad that shortening and the faceting's lengthening cancel (claim "
        "mujoco-small-swing-cancels), so that record lies far below its band's prediction.",
    ),
)


class CircleTrack(tracks.TrackScenario):
    """A frictionless ball in a circular valley of flat pieces."""

    name = "circle_track"
    bands = BANDS
    claims = CLAIMS
    nuisances = tracks.track_nuisances(CLAIM_SPEC)
    version = "2"
    summary = "ball sliding in a circular valley of flat pieces; the pendulum's period (§6)"
    plan = PLAN
    params_type = CircleTrackParams
    default_duration = 6.0

    def curve_point(self, params, p):
        return _point(params, p)

    def parameter_range(self, params):
        return -HALF_ARC, HALF_ARC

    def smooth_ode(self, params):
        return _ode(params)
