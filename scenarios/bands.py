"""Tolerance bands: what a careful user should expect of each engine, as data, in one place.

A :class:`Band` says, for one (scenario, observable, engine), optionally narrowed to
option values, a range of dt and ranges of parameters, how large the error may be
and *why*: the engine's first-order integrator at this dt, its soft contact, its
solver iterations. The tolerance is on the error the observable's kind reads
(relative for ``Kind.RELATIVE``, absolute in the observable's unit otherwise; a flag's
band is 0: it must match). Bands are set from the physics and the engines' documented
behaviour, then checked against the measured errors of the committed reference report
(``reports/``), not tuned until every record passes: where an engine is outside a
reasonable band, its records fail and the report says so.

Why a Python table rather than a TOML file: each band sits beside its reason, the
estimates behind a tolerance can be written as the arithmetic they are (``(ω h)² / 24``),
ruff and the integrity tests (``tests/test_bands.py``) check it, and it needs no parser.

The first band in :data:`BANDS` that matches a record is its band: write a narrowed band
(an option value, a dt range) before the engine-wide one it refines. The verdict itself is
:func:`mechval.verdicts.verdict`, computed whenever a record is read, so a band edited
here changes every report re-rendered from the store without re-running anything.

Estimates used below (h = dt, ω the motion's fastest angular rate):

- a first-order method's *secular* errors (explicit Euler's energy growth) are O(ω h) per
  unit of ω t; symplectic Euler's energy error stays O(ω h) without growing and its period
  is off by O((ω h)²) (its modified Hamiltonian, Hairer-Lubich-Wanner IX.3);
- RK4's errors are O((ω h)⁴) per period, far below the crossings' extraction noise
  (~1e-12 relative) at the report's dt;
- a contact in MuJoCo is a spring-damper with time constant 0.02 s (its solref default):
  bodies sink and rebound over a time that no rigid-contact reference has, so contact
  timing and forces are off by order h_c/T, T the motion's time scale;
- Bullet and pymunk solve contacts by sequential impulses (iterations 50 and 10) with a
  position correction (ERP 0.2, pymunk's collision slop 0.1): forces converge only as far
  as the iterations go, and penetrations sit at the slop or the correction's equilibrium.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Band:
    """How large an observable's error may be for one engine, and why."""

    scenario: str
    """Scenario name."""
    observable: str
    """Observable name."""
    engine: str
    """Engine name."""
    tolerance: float
    """Largest error that passes: relative for a RELATIVE observable, absolute in the
    observable's unit otherwise; 0 for a flag (it must match)."""
    reason: str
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
    order: int = 0
    """How the tolerance scales with dt: ``tolerance`` holds at dt = :attr:`at_dt` and the
    band at dt is tolerance · (dt / at_dt)^order (a method's order in h); 0: fixed."""
    at_dt: float = 1e-3
    """The dt, s, at which :attr:`tolerance` is stated."""

    def tolerance_at(self, dt: float) -> float:
        """The band at time step ``dt``."""
        return self.tolerance * (dt / self.at_dt) ** self.order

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
        if self.order:
            parts.append(f"scaled as (dt / {self.at_dt:g} s)^{self.order}")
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
    """The first band of :data:`BANDS` that matches, or None (the record has no band)."""
    candidates = _by_coordinates().get((scenario, observable, engine), ())
    return next(
        (b for b in candidates if b.matches(scenario, observable, engine, options, dt, params)),
        None,
    )


@functools.cache
def _by_coordinates() -> dict[tuple[str, str, str], list[Band]]:
    """:data:`BANDS` grouped by (scenario, observable, engine), in table order: a report
    looks up thousands of records."""
    grouped: dict[tuple[str, str, str], list[Band]] = {}
    for band in BANDS:
        grouped.setdefault((band.scenario, band.observable, band.engine), []).append(band)
    return grouped


# --- the table -------------------------------------------------------------------------

# Option values that name a method. MuJoCo's Euler and Bullet's reduced (multibody)
# coordinates are symplectic Euler, bit for bit, on smooth scenarios (ENGINE_NOTES.md).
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


