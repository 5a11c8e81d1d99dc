"""analytic/certified.py: the two-tolerance bound covers the true error; the sharpness gate."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic import certified as CS


def _oscillator(omega, beta):
    def rhs(t, y):
        return [y[1], -2 * beta * y[1] - omega**2 * y[0]]

    return rhs


def _exact_oscillator(times, omega, beta, x0, v0):
    """Closed forms (underdamped / overdamped) written out here, independent of the module."""
    if beta < omega:
        w = np.sqrt(omega**2 - beta**2)
        decay = np.exp(-beta * times)
        x = decay * (x0 * np.cos(w * times) + (v0 + beta * x0) * np.sin(w * times) / w)
        v = decay * (v0 * np.cos(w * times) - (beta * v0 + omega**2 * x0) * np.sin(w * times) / w)
        return np.array([x, v])
    k = np.sqrt(beta**2 - omega**2)
    fast, slow = beta + k, omega**2 / (beta + k)
    a_slow, a_fast = (v0 + fast * x0) / (fast - slow), -(v0 + slow * x0) / (fast - slow)
    x = a_slow * np.exp(-slow * times) + a_fast * np.exp(-fast * times)
    v = -slow * a_slow * np.exp(-slow * times) - fast * a_fast * np.exp(-fast * times)
    return np.array([x, v])


CASES = [
    # True errors 7e-13 and 2e-13..4e-13, bounds 7e-10 and 2e-10..4e-10: ~1000x conservative.
    pytest.param(1.0, 0.0, 50.0, 1e-8, id="harmonic-8-periods"),
    pytest.param(2.0, 0.1, 30.0, 1e-8, id="lightly-damped"),
    # DOP853 at its stability limit (fast rate 17.8/s) under-reports its error, and here
    # the *fine* solve is the bad one (true error 1.39e-8 in v, coarse nearly exact): the
    # bound 1.39e-8 covers it only because |coarse − fine| contains the fine error. The
    # gate then (rightly) refuses engines with errors below 1.4e-7 against this reference.
    pytest.param(2.0, 9.0, 12.0, 1e-7, id="stiffish-overdamped"),
]


@pytest.mark.parametrize(("omega", "beta", "t_end", "largest_bound"), CASES)
def test_bound_covers_the_true_error(omega, beta, t_end, largest_bound):
    times = np.linspace(0.0, t_end, 201)
    reference = CS.certified_solve(_oscillator(omega, beta), times, [0.3, -0.7])
    exact = _exact_oscillator(times, omega, beta, 0.3, -0.7)
    true_error = np.abs(reference.y - exact).max(axis=1)
    assert np.all(true_error <= reference.error_bound)
    # ... and is not vacuous.
    assert np.all(reference.error_bound < largest_bound)
    assert reference.y.shape == (2, 201) and reference.error_bound.shape == (2,)
    assert_allclose(
        reference.pointwise_difference.max(axis=1), reference.error_bound, rtol=0, atol=1e-15 * 10
    )


def test_bound_tracks_the_coarse_tolerance():
    # Loosening the coarse solve loosens the bound, never the fine solution.
    times = np.linspace(0.0, 20.0, 41)
    tight = CS.certified_solve(_oscillator(1.0, 0.0), times, [1.0, 0.0], rtol=1e-10)
    loose = CS.certified_solve(_oscillator(1.0, 0.0), times, [1.0, 0.0], rtol=1e-7)
    assert np.all(loose.error_bound > 10 * tight.error_bound)
    assert_allclose(loose.y, tight.y, rtol=0, atol=0)


def test_rounding_floor_and_initial_time_only():
    # y' = 0: both solves are exact, the bound falls back to 10 ulps of |y|.
    times = np.array([0.0, 1.0, 2.0])
    constant = CS.certified_solve(lambda t, y: np.zeros_like(y), times, [4.0, 0.0])
    assert_allclose(constant.error_bound, [10 * np.finfo(float).eps * 4.0, 0.0], rtol=1e-15, atol=0)
    only_start = CS.certified_solve(lambda t, y: -y, [0.0], [1.0])
    assert only_start.y.shape == (1, 1) and only_start.evaluations == 0


def test_args_and_t0_are_passed():
    reference = CS.certified_solve(lambda t, y, k: -k * y, [1.0, 2.0], [1.0], t0=1.0, args=(0.5,))
    assert_allclose(reference.y[0], [1.0, np.exp(-0.5)], rtol=1e-12, atol=0)


def test_solver_failure_is_an_error():
    # y' = y² blows up at t = 1.
    with pytest.raises(RuntimeError, match="DOP853 failed"):
        CS.certified_solve(lambda t, y: y**2, [0.5, 2.0], [1.0])


SHARPNESS_CASES = [
    pytest.param(1e-12, 1e-10, True, id="100x"),
    pytest.param(1e-12, 1e-11, True, id="exactly-10x"),
    pytest.param(1e-12, 5e-12, False, id="5x"),
    pytest.param(1e-12, 0.0, False, id="engine-agrees-within-the-bound"),
    pytest.param(0.0, 1e-16, True, id="exact-reference"),
    pytest.param([1e-12, 1e-12], [1e-9, 1e-12], False, id="one-component-short"),
]


@pytest.mark.parametrize(("bound", "engine_error", "accepted"), SHARPNESS_CASES)
def test_check_reference_is_sharper(bound, engine_error, accepted):
    if accepted:
        margin = CS.check_reference_is_sharper(bound, engine_error)
        assert np.all(margin >= CS.SHARPNESS_FACTOR)
    else:
        with pytest.raises(CS.ReferenceNotSharpError, match="sharper"):
            CS.check_reference_is_sharper(bound, engine_error)


def test_custom_factor_and_margin():
    assert_allclose(CS.reference_margin([1e-12, 2e-12], 1e-10), [100.0, 50.0], rtol=1e-15, atol=0)
    CS.check_reference_is_sharper(1e-12, 3e-12, factor=2.0)
    with pytest.raises(CS.ReferenceNotSharpError):
        CS.check_reference_is_sharper(1e-12, 3e-12, factor=5.0)


def _rhs(t, y):
    return -y


BAD_INPUTS = [
    pytest.param(lambda: CS.certified_solve("f", [1.0], [1.0]), "fun", id="fun"),
    pytest.param(lambda: CS.certified_solve(_rhs, [2.0, 1.0], [1.0]), "t_eval", id="unsorted"),
    pytest.param(lambda: CS.certified_solve(_rhs, [[1.0]], [1.0]), "t_eval", id="t_eval-2d"),
    pytest.param(lambda: CS.certified_solve(_rhs, [np.nan], [1.0]), "t_eval", id="t_eval-nan"),
    pytest.param(lambda: CS.certified_solve(_rhs, [0.5], [1.0], t0=1.0), "t_eval", id="before"),
    pytest.param(lambda: CS.certified_solve(_rhs, [1.0], [np.inf]), "y0", id="y0-inf"),
    pytest.param(lambda: CS.certified_solve(_rhs, [1.0], [[1.0]]), "y0", id="y0-2d"),
    pytest.param(lambda: CS.certified_solve(_rhs, [1.0], [1.0], rtol=-1.0), "rtol", id="rtol"),
    pytest.param(
        lambda: CS.certified_solve(_rhs, [1.0], [1.0], rtol=1e-14, fine_rtol=1e-13),
        "fine_rtol",
        id="fine-not-finer",
    ),
    pytest.param(
        lambda: CS.certified_solve(_rhs, [1.0], [1.0], fine_rtol=1e-15),
        "fine_rtol",
        id="fine-below-scipy-floor",
    ),
    pytest.param(lambda: CS.certified_solve(_rhs, [1.0], [1.0], scale=0.0), "scale", id="scale"),
    pytest.param(
        lambda: CS.check_reference_is_sharper(-1.0, 1.0),
        "reference_error_bound",
        id="bound-negative",
    ),
    pytest.param(
        lambda: CS.check_reference_is_sharper(1.0, np.nan), "engine_error", id="engine-nan"
    ),
    pytest.param(
        lambda: CS.check_reference_is_sharper(1.0, 1.0, factor=0.5), "factor", id="factor"
    ),
]


@pytest.mark.parametrize(("call", "name"), BAD_INPUTS)
def test_bad_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()
