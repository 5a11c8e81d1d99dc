"""The torque-free asymmetric rigid body (Landau & Lifshitz, Mechanics §37; docs/physics.md §12).

Euler's equations I1 ω̇1 = (I2 − I3) ω2 ω3 (and cyclically) conserve the energy
2E = Σ I_i ω_i² and L² = Σ I_i² ω_i². Label the axes a, b, c with b the intermediate moment
and c the axis the body turns about without its rate changing sign: the largest moment where
L² > 2E I_b, the smallest where L² < 2E I_b. Then

    ω_a = A cn(u, m),  ω_b = B sn(u, m),  ω_c = C dn(u, m),  u = λ (t − t0),

with A² = (2E I_c − L²)/(I_a (I_c − I_a)), B² = (2E I_c − L²)/(I_b (I_c − I_b)),
C² = (L² − 2E I_a)/(I_c (I_c − I_a)), λ² = (I_c − I_b)(L² − 2E I_a)/(I_a I_b I_c) and
m = k² = (I_b − I_a)(2E I_c − L²)/((I_c − I_b)(L² − 2E I_a)) (each ratio positive in
either regime). ω_a and ω_b have period T = 4 K(m)/λ; near the intermediate axis m → 1
and T grows as ln(1/(1 − m)): the Dzhanibekov flip, ω_b swinging between ±B.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.special import ellipj, ellipk, ellipkinc


class FreeTop(NamedTuple):
    """The motion's constants: the axes' roles (indices 0..2), amplitudes, rate, modulus."""

    a: int
    b: int
    c: int
    amplitudes: tuple[float, float, float]
    """A, B, C, with the sign of ω_c (dn > 0) on C."""
    rate: float
    """λ, signed so that u grows along the motion's direction, 1/s."""
    m: float
    """k², the parameter of the Jacobi functions."""
    u0: float
    """u at t = 0."""
    energy: float
    """E = ½ Σ I_i ω_i², J (with the moments in kg m²)."""
    momentum: float
    """|L|, kg m²/s."""

    @property
    def period(self) -> float:
        """T = 4 K(m)/|λ|, the period of ω_a and ω_b, s."""
        return 4.0 * float(ellipk(self.m)) / abs(self.rate)


def euler_rhs(moments, omega) -> np.ndarray:
    """Euler's torque-free equations: ω̇ of the body rates ``omega`` (shape (3,) or (3, n))."""
    i1, i2, i3 = moments
    w1, w2, w3 = omega
    return np.array([(i2 - i3) * w2 * w3 / i1, (i3 - i1) * w3 * w1 / i2, (i1 - i2) * w1 * w2 / i3])


def free_top(moments, omega0) -> FreeTop:
    """The elliptic solution through the body rates ``omega0`` at t = 0. Raises on the
    separatrix L² = 2E I_b (an infinite period) and for a body not turning."""
    moments, omega0 = np.asarray(moments, float), np.asarray(omega0, float)
    two_e = float(np.sum(moments * omega0**2))
    l2 = float(np.sum((moments * omega0) ** 2))
    if two_e == 0.0:
        raise ValueError("the body does not turn: every rate is 0")
    order = [int(i) for i in np.argsort(moments, kind="stable")]
    b = order[1]
    if l2 == two_e * moments[b] and moments[b] not in (moments[order[0]], moments[order[2]]):
        raise ValueError("L² = 2E I_b: the separatrix, whose period is infinite")
    a, c = (order[0], order[2]) if l2 > two_e * moments[b] else (order[2], order[0])
    ia, ib, ic = moments[a], moments[b], moments[c]
    # max(.., 0): a rotation about a principal axis rounds to a tiny negative square.
    big_a = math.sqrt(max((two_e * ic - l2) / (ia * (ic - ia)), 0.0))
    big_b = math.sqrt(max((two_e * ic - l2) / (ib * (ic - ib)), 0.0))
    big_c = math.sqrt(max((l2 - two_e * ia) / (ic * (ic - ia)), 0.0))
    rate = math.sqrt((ic - ib) * (l2 - two_e * ia) / (ia * ib * ic))
    m = (ib - ia) * (two_e * ic - l2) / ((ic - ib) * (l2 - two_e * ia))
    m = min(max(m, 0.0), 1.0)
    big_c = math.copysign(big_c, omega0[c])
    # u0 from sn u0 = ω_b/B, cn u0 = ω_a/A (the amplitude φ = am u0); ellipkinc is F(φ|m).
    phi = math.atan2(omega0[b] / big_b, omega0[a] / big_a) if big_a * big_b > 0 else 0.0
    u0 = float(ellipkinc(phi, m))
    # λ's sign: the model's ω̇ at t = 0 must point along Euler's.
    model = np.zeros(3)
    sn, cn, dn, _ = ellipj(u0, m)
    model[a], model[b], model[c] = -big_a * sn * dn, big_b * cn * dn, -m * big_c * sn * cn
    if float(np.dot(model, euler_rhs(moments, omega0))) < 0.0:
        rate = -rate
    return FreeTop(a, b, c, (big_a, big_b, big_c), rate, m, u0, 0.5 * two_e, math.sqrt(l2))


def body_rates(top: FreeTop, times) -> np.ndarray:
    """ω(t) in the body frame, shape (len(times), 3)."""
    times = np.atleast_1d(np.asarray(times, float))
    sn, cn, dn, _ = ellipj(top.u0 + top.rate * times, top.m)
    rates = np.empty((len(times), 3))
    big_a, big_b, big_c = top.amplitudes
    rates[:, top.a], rates[:, top.b], rates[:, top.c] = big_a * cn, big_b * sn, big_c * dn
    return rates