def _same_method(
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


def _flag(scenario: str, observable: str, engines: tuple[str, ...], reason: str):
    """A flag's band, 0 (it must match), for every option set of ``engines``."""
    return tuple(Band(scenario, observable, engine, 0.0, reason) for engine in engines)


ALL = ("mujoco", "bullet", "pymunk", "textbook")
FROM_REST = {"omega0": (0.0, 0.0), "theta0": (0.0, 2.0)}
"""Pendulum swings from rest up to θ0 = 2 rad: far from the separatrix, where every
trajectory error (rounding of θ0 included) grows exponentially and no phase or tension
at a fixed time can be asked of any integrator."""

_PENDULUM = (
    # period
    *_same_method(
        "pendulum",
        "period",
        4e-6,
        "symplectic Euler keeps a modified energy, so its period has no secular error and "
        "is off by O((ω h)²): (ω h)²/24 <= 4e-6 for the fastest rate in the report (the "
        "rotation's 10 rad/s) at h = 1 ms",
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "period",
        "textbook",
        4e-6,
        "velocity Verlet is second order and symplectic: period error O((ω h)²), <= 4e-6 "
        "at ω <= 10 rad/s, h = 1 ms",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "period",
        "textbook",
        1e-2,
        "explicit Euler multiplies the energy by about (1 + (ω h)²) each step: the swing "
        "grows and the period lengthens over the run, first order in h: of order ω h "
        "(3e-3 at θ0 = 1 rad, 1e-2 at 10 rad/s) at h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
    ),
    *(
        Band(
            "pendulum",
            "period",
            engine,
            1e-10,
            "RK4: period error O((ω h)⁴), < 1e-10 at ω <= 10 rad/s, h = 1 ms; the crossings' "
            "Hermite extraction (1e-13 s) is the floor",
            options,
            dt_max=5 * MS,
            order=4,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "period",
            engine,
            1e-3,
            f"{who}: the rod is a constraint between two free bodies, solved by iterated "
            "impulses with a position correction, so the rod stretches under the "
            "centripetal load and the period with it; a careful user expects 0.1 % at "
            "h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (pin joint, 10 iterations)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (point-to-point constraint)"),
            ("bullet", FLOATING, "Bullet's floating-base multibody (point-to-point constraint)"),
        )
    ),
    # energy drift, in units of m g l
    *_same_method(
        "pendulum",
        "energy_drift",
        1e-2,
        "symplectic Euler's energy error is bounded, not secular: it oscillates with "
        "amplitude of order ω h times the kinetic energy, < 1e-2 m g l at h = 1 ms for "
        "every case of the report",
        dt_max=5 * MS,
        order=1,
    ),
    Band(
        "pendulum",
        "energy_drift",
        "textbook",
        1e-4,
        "velocity Verlet: bounded energy error O((ω h)²), < 1e-4 m g l at h = 1 ms",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "pendulum",
        "energy_drift",
        "textbook",
        0.3,
        "explicit Euler's energy grows by a factor of about (1 + (ω h)²) each step: about "
        "N (ω h)² = 2e4 x 1e-5 = 0.2 of the energy over 20 s at h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
    ),
    *(
        Band(
            "pendulum",
            "energy_drift",
            engine,
            1e-9,
            "RK4: energy error O((ω h)⁴) per period, slowly secular: < 1e-9 m g l over "
            "20 s at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=4,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "energy_drift",
            engine,
            1e-2,
            f"{who}: the constraint's position correction adds and removes energy; with the "
            "rod's length good to 1e-3 of l the potential alone is off by 1e-3 m g l, so "
            "1e-2 m g l at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates"),
            ("bullet", FLOATING, "Bullet's floating base"),
        )
    ),
    # phase at the final time, swings from rest
    *_same_method(
        "pendulum",
        "phase",
        5e-3,
        "symplectic Euler is first order in its state: θ carries an offset of order "
        "ω h / 2 (1.6e-3 rad at θ0 = 1 rad, h = 1 ms) and no secular drift beyond its "
        "O((ω h)²) period error (1e-5 rad over 20 s)",
        params=FROM_REST,
        dt_max=5 * MS,
        order=1,
    ),
    Band(
        "pendulum",
        "phase",
        "textbook",
        1e-4,
        "velocity Verlet: phase error from its O((ω h)²) period error, ω t x 1e-6 <= 1e-4 "
        "rad over 20 s",
        VERLET,
        dt_max=5 * MS,
        order=2,
        params=FROM_REST,
    ),
    Band(
        "pendulum",
        "phase",
        "textbook",
        0.5,
        "explicit Euler: the period error of order ω h accumulates over ω t = 60 rad: "
        "about 0.4 rad over 20 s at θ0 = 1 rad, h = 1 ms",
        EXPLICIT,
        dt_max=5 * MS,
        order=1,
        params=FROM_REST,
    ),
    *(
        Band(
            "pendulum",
            "phase",
            engine,
            1e-9,
            "RK4: phase error O((ω h)⁴) ω t, < 1e-9 rad over 20 s at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=4,
            params=FROM_REST,
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    *(
        Band(
            "pendulum",
            "phase",
            engine,
            5e-2,
            f"{who}: a period good to 1e-3 (its band) accumulates to 5e-2 rad over the "
            "ω t = 60 rad of a 20 s run",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates"),
            ("bullet", FLOATING, "Bullet's floating base"),
        )
    ),
    # tension against the exact tension at the same time, in units of m g
    *(
        Band(
            "pendulum",
            "tension",
            engine,
            3e-3,
            "symplectic Euler: the tension m(l θ̇² + g cos θ) follows the state, whose error "
            "is of order ω h: 3e-3 m g at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    Band(
        "pendulum",
        "tension",
        "mujoco",
        1e-8,
        "RK4: the state is good to O((ω h)⁴): the tension to 1e-8 m g at h = 1 ms",
        MUJOCO_RK4,
        dt_max=5 * MS,
        order=4,
        params=FROM_REST,
    ),
    *(
        Band(
            "pendulum",
            "tension",
            engine,
            1e-2,
            f"{who}: the force is the iterated impulse over the step, converged to about "
            "1 % with the default iterations",
            options,
            dt_max=5 * MS,
            order=1,
            params=FROM_REST,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (10 iterations)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (50 iterations)"),
            ("bullet", FLOATING, "Bullet's floating base (50 iterations)"),
        )
    ),
    # the constraint force solve alone and the rod's length
    *(
        Band(
            "pendulum",
            "tension_residual",
            engine,
            1e-10,
            f"{who}: in reduced coordinates the tension is computed from the joint's exact "
            "state: only rounding, of tensions up to 100 m g (the rotation): 1e-10 m g",
            options,
        )
        for engine, options, who in (
            ("mujoco", {}, "MuJoCo (a hinge joint)"),
            ("bullet", REDUCED, "Bullet's multibody (a revolute joint)"),
        )
    ),
    *(
        Band(
            "pendulum",
            "constraint_violation",
            engine,
            1e-12,
            f"{who}: a hinge keeps the rod's length by construction: only rounding, 1e-12 m",
            options,
        )
        for engine, options, who in (
            ("mujoco", {}, "MuJoCo"),
            ("bullet", REDUCED, "Bullet's reduced coordinates"),
        )
    ),
    *(
        Band(
            "pendulum",
            "constraint_violation",
            engine,
            1e-3,
            f"{who}: the position correction pulls the bob back over several steps: the rod "
            "should stay within 1e-3 of its 1 m length at h = 1 ms",
            options,
            dt_max=5 * MS,
            order=1,
        )
        for engine, options, who in (
            ("pymunk", {}, "pymunk (pin joint, bias)"),
            ("bullet", MAXIMAL, "Bullet's maximal coordinates (ERP 0.2)"),
            ("bullet", FLOATING, "Bullet's floating base (ERP 0.2)"),
        )
    ),
)

HARD_CONTACT = ("bullet", "pymunk")
"""Engines whose contacts are hard (impulses), for the friction scenarios' exact bands."""
TEXTBOOK_METHODS = (SYMPLECTIC, EXPLICIT, VERLET, RK4)

_INCLINE = (
    *_flag(
        "incline",
        "sticks",
        ALL,
        "whether the block sticks is tan α <= μ; every case of the report is 1° or more "
        "from the friction angle, far beyond what any integrator or contact error of these "
        "engines can move",
    ),
    *(
        Band(
            "incline",
            "acceleration",
            "textbook",
            1e-10,
            "a block sliding under constant gravity and Coulomb friction has constant "
            "acceleration g (sin α − μ cos α): every method integrates a constant force "
            "exactly, and the fitted slope is good to rounding",
            method,
        )
        for method in TEXTBOOK_METHODS
    ),
    *(
        Band(
            "incline",
            "acceleration",
            engine,
            1e-10,
            f"{engine}'s contact is hard: while the block slides its friction impulse is "
            "μ N dt each step exactly, so the acceleration is exact to rounding",
        )
        for engine in HARD_CONTACT
    ),
    Band(
        "incline",
        "acceleration",
        "mujoco",
        1e-2,
        "MuJoCo's friction is a soft, regularised constraint (solref 0.02 s, solimp "
        "0.9-0.95): the tangential force falls short of μ N by a regularisation share; a "
        "careful user expects the sliding acceleration within 1 %",
    ),
    *(
        Band(
            "incline",
            "normal_force",
            engine,
            1e-10,
            f"{engine}'s hard contact balances m g cos α with its normal impulse each step: "
            "exact to rounding once the block rests on the plane",
        )
        for engine in HARD_CONTACT
    ),
    Band(
        "incline",
        "normal_force",
        "mujoco",
        1e-2,
        "MuJoCo's soft contact is a spring-damper (time constant 0.02 s): the normal force "
        "settles to m g cos α after a few time constants; its mean over the run within 1 %",
    ),
)

_SLIDE = (
    *(
        Band(
            "slide",
            observable,
            engine,
            tolerance,
            why,
            options,
        )
        for observable, tolerance, why_hard, why_textbook in (
            (
                "stop_time",
                1e-9,
                "while it slides its friction impulse is μ m g dt each step exactly: the "
                "speed falls linearly and the stop, interpolated between samples, is exact "
                "to rounding",
                "the speed falls linearly (constant deceleration μ g): every method "
                "integrates it exactly and the stop is interpolated exactly",
            ),
            (
                "stop_distance",
                1e-2,
                "the stop is a jump of the force: the last step is first order across it, "
                "an error of order v0 h / (2 s) with s = v0²/(2 μ g) = 0.41 m: 2.4e-3 at "
                "h = 1 ms",
                "the stop is a jump of the force that every method, RK4 included, crosses "
                "in one step at first order: of order v0 h / (2 s) = 2.4e-3 at h = 1 ms",
            ),
        )
        for engine, options, why in (
            *((engine, {}, f"{engine}: {why_hard}") for engine in HARD_CONTACT),
            *(("textbook", method, why_textbook) for method in TEXTBOOK_METHODS),
        )
    ),
    *(
        Band(
            "slide",
            observable,
            "mujoco",
            5e-2,
            "MuJoCo's friction is soft and regularised: the block decelerates a little less "
            "than μ g and comes to rest over the contact's time constant (0.02 s), of order "
            "0.02 s / 0.41 s = 5e-2 of the stop; at headings off the axes the pyramidal cone "
            "(MuJoCo's default) is not isotropic and brakes differently (ENGINE_NOTES.md): "
            "that fails here",
        )
        for observable in ("stop_time", "stop_distance")
    ),
    *(
        Band(
            "slide",
            "path_deviation",
            engine,
            1e-12,
            "friction opposes the velocity, so the block moves on a straight line: only "
            "rounding moves it off (1e-12 m)",
        )
        for engine in ("mujoco", "bullet", "textbook")
    ),
)

_LOOP = (
    *_flag(
        "loop",
        "end_kind",
        ALL,
        "whether the body stops, leaves the track or loops on is decided by margins of "
        "many percent of v0 in the report's cases, far beyond any step or contact error",
    ),
    *(
        Band(
            "loop",
            "end_angle",
            "textbook",
            5e-3,
            "a first-order method finds the end (the speed or the normal force reaching 0) "
            "late or early by O(ω h) of the angle: ω h <= 7e-3 rad of end angles of 1-3 rad "
            "at v0 <= 7 m/s, R = 1 m, h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "loop",
        "end_angle",
        "textbook",
        1e-7,
        "RK4's states are good to O((ω h)⁴); the end is interpolated between samples, "
        "good to about 1e-8 of the angle",
        RK4,
        dt_max=MS,
    ),
)


def _track_bands(scenario: str, omega: float) -> tuple[Band, ...]:
    """The cycloid's and the circle's period bands; ``omega`` = 2π/T, rad/s."""
    estimate = (omega * MS) ** 2 / 24
    return (
        Band(
            scenario,
            "period",
            "textbook",
            2.5 * estimate,
            f"symplectic Euler on the smooth curve: period error (ω h)²/24 = {estimate:.1e} "
            f"(ω = {omega:.2f} rad/s, h = 1 ms), with margin for the amplitude's share",
            SYMPLECTIC,
            dt_max=5 * MS,
            order=2,
        ),
        *(
            Band(
                scenario,
                "period",
                engine,
                1e-2,
                f"{engine} rolls on 101 flat pieces, not the smooth curve: the polygon's "
                "corners turn the velocity by δ = π/100 each, changing the period by "
                "O(δ²) = 1e-3, and each corner is a contact event the solver resolves over "
                "a step: 1 % in all",
            )
            for engine in ("mujoco", "bullet", "pymunk")
        ),
    )


_TRACKS = (
    # T = 4π√(R/g) with R = 0.25 m: ω = 2π/T = 3.13 rad/s.
    *_track_bands("cycloid", 2 * math.pi / (4 * math.pi * math.sqrt(0.25 / 9.81))),
    # T ≈ 2π√(R/g) with R = 1 m (the small-angle value; 0.75 rad lengthens it by 4 %).
    *_track_bands("circle_track", math.sqrt(9.81 / 1.0)),
)

_BOUNCE = (
    Band(
        "bounce",
        "restitution",
        "mujoco",
        2e-2,
        "MuJoCo has no restitution coefficient: mechval maps e to the contact's damping "
        "ratio (PHYSICS.md §3), exact for a linear spring-damper; the impedance's "
        "nonlinearity (solimp) and the contact sampled every step make it approximate, "
        "a careful user expects e within 2 %",
    ),
    *(
        Band(
            "bounce",
            "restitution",
            engine,
            1e-3,
            f"{engine} applies e as a velocity-level impulse at the impact: exact but for "
            f"{what}, of order 1e-3 of the impact speed",
        )
        for engine, what in (
            ("pymunk", "the collision slop and the impact's place inside a step"),
            (
                "bullet",
                "its restitution threshold (0.2 m/s by default, below which it does not "
                "bounce at all) and the velocity its position correction (ERP) adds",
            ),
        )
    ),
    *(
        Band(
            "bounce",
            "impact_times",
            engine,
            5e-3,
            f"{engine}'s hard contact finds each impact within a step (0.25 ms) and its "
            "restitution error shifts later impacts: a few ms over the run's bounces",
        )
        for engine in HARD_CONTACT
    ),
    Band(
        "bounce",
        "impact_times",
        "mujoco",
        0.2,
        "MuJoCo's soft contact lasts half a period of its spring, about π x 0.02 s = 0.06 s "
        "per bounce, where the rigid reference's impact is instantaneous: three bounces in "
        "the elastic case, 0.2 s",
    ),
)

_BOUNCE += tuple(
    Band(
        "bounce",
        "tangential_speed",
        engine,
        1e-6,
        "the plane is frictionless: every contact impulse is along the vertical normal, so "
        "the horizontal speed keeps vx0 up to rounding and the normal's own rounding",
    )
    for engine in ("mujoco", *HARD_CONTACT)
)

_OSCILLATOR_DT = 2e-3
"""The oscillator's report dt, s: its bands are stated there (ω = 10 rad/s, ζ = 0.1)."""


def _oscillator(observable: str, engine: str, options, tolerance, order, reason) -> Band:
    return Band(
        "oscillator",
        observable,
        engine,
        tolerance,
        reason,
        options,
        dt_max=2 * _OSCILLATOR_DT,
        order=order,
        at_dt=_OSCILLATOR_DT,
    )


_SEMI_IMPLICIT = (
    ("textbook", SYMPLECTIC),
    ("mujoco", MUJOCO_EULER),
    ("bullet", REDUCED),
    ("pymunk", {}),
)
"""Symplectic (semi-implicit) Euler: the textbook method, MuJoCo's Euler, Bullet's
multibody and pymunk's body update."""

_OSCILLATOR = (
    *(
        _oscillator(
            "frequency",
            engine,
            options,
            3e-3,
            1,
            "semi-implicit Euler with damping is first order in the frequency: the damper's "
            "force at the old velocity shifts ω_d by about ζ ω h / 2 = 1e-3 (ζ = 0.1, "
            "ω = 10 rad/s, h = 2 ms)",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    *(
        _oscillator(
            "decay_rate",
            engine,
            options,
            5e-3,
            1,
            "semi-implicit Euler's damping at the old velocity is first order: decay rate "
            "off by about ω h / 2 of ζ ω, 1e-2 at worst; pymunk's damped spring is applied "
            "implicitly",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    _oscillator(
        "frequency",
        "textbook",
        EXPLICIT,
        5e-3,
        1,
        "explicit Euler: first order, frequency off by O(ω h) = 2e-2 of which the symmetric "
        "part cancels to about 2e-3",
    ),
    _oscillator(
        "decay_rate",
        "textbook",
        EXPLICIT,
        0.15,
        1,
        "explicit Euler grows an undamped amplitude by √(1 + (ω h)²) per step, a growth "
        "rate ω² h / 2 = 0.1 /s that the damping's ζ ω = 1 /s must overcome: a decay rate "
        "0.1 too slow, relative 0.1",
    ),
    *(
        _oscillator(
            observable,
            engine,
            options,
            1e-7,
            4,
            "RK4: errors O((ω h)⁴) = 1.6e-7 per radian of phase, the frequency and decay "
            "rate far better than that: 1e-7",
        )
        for observable in ("frequency", "decay_rate")
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
)

_OSCILLATOR += (
    *(
        _oscillator(
            "amplitude",
            engine,
            options,
            5e-3,
            1,
            "semi-implicit Euler takes the damper's force at the old velocity: the effective "
            "damping, and the resonant amplitude B ∝ 1/(c Ω), are off at first order, about "
            "ω h / 2 = 1e-2 at worst, 1e-3 measured in the frequency",
        )
        for engine, options in _SEMI_IMPLICIT
    ),
    *(
        _oscillator(
            "amplitude",
            engine,
            options,
            3e-4,
            0,
            "RK4's steady response is exact to O((Ω h)⁴) = 1.6e-7; the steady fit resolves "
            "B only to 1e-4 (what is left of the transient, STEADY_RESOLUTION): 3e-4",
        )
        for engine, options in (("textbook", RK4), ("mujoco", MUJOCO_RK4))
    ),
    _oscillator(
        "energy_balance",
        "textbook",
        RK4,
        1e-7,
        4,
        "work, dissipation and energy balance for the exact motion; RK4's trajectory is off "
        "by O((ω h)⁴) = 1.6e-7 of a radian's motion, and Simpson's rule on its samples is "
        "fourth order too",
    ),
    *(
        _oscillator(
            "energy_balance",
            "textbook",
            method,
            tolerance,
            1,
            why,
        )
        for method, tolerance, why in (
            (
                SYMPLECTIC,
                5e-3,
                "symplectic Euler's energy is off by O(ω h) without secular growth: the "
                "balance is off by about ω h / 2 = 1e-2 of the energy at worst",
            ),
            (
                EXPLICIT,
                0.2,
                "explicit Euler gains energy at the rate ω² h / 2 = 0.1 /s of the energy: "
                "about 10 % of the drive's work over the run",
            ),
        )
    ),
)

_SPHERICAL_DT = 2e-3
"""The spherical pendulum's report dt, s (ω <= 4.3 rad/s, the conical case's rate)."""

_SPHERICAL = (
    *(
        Band(
            "spherical",
            observable,
            engine,
            5e-3,
            "symplectic Euler in the ball joint's own coordinates (MuJoCo's Euler, Bullet's "
            "multibody): its state is first order, so the turning angles, the period and "
            "the apsidal advance are off by up to ω h / 2 = 4e-3 (ω <= 4.3 rad/s, "
            "h = 2 ms), bounded, without secular drift",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=1,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("theta_min", "theta_max", "theta_period", "apsidal_angle")
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    *(
        Band(
            "spherical",
            observable,
            engine,
            1e-8,
            "RK4: errors O((ω h)⁴) = 5e-9 per radian at ω = 4.3 rad/s, h = 2 ms",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=4,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("theta_min", "theta_max", "theta_period", "apsidal_angle")
        for engine, options in (("mujoco", MUJOCO_RK4), ("textbook", RK4))
    ),
    *(
        Band(
            "spherical",
            "angular_momentum",
            engine,
            1e-12,
            "gravity has no torque about the vertical and a ball joint's symplectic Euler "
            "conserves that angular momentum exactly (a linear invariant of its update): "
            "only rounding",
            options,
        )
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
)

_SPHERICAL += (
    *(
        Band(
            "spherical",
            observable,
            engine,
            5e-3,
            f"symplectic Euler in the ball joint's coordinates: its {what} is off by a "
            "bounded O(ω h) share, up to ω h / 2 = 4e-3 at ω <= 4.3 rad/s, h = 2 ms, "
            "without secular drift",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=1,
            at_dt=_SPHERICAL_DT,
        )
        for observable, what in (("energy_drift", "energy (in m g l)"), ("cone_drift", "cone"))
        for engine, options in (("mujoco", MUJOCO_EULER), ("bullet", REDUCED))
    ),
    *(
        Band(
            "spherical",
            observable,
            engine,
            1e-8,
            "RK4: errors O((ω h)⁴) = 5e-9 per radian at ω = 4.3 rad/s, h = 2 ms, slowly "
            "secular over the 20 s run",
            options,
            dt_max=2 * _SPHERICAL_DT,
            order=4,
            at_dt=_SPHERICAL_DT,
        )
        for observable in ("energy_drift", "cone_drift")
        for engine, options in (("mujoco", MUJOCO_RK4), ("textbook", RK4))
    ),
)

_ROTATING = (
    *_flag(
        "rotating_parabola",
        "stable",
        ("mujoco", "textbook"),
        "the vertex is stable iff ω² < 2 λ g; the report's cases are at ω = 0, 2 and "
        "5 rad/s against ω_c = 3.96 rad/s, far from the threshold",
    ),
    Band(
        "rotating_parabola",
        "constraint_violation",
        "mujoco",
        1e-4,
        "a stiff equality (time constant 0.002 s) sags by about g τ² = 4e-5 m",
        {"equality_solref_timeconst": 0.002},
    ),
    Band(
        "rotating_parabola",
        "constraint_violation",
        "mujoco",
        1e-2,
        "the bead is held on the curve by MuJoCo's soft equality constraint (time constant "
        "τ = 0.02 s): it sags off the curve by about g τ² = 4e-3 m",
    ),
    Band(
        "rotating_parabola",
        "period",
        "mujoco",
        1e-2,
        "the soft equality lets the bead off the curve by g τ² = 4e-3 m (τ = 0.02 s), which "
        "changes the curve it moves on and its period by a few 1e-3",
    ),
    *(
        Band(
            "rotating_parabola",
            "period",
            "textbook",
            1e-2,
            "the bead's ODE has a position-dependent mass, m (1 + 4 λ² x²): there "
            "symplectic Euler is not symplectic and is first order like explicit Euler: "
            "period error of order ω h = 3e-3 at h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "rotating_parabola",
        "period",
        "textbook",
        1e-5,
        "velocity Verlet is second order even with a position-dependent mass: (ω h)² = 1e-5",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "rotating_parabola",
        "period",
        "textbook",
        1e-10,
        "RK4: period error O((ω h)⁴) = 1e-10 at ω = 2.7 rad/s, h = 1 ms",
        RK4,
        dt_max=5 * MS,
        order=4,
    ),
)

_ROTATING += (
    Band(
        "rotating_parabola",
        "jacobi_drift",
        "textbook",
        1e-9,
        "the Jacobi integral is conserved in the rotating frame; RK4's error in it is "
        "O((ω h)⁴) per period, slowly secular: < 1e-9 over 5 s at h = 1 ms",
        RK4,
        dt_max=5 * MS,
        order=4,
    ),
    Band(
        "rotating_parabola",
        "jacobi_drift",
        "textbook",
        1e-3,
        "velocity Verlet is second order: the Jacobi integral is off by O((ω h)²) = 1e-5, "
        "more where the unstable case's x grows and the rate with it: 1e-3",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
)

_WINDING = (
    Band(
        "winding",
        "free_length",
        "mujoco",
        2e-3,
        "MuJoCo's string is a tendon with a soft length limit (time constant τ = 0.02 s): "
        "it stretches under the tension m v0²/L by about (v0²/L) τ² = 4e-4 to 1e-3 m in "
        "the report's cases, with either integrator",
    ),
    *(
        Band(
            "winding",
            "free_length",
            "textbook",
            1e-4,
            "a first-order method's state is off by O(h): the free length by about "
            "v0 h (R / l) = 1e-4 m at h = 1 ms",
            method,
            dt_max=5 * MS,
            order=1,
        )
        for method in (SYMPLECTIC, EXPLICIT)
    ),
    Band(
        "winding",
        "free_length",
        "textbook",
        1e-7,
        "velocity Verlet: second order, (v0 h / l)² R = 1e-7 m",
        VERLET,
        dt_max=5 * MS,
        order=2,
    ),
    Band(
        "winding",
        "free_length",
        "textbook",
        1e-12,
        "RK4: fourth order, far below 1e-12 m at h = 1 ms; rounding of the 1 m length is the floor",
        RK4,
        dt_max=MS,
    ),
    *(
        Band(
            "winding",
            "speed_drift",
            "textbook",
            tolerance,
            f"the string's pull is normal to the velocity, so the speed is conserved; {why}",
            method,
            dt_max=5 * MS,
            order=order,
        )
        for method, tolerance, order, why in (
            (SYMPLECTIC, 5e-4, 1, "a first-order method drifts by O(v0 h / L) = 1e-3 at worst"),
            (EXPLICIT, 5e-4, 1, "a first-order method drifts by O(v0 h / L) = 1e-3 at worst"),
            (VERLET, 1e-7, 2, "velocity Verlet by O((v0 h / L)²) = 1e-6 at worst"),
        )
    ),
    Band(
        "winding",
        "speed_drift",
        "textbook",
        1e-12,
        "the string's pull is normal to the velocity, so the speed is conserved; RK4's "
        "drift is far below rounding's 1e-12 at h = 1 ms",
        RK4,
        dt_max=MS,
    ),
    Band(
        "winding",
        "stretch",
        "mujoco",
        2e-3,
        "the soft tendon limit (τ = 0.02 s) stretches by about (v0²/L) τ² = 4e-4 to 1e-3 m",
    ),
)

BANDS: tuple[Band, ...] = (
    *_PENDULUM,
    *_INCLINE,
    *_SLIDE,
    *_LOOP,
    *_TRACKS,
    *_BOUNCE,
    *_OSCILLATOR,
    *_SPHERICAL,
    *_ROTATING,
    *_WINDING,
)
"""Every band, first match wins (see the module's docstring)."""
