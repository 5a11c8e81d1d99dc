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

import functools
import math
from typing import NamedTuple

from scipy import integrate

from ..analytic.contact import damping_ratio_from_clipped_restitution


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

    MuJoCo has no restitution: at the impedance d = d_max its contact pushes with the
    reference acceleration b v + k x of a unit-mass spring-damper (x the penetration), and
    its force cannot pull (the solver clips it at 0). So the ball leaves where b v + k x
    falls to 0, before the spring is back at its length, and rebounds at the clipped
    spring-damper's e_c(ζ) = exp(−2ζ arccos ζ/√(1−ζ²)), above §3's e(ζ) (which lets the
    damper pull until x = 0): the damping ratio given is ζ = e_c⁻¹(e)
    (:func:`~mechval.analytic.contact.damping_ratio_from_clipped_restitution`), so that the
    contact, gravity neglected, rebounds at the e asked for.

    One stiffness for every e, so that the mapping is continuous at e = 1 (ζ → 0): k =
    ``stiffness`` if given, else 1/timeconst², the stiffness of MuJoCo's positive form
    (timeconst, 1) (its k = 1/(d_max² timeconst² dampratio²) acts as d_max² k: natural
    frequency 1/(timeconst dampratio)); e sets only the damping b = 2ζ√k. The solref is the
    negative form (−k, −b), which MuJoCo divides by d_max² and d_max, so the contact at
    d = d_max is this k and b exactly; e = 1 is (−k, 0), MuJoCo's undamped contact. (The
    positive form's own stiffness 1/(timeconst ζ)² grows without bound as e → 1: a contact
    200 times stiffer at e = 0.8 than at e = 1, and one no step resolves near e = 1.)

    e = 0 is not reached by a force that cannot pull (ζ → ∞); it is taken as MuJoCo's
    critically damped default, (timeconst, 1) in the positive form or (−k, −2√k), the
    contact of every scenario that must not bounce (it still rebounds at e^{−2} of the
    entry speed, gravity neglected).

    Both geoms carry the same solref so that MuJoCo's mix of the two (weighted by solmix)
    is this one whatever their weights.

    Args:
        restitution: e in [0, 1].
        timeconst: time constant, s (> 0): the stiffness 1/timeconst² unless ``stiffness``.
        stiffness: k, in 1/s² per metre of penetration; None: 1/timeconst².

    Returns:
        The two numbers of ``solref``.
    """
    if not 0 <= restitution <= 1:
        raise ValueError(f"restitution must be in [0, 1], got {restitution!r}")
    if restitution == 0:
        if stiffness is None:
            return (timeconst, 1.0)
        return (-stiffness, -2.0 * math.sqrt(stiffness))
    k = 1.0 / timeconst**2 if stiffness is None else stiffness
    damping_ratio = float(damping_ratio_from_clipped_restitution(restitution))
    # 0.0 − b rather than −b: no negative zero in the XML for e = 1.
    return (-k, 0.0 - 2.0 * damping_ratio * math.sqrt(k))


DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""MuJoCo's default solimp (d0, d_max, width, midpoint, power): the impedance rises from
0.9 at first touch to d_max = 0.95 over the first millimetre of penetration."""


def mujoco_stiffness_damping(solref: tuple[float, float]) -> tuple[float, float]:
    """(k, b) of the contact's unit-mass spring-damper at d = d_max, 1/s² and 1/s: from the
    positive form (timeconst, ζ) k = 1/(timeconst ζ)², b = 2/timeconst (MuJoCo's refsafe
    floor of timeconst at 2 dt not applied: the contacts here are above it); from the
    negative form (−k, −b) themselves (tests/test_engine_mapping.py reads them back)."""
    first, second = solref
    if first > 0:
        return 1.0 / (first * second) ** 2, 2.0 / first
    return -first, -second


def mujoco_contact_frequency(solref: tuple[float, float]) -> float:
    """Natural angular frequency of a MuJoCo contact with this ``solref``, rad/s: √k of
    :func:`mujoco_stiffness_damping`. MuJoCo builds K = k/d_max² and applies d² K, so at a
    constant impedance d = d_max the contact's stiffness is k whatever d_max: 1/(timeconst
    ζ) in the positive form, √stiffness in the negative one (at d < d_max, over solimp's
    ramp, it is d/d_max times this)."""
    return math.sqrt(mujoco_stiffness_damping(solref)[0])


