"""Physical contact parameters → each engine's own, one tested function each.

A scenario states friction μ and restitution e of a contact between two bodies;
the engines do not take them as such:

- Bullet and pymunk combine the two bodies' friction and restitution by product;
- MuJoCo combines friction by the max of the two geoms' (each geom has three
  coefficients: sliding, torsional, rolling), and has no restitution at all: a
  contact is a spring-damper set by ``solref`` (see the restitution mapping below).

Tests: ``tests/test_engine_mapping.py`` reads each value back from the built engine.
"""

from __future__ import annotations

import math


def product_pair(value: float) -> tuple[float, float]:
    """Per-body coefficients whose product is ``value`` (Bullet, pymunk): the moving body
    carries the value and the static one 1, so the static one's coefficient is neutral."""
    return value, 1.0


def mujoco_sliding_friction_pair(friction: float) -> tuple[float, float]:
    """Sliding friction of the moving geom and of the static one so that MuJoCo's max of
    the two is ``friction``: both carry it (a ground left at MuJoCo's default 1 would win
    the max for every μ < 1)."""
    return friction, friction


def incline_gravity(angle: float, g: float) -> tuple[float, float, float]:
    """Gravity that puts a level plane (normal +z) at incline ``angle`` α, rad: (g sin α, 0,
    −g cos α), so +x points down the slope. Tilting gravity instead of the plane is the same
    physics and keeps the contact geometry exact (a tilted plane's contact points and
    normals come through the engine's rotations, with their rounding). pymunk takes the
    (x, z) pair as its (x, y)."""
    return (g * math.sin(angle), 0.0, -g * math.cos(angle))


def mujoco_resting_solref(timeconst: float, stiffness: float | None) -> tuple[float, float]:
    """MuJoCo ``solref`` of a contact that does not bounce (a block resting or sliding on a
    plane): critically damped. Positive form (timeconst, dampratio 1); with ``stiffness``
    k the negative form (−k, −2√k), the critical damping of MuJoCo's reference
    acceleration −b v − k x."""
    if stiffness is None:
        return (timeconst, 1.0)
    return (-stiffness, -2.0 * math.sqrt(stiffness))
