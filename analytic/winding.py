"""A string winding onto a fixed circle, exactly: docs/physics.md §10.

A particle of mass m on a taut massless string winds it onto a fixed circle of radius R
centred at the origin, with no other force. The string leaves the circle tangentially at
angle φ; its free part has length L = l − Rφ. The string pulls along itself, always
perpendicular to the velocity, so the speed stays v0; the particle turns about the
tangent point, L φ̇ = v0, hence

    Rφ = l − √(l² − 2 R v0 t),   L(t) = √(l² − 2 R v0 t),   τ = m v0²/L,

and the string is fully wound at T = l²/(2 R v0), where the tension diverges. The path is
the involute x = R cos φ − L sin φ, y = R sin φ + L cos φ, with velocity −v0 (cos φ, sin φ):
it starts at (R, l) moving in −x, winding counter-clockwise.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._checks import as_in_range, as_positive, as_scalar, scalar_or_array


class WindingState(NamedTuple):
    """State of the winding particle at the requested times (shape of ``t``)."""

    angle: np.ndarray | float
    """φ, the angle of the tangent point, rad, from 0 to l/R at full wind-up."""
    free_length: np.ndarray | float
    """L = l − Rφ, the unwound length, m."""
    x: np.ndarray | float
    """Particle position x = R cos φ − L sin φ, m."""
    y: np.ndarray | float
    """Particle position y = R sin φ + L cos φ, m."""
    vx: np.ndarray | float
    """Velocity −v0 cos φ, m/s."""
    vy: np.ndarray | float
    """Velocity −v0 sin φ, m/s."""
    tension: np.ndarray | float
    """τ = m v0²/L, N (inf at full wind-up)."""


def _check(free_length, radius, speed) -> tuple[float, float, float]:
    free_length = as_scalar("free_length", as_positive("free_length", free_length))
    radius = as_scalar("radius", as_positive("radius", radius))
    speed = as_scalar("speed", as_positive("speed", speed))
    return free_length, radius, speed


def wind_up_time(free_length: float, radius: float, speed: float) -> float:
    """Time until the string is fully wound, T = l²/(2 R v0), s (docs/physics.md §10).

    Args:
        free_length: initial free length l > 0, m.
        radius: circle radius R > 0, m.
        speed: particle speed v0 > 0, m/s (perpendicular to the string).
    """
    free_length, radius, speed = _check(free_length, radius, speed)
    return free_length**2 / (2 * radius * speed)


def winding_motion(
    t, free_length: float, radius: float, speed: float, *, mass: float
) -> WindingState:
    """Angle wound, free length, involute position, velocity and tension (§10).

    Rφ = l − √(l² − 2Rv0t), evaluated as φ = 2 v0 t/(l + L) (no cancellation at small t)
    with L = √(2 R v0 (T − t)) (no cancellation near T = l²/(2 R v0)).

    Args:
        t: times in [0, T], s, any shape.
        free_length: initial free length l > 0, m.
        radius: circle radius R > 0, m.
        speed: particle speed v0 > 0, m/s.
        mass: m > 0, kg.

    Returns:
        :class:`WindingState`.
    """
    free_length, radius, speed = _check(free_length, radius, speed)
    mass = as_scalar("mass", as_positive("mass", mass))
    total = free_length**2 / (2 * radius * speed)
    t = as_in_range("t", t, 0.0, total)
    length = np.sqrt(2 * radius * speed * (total - t))
    angle = 2 * speed * t / (free_length + length)
    cos, sin = np.cos(angle), np.sin(angle)
    with np.errstate(divide="ignore"):
        tension = np.where(length > 0, mass * speed**2 / np.where(length > 0, length, 1.0), np.inf)
    return WindingState(
        *(
            scalar_or_array(part)
            for part in (
                angle,
                length,
                radius * cos - length * sin,
                radius * sin + length * cos,
                -speed * cos,
                -speed * sin,
                tension,
            )
        )
    )