def mujoco_impedance(depth: float, solimp: tuple[float, ...] = DEFAULT_SOLIMP) -> float:
    """MuJoCo's impedance d at a penetration ``depth`` >= 0, m: d0 + y (d_max − d0) with y
    its polynomial sigmoid of depth/width (u^p/mid^(p−1) up to the midpoint, 1 −
    (1−u)^p/(1−mid)^(p−1) after), d_max from the width on."""
    d0, dmax, width, mid, power = solimp
    u = depth / width
    if u >= 1:
        return dmax
    if u <= mid:
        y = u**power / mid ** (power - 1)
    else:
        y = 1 - (1 - u) ** power / (1 - mid) ** (power - 1)
    return d0 + y * (dmax - d0)


class MujocoContact(NamedTuple):
    """One impact on a MuJoCo contact, in continuous time (no time step)."""

    restitution: float
    """Speed where the body crosses the surface on the way out over its entry speed."""
    duration: float
    """Time from entry to exit, both at zero penetration, s."""
    peak_penetration: float
    """Deepest penetration, m."""
    release_depth: float
    """Penetration where the force fell to zero and let the body go, m (0: it did not)."""


@functools.lru_cache(maxsize=4096)
def mujoco_contact(
    v_in: float,
    solref: tuple[float, float],
    *,
    g: float,
    solimp: tuple[float, ...] = DEFAULT_SOLIMP,
) -> MujocoContact:
    """A body entering a MuJoCo contact at speed ``v_in`` under gravity ``g`` (along the
    entry), integrated in continuous time (DOP853, rtol 1e-11).

    MuJoCo's soft contact gives the constrained acceleration a₁ = (1 − d) a₀ + d a_ref
    (MuJoCo's "Computation" chapter, soft constraints): with the unconstrained a₀ = g (into
    the plane), a_ref = −B ẋ − K d x, K = k/d_max², B = b/d_max, the penetration obeys
    ẍ = g − f, f = d g + (d/d_max) b ẋ + (d/d_max)² k x the contact's force per unit mass, as
    long as f > 0; the solver clips it at 0, so the body is then free (ẍ = g) and, moving
    out, leaves. In contact gravity acts only through its share 1 − d, and the impedance d
    follows solimp's ramp (:func:`mujoco_impedance`). Released below the surface, the body
    rises freely to it: the exit speed is taken there.

    Args:
        v_in: entry speed > 0, m/s.
        solref: the contact's solref (either form).
        g: gravity along the entry, m/s² (>= 0).
        solimp: the contact's solimp.

    Returns:
        :class:`MujocoContact`.
    """
    if not v_in > 0:
        raise ValueError(f"v_in must be > 0, got {v_in!r}")
    k, b = mujoco_stiffness_damping(solref)
    dmax = solimp[1]

    def force(x: float, rate: float) -> float:
        d = mujoco_impedance(max(x, 0.0), solimp)
        share = d / dmax
        return d * g + share * b * rate + share * share * k * x

    def pushed(t, y):
        return [y[1], g - force(y[0], y[1])]

    def released(t, y):
        return force(y[0], y[1])

    def out(t, y):
        return y[0]

    def deepest(t, y):
        return y[1]

    released.terminal, released.direction = True, -1
    out.terminal, out.direction = True, -1
    deepest.direction = -1
    period = 2 * math.pi / math.sqrt(k)
    solution = integrate.solve_ivp(
        pushed,
        (0.0, 50 * period),
        [0.0, v_in],
        method="DOP853",
        rtol=1e-11,
        atol=1e-14 * max(v_in, 1.0) / math.sqrt(k),
        events=[released, out, deepest],
    )
    peak = float(solution.y_events[2][0][0]) if solution.t_events[2].size else 0.0
    x, rate = (float(value) for value in solution.y[:, -1])
    end = float(solution.t[-1])
    if solution.t_events[1].size or x <= 0:  # out at x = 0 with the force still pushing
        return MujocoContact(-rate / v_in, end, peak, 0.0)
    if solution.t_events[0].size == 0:  # never released, never out: it stays
        return MujocoContact(0.0, math.inf, peak, 0.0)
    # Released at depth x, moving out at −rate: free flight x + rate s + g s²/2 = 0.
    exit_speed = math.sqrt(max(rate * rate - 2 * g * x, 0.0))
    rise = x / exit_speed if g == 0 else (-rate - exit_speed) / g
    return MujocoContact(exit_speed / v_in, end + rise, peak, x)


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
