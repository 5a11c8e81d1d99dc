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


def product_pair(value: float) -> tuple[float, float]:
    """Per-body coefficients whose product is ``value`` (Bullet, pymunk): the moving body
    carries the value and the static one 1, so the static one's coefficient is neutral."""
    return value, 1.0


def mujoco_sliding_friction_pair(friction: float) -> tuple[float, float]:
    """Sliding friction of the moving geom and of the static one so that MuJoCo's max of
    the two is ``friction``: both carry it (a ground left at MuJoCo's default 1 would win
    the max for every μ < 1)."""
    return friction, friction
