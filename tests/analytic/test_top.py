"""analytic/top.py against DOP853 on Euler's equations and mpmath (docs/physics.md §12).

Check values: scipy's DOP853 at rtol = atol = 1e-12 integrating I ω̇ = I ω × ω from ω0
(the body rates, and the period from the intermediate axis's upward zero crossings found
by events); the period also as 4 K(m)/λ in mpmath at 30 digits from the closed forms of m
and λ written out here (Landau & Lifshitz §37), and in the symmetric limit I1 = I2 as the
body-frame precession 2π/|Ω|, Ω = (I3 − I1) ω3/I1.
"""

import math

import mpmath as mp
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from mechval.analytic import top as T

mp.mp.dps = 30

CASES = [
    pytest.param((1.0, 2.0, 3.0), (0.1, 1.0, 0.1), id="near-intermediate"),
    pytest.param((1.0, 2.0, 3.0), (0.3, 0.3, 1.0), id="near-largest"),
    pytest.param((1.0, 2.0, 3.0), (1.0, 0.3, 0.2), id="near-smallest"),
    pytest.param((3.0, 1.0, 2.5), (-0.4, 0.7, -1.2), id="axes-permuted"),
    pytest.param((2.0, 1.5, 1.0), (0.02, -2.0, 0.03), id="flip-reversed-order"),
    pytest.param((1.0, 1.0, 1.8), (0.6, -0.2, 0.9), id="symmetric"),
]


def _dop853(moments, omega0, duration, **events):
    return solve_ivp(
        lambda _, w: T.euler_rhs(moments, w),
        (0.0, duration),
        omega0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
        **events,
    )


@pytest.mark.parametrize(("moments", "omega0"), CASES)
def test_body_rates_against_dop853(moments, omega0):
    top = T.free_top(moments, omega0)
    times = np.linspace(0.0, 2.5 * top.period, 401)
    solution = _dop853(moments, omega0, times[-1])
    assert_allclose(T.body_rates(top, times), solution.sol(times).T, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("moments", "omega0"), CASES)
def test_period_against_dop853_crossings(moments, omega0):
    top = T.free_top(moments, omega0)

    def upward(_, w):
        return w[top.b]

    upward.direction = 1.0
    solution = _dop853(moments, omega0, 3.2 * top.period, events=upward)
    crossings = solution.t_events[0]
    assert len(crossings) >= 3
    assert np.diff(crossings) == pytest.approx(np.full(len(crossings) - 1, top.period), rel=1e-9)


def _mp_period(moments, omega0):
    """4 K(m)/λ in mpmath, the regime chosen from L² against 2E I_b."""
    moments = [mp.mpf(str(i)) for i in moments]
    omega0 = [mp.mpf(str(w)) for w in omega0]
    two_e = sum(i * w**2 for i, w in zip(moments, omega0, strict=True))
    l2 = sum((i * w) ** 2 for i, w in zip(moments, omega0, strict=True))
    low, mid, high = sorted(moments)
    if l2 < two_e * mid:  # rotation about the smallest axis: swap the roles of 1 and 3
        low, high = high, low
    rate = mp.sqrt((high - mid) * (l2 - two_e * low) / (low * mid * high))
    m = (mid - low) * (two_e * high - l2) / ((high - mid) * (l2 - two_e * low))
    return 4 * mp.ellipk(m) / rate


@pytest.mark.parametrize(("moments", "omega0"), CASES)
def test_period_against_mpmath(moments, omega0):
    """To 1e-13, or to the rounding of m amplified near the separatrix: K(m) grows as
    ln(1/(1 − m)), so a rounding ε of m moves T by about ε/((1 − m) 2 K)."""
    top = T.free_top(moments, omega0)
    floor = 10 * np.finfo(float).eps / ((1.0 - top.m) * 2.0 * ellipk(top.m))
    assert top.period == pytest.approx(float(_mp_period(moments, omega0)), rel=max(1e-13, floor))


def test_symmetric_limit_is_the_body_frame_precession():
    top = T.free_top((1.0, 1.0, 1.8), (0.6, -0.2, 0.9))
    assert top.m == 0.0
    assert top.period == pytest.approx(2 * math.pi / (0.8 * 0.9), rel=1e-14)


def test_near_intermediate_is_the_flip():
    """The report's flip at ω0 = (0.1, 1, 0.1), I = (1, 2, 3): 2E = 2.04, L² = 4.1, so
    k² = (I2 − I1)(2E I3 − L²)/((I3 − I2)(L² − 2E I1)) = 2.02/2.06 = 101/103, and ω2
    swings between ±B, B² = (2E I3 − L²)/(I2 (I3 − I2)) = 1.01."""
    top = T.free_top((1.0, 2.0, 3.0), (0.1, 1.0, 0.1))
    assert top.b == 1
    assert top.m == pytest.approx(101 / 103, rel=1e-14)
    assert top.amplitudes[1] == pytest.approx(math.sqrt(1.01), rel=1e-14)
    rates = T.body_rates(top, np.linspace(0.0, top.period, 2001))
    assert rates[:, 1].max() == pytest.approx(top.amplitudes[1], rel=1e-6)
    assert rates[:, 1].min() == pytest.approx(-top.amplitudes[1], rel=1e-6)


@pytest.mark.parametrize(("moments", "omega0"), CASES)
def test_energy_and_momentum_magnitude_are_constant(moments, omega0):
    top = T.free_top(moments, omega0)
    rates = T.body_rates(top, np.linspace(0.0, 2 * top.period, 301))
    i = np.asarray(moments)
    assert_allclose(0.5 * np.sum(i * rates**2, axis=1), top.energy, rtol=1e-13)
    assert_allclose(np.linalg.norm(i * rates, axis=1), top.momentum, rtol=1e-13)


def test_separatrix_and_rest_are_refused():
    with pytest.raises(ValueError, match="separatrix"):
        T.free_top((1.0, 2.0, 3.0), (0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="does not turn"):
        T.free_top((1.0, 2.0, 3.0), (0.0, 0.0, 0.0))
