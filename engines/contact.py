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

from mechval.analytic.contact import damping_ratio_from_restitution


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


def mujoco_restitution_solref(
    restitution: float, *, timeconst: float, stiffness: float | None = None
) -> tuple[float, float]:
    """MuJoCo ``solref`` of a contact with restitution e, for both geoms of the contact.

    MuJoCo has no restitution: its contact is the reference acceleration −b v − k x of a
    unit-mass spring-damper (x the penetration), whose restitution is
    e = exp(−ζπ/√(1−ζ²)) (PHYSICS.md §3) with ζ = −ln e/√(π² + ln² e)
    (:func:`~mechval.analytic.contact.damping_ratio_from_restitution`); e = 0 is ζ = 1, the
    critical damping that first stops the ball.

    - Positive form (``stiffness`` None): (timeconst, ζ). MuJoCo makes it
      b = 2/(d_max timeconst), k = 1/(d_max² timeconst² ζ²), so at the impedance d = d_max
      the contact's own damping ratio is ζ exactly and its natural frequency 1/(timeconst ζ):
      the smaller ζ (the nearer e to 1), the stiffer, and the smaller the time step it needs.
      e = 1 is ζ = 0, which this form cannot carry: a dampratio of exactly 0 is MuJoCo's
      "mixed format", silently replaced by its default (0.02, 1) (a critically damped
      contact: the ball stops dead) with a warning at every step. For e = 1 the mapping
      returns the negative form (−1/timeconst², 0) instead: no damping, and the stiffness
      that the positive form has at dampratio 1 (natural frequency 1/timeconst).
    - Negative form (``stiffness`` k, in 1/s² per metre of penetration): (−k, −2ζ√k), the
      damping b = 2ζ√k of the unit-mass spring-damper; MuJoCo divides k by d_max² and b by
      d_max, so at d = d_max the contact is this k and b exactly; (−k, 0) for e = 1 is
      valid (both parts ≤ 0) and is MuJoCo's undamped contact.

    Both geoms carry the same solref so that MuJoCo's mix of the two (weighted by solmix)
    is this one whatever their weights.

    Args:
        restitution: e in [0, 1].
        timeconst: time constant of the positive form, s (> 0).
        stiffness: k of the negative form; None for the positive form.

    Returns:
        The two numbers of ``solref``.
    """
    if not 0 <= restitution <= 1:
        raise ValueError(f"restitution must be in [0, 1], got {restitution!r}")
    # −ln 1 is −0.0: write ζ = 0 for e = 1 exactly, and ζ = 1 (critical) for e = 0.
    if restitution == 1:
        damping_ratio = 0.0
    elif restitution == 0:
        damping_ratio = 1.0
    else:
        damping_ratio = float(damping_ratio_from_restitution(restitution))
    if stiffness is not None:
        # 0.0 − b rather than −b: no negative zero in the XML for e = 1.
        return (-stiffness, 0.0 - 2.0 * damping_ratio * math.sqrt(stiffness))
    if damping_ratio == 0.0:
        return (-1.0 / timeconst**2, 0.0)
    return (timeconst, damping_ratio)


DEFAULT_IMPEDANCE = 0.95
"""d_max of MuJoCo's default solimp (0.9, 0.95, 0.001): the impedance of a contact pressed
past its width, which every contact here is."""


def mujoco_contact_frequency(
    solref: tuple[float, float], impedance: float = DEFAULT_IMPEDANCE
) -> float:
    """Natural angular frequency of a MuJoCo contact with this ``solref``, rad/s: √(d k) of
    its acceleration d(−b v − k x) at impedance d = d_max. MuJoCo builds k = 1/(d_max²
    timeconst² ζ²) from the positive form (timeconst, ζ) and k = stiffness/d_max² from the
    negative form (−stiffness, −damping), so d k is 1/(timeconst ζ)²/d_max or
    stiffness/d_max (tests/test_engine_mapping.py reads k and d back from MuJoCo)."""
    first, second = solref
    nominal = 1.0 / (first * second) if first > 0 else math.sqrt(-first)
    return nominal / math.sqrt(impedance)


def mujoco_condim(friction: float) -> int:
    """MuJoCo contact dimensionality for sliding friction μ: 3 (normal and two tangents),
    or 1 (frictionless) at μ = 0, which MuJoCo's cone would otherwise floor at mjMINMU."""
    return 3 if friction > 0 else 1


# --- a linear spring and a viscous damper (the oscillator) ------------------------------


def mujoco_slide_spring(stiffness: float, damping: float) -> str:
    """MJCF attributes of a slide joint whose own passive force is the spring and damper
    −k q − c q̇: ``stiffness`` k (N/m) and ``damping`` c (N s/m) act per unit of the slide's
    coordinate, about ``springref`` 0 (the equilibrium at q = 0)."""
    return f'stiffness="{stiffness!r}" damping="{damping!r}" springref="0"'


def bullet_spring_damper_force(stiffness: float, damping: float, x: float, v: float) -> float:
    """Force of the spring and damper on the body at (x, v), −k x − c v, N: Bullet has no
    joint spring, so this is applied each step from the state at the step's start (an
    explicit force, as users apply it)."""
    return -stiffness * x - damping * v


def pymunk_damped_spring(stiffness: float, damping: float) -> dict[str, float]:
    """Keyword arguments of ``pymunk.DampedSpring`` for the force −k x − c ẋ on a body whose
    anchor is at the spring's static anchor at equilibrium: rest length 0, so the spring's
    force (rest_length − distance) k along the line of the anchors is −k times the
    displacement vector, linear through x = 0; Chipmunk's damping acts on the relative
    velocity along that line."""
    return {"rest_length": 0.0, "stiffness": stiffness, "damping": damping}
