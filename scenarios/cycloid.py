"""A frictionless ball in a cycloid valley of flat pieces: isochronism (docs/physics.md §5).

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

from ..analytic import curves
from ..engines.textbook import SecondOrderODE
from . import tracks
from .base import ScenarioParams, param
from .claims import Claim, Ratio, Setup, Vary


@dataclass(frozen=True)
class CycloidParams(ScenarioParams):
    """Parameters of the ball in the cycloid valley."""

    radius: float = param(0.25, "m", "R of the cycloid's generating circle (> 0)", positive=True)
    psi0: float = param(1.5, "rad", "release point's generating angle ψ0, 0 < |ψ0| < π")
    ball_radius: float = tracks.ball_radius_param()
    pieces: int = tracks.pieces_param("over the arch")
    piece_thickness: float = tracks.piece_thickness_param()
    piece_overlap: float = tracks.piece_overlap_param()
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)

    def validate(self) -> None:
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


BANDS = tracks.track_bands(
    "cycloid",
    lambda p: math.sqrt(p.g / (4.0 * p.radius)),  # 2π/T, T = 4π√(R/g)
    # Bullet's and pymunk's default profiles have no band here: their speculative contacts
    # and uncorrected overlap (up to the 0.1 m slop) change the cycloid's small period
    # error (1e-4 to 3e-3, of either sign) by more than the faceted model says, and the
    # isochronous period does not show their extra loss (claim default-contacts-lose-more).
    rigid={"bullet": {"contact_processing_threshold": 0.0}, "pymunk": {"collision_slop": 0.0}},
    # The cycloid's faceting error is small at large swings (1e-4): the step at which each
    # junction's impulse lands shows beside it (claim step-resolution).
    step=True,
)


def _isochronism_hides_the_loss(records) -> tuple[bool, str]:
    """MuJoCo loses several times the rigid track's energy, yet its period error stays
    under 1e-3: the cycloid's period does not depend on the swing."""
    (record,) = records
    loss, period = record.observables["energy_loss"], record.observables["period"]
    ratio = loss.measured / loss.reference
    holds = ratio > 3 and period.rel_error < 1e-3
    return holds, (
        f"loss per period {loss.measured:.4g}, {ratio:.2f} times the rigid track's; period "
        f"error {period.rel_error:.3g}"
    )


CLAIM_SPEC = tracks.ClaimSpec("cycloid", "psi0", 1.5, 0.3, 3.0, 3.8, step_release=2.25)

CLAIMS = (
    *tracks.track_claims(CLAIM_SPEC),
    Claim(
        "faceting-grows-at-small-swings",
        "the faceting's period error grows as the swing shrinks: a small swing crosses few "
        "pieces (pymunk, slop 0: the error at ψ0 = 1.5 rad is under a tenth of that at 0.3)",
        Setup("pymunk", 1e-3, 3.8, {"psi0": 0.3}, {"collision_slop": 0.0}),
        Vary("param:psi0", (0.3, 1.5)),
        "period",
        Ratio(0.0, 0.1),
    ),
    Claim(
        "isochronism-hides-the-loss",
        "on the cycloid MuJoCo's extra loss does not show in the period: the swing shrinks "
        "but the period does not depend on it (isochronism), so the error stays under 1e-3",
        Setup("mujoco", 1e-3, 3.8, {"psi0": 1.5}),
        judge=_isochronism_hides_the_loss,
    ),
)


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
        "engine's points sit on the cycloid's line within the faceting, which grows at "
        "small amplitudes, where the ball crosses few pieces (claim "
        "faceting-grows-at-small-swings)."
    ),
    companion=("circle_track", "theta0"),
    notes=(
        "The cycloid's pieces are equally spaced in ψ over the whole arch −π < ψ < π, so "
        "the track is the same for every release; the textbook models integrate "
        "s̈ = −(g/4R) s in the arc length s = 4R sin(ψ/2) on the smooth cycloid.",
        "The cycloid's period does not depend on the swing, so MuJoCo's extra loss leaves "
        "it as it is (claim isochronism-hides-the-loss). What remains of a rigid contact's "
        "period error beyond the rigid faceted track's is the step at which each junction's "
        "impulse lands, under one step per period and first order in dt (claim "
        "step-resolution). Bullet's and pymunk's default profiles have no period band here: "
        "their extra loss (claims bullet-threshold-loses-more, pymunk-slop-loses-more) moves "
        "the cycloid's small period error, of either sign, by more than the faceted model "
        "says.",
    ),
)


class Cycloid(tracks.TrackScenario):
    """A frictionless ball in a cycloid valley of flat pieces."""

    name = "cycloid"
    bands = BANDS
    claims = CLAIMS
    nuisances = tracks.track_nuisances(CLAIM_SPEC)
    version = "2"
    summary = (
        "ball sliding in a cycloid valley of flat pieces; period 4π√(R/g) at every amplitude (§5)"
    )
    plan = PLAN
    params_type = CycloidParams
    default_duration = 6.0

    def curve_point(self, params, p):
        return _point(params, p)

    def parameter_range(self, params):
        return -math.pi, math.pi

    def smooth_ode(self, params):
        return _ode(params)
