"""Certified numerical references for scenarios without a closed form.

A reference is only useful if it is known to be much more accurate than the engine it
judges. :func:`certified_solve` integrates an ODE with scipy's DOP853 twice, at a
coarse tolerance (default rtol 1e-10) and a fine one (default 1e-13), each with dense
output evaluated at the requested times, and returns the fine solution with, per
component, error_bound = max over the times of |y_coarse − y_fine|.

Why that is a bound on the fine solution's error: DOP853's global error shrinks roughly
in proportion to the tolerance, so the fine solution's error is ~1000x smaller than the
coarse one's and |y_coarse − y_fine| ≈ |error of y_coarse| >> |error of y_fine|. The
difference also catches what the local error estimate misses (both solves' dense-output
interpolation between steps; mildly stiff problems where DOP853 steps at its stability
limit and under-estimates its error): those hit the coarse solve harder. It is an
estimate, not a proof: it assumes both solves are in the asymptotic regime (the error
decreases with the tolerance). Where that fails, it is usually because one of the two
solves is bad and the difference still shows it (tests/analytic/test_certified.py has a
mildly stiff oscillator where the fine solve is the worse one, off by 1.4e-8, and the
bound is 1.4e-8); for stiff scenarios prefer an implicit method. It is floored at 10 ulps
of the largest |y| of the component, because two solves that agree to the last bits say
nothing below rounding.

:func:`check_reference_is_sharper` then refuses a comparison unless the engine's
measured error is at least ``SHARPNESS_FACTOR`` = 10 times the reference's bound. The
measured error e_m = |engine − reference| differs from the true one by at most the
bound b, so e_m >= 10 b keeps the reported error within 10% of the truth (0.04 decades
on a log plot, enough for error-vs-dt slopes): the harness never reports an "engine
error" that is really the reference's own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from ._checks import as_finite, as_nonnegative, as_positive

SHARPNESS_FACTOR = 10.0
"""How many times the reference's error bound an engine's error must reach."""

# scipy raises rtol below 100 ulps to 100 ulps with a warning; refuse it instead.
_SMALLEST_RTOL = 100 * np.finfo(float).eps
_ROUNDING_FLOOR_ULPS = 10


class CertifiedSolution(NamedTuple):
    """A DOP853 reference with its own error bound."""

    t: np.ndarray
    """Times of the samples, shape (n_times,), s."""
    y: np.ndarray
    """Fine-tolerance solution at ``t``, shape (n_components, n_times)."""
    error_bound: np.ndarray
    """Per component, max over ``t`` of |y_coarse − y_fine| (floored at 10 ulps of the
    component's largest |y|), shape (n_components,)."""
    pointwise_difference: np.ndarray
    """|y_coarse − y_fine| at each time, shape (n_components, n_times)."""
    evaluations: int
    """Right-hand-side evaluations of both solves together."""


class ReferenceNotSharpError(RuntimeError):
    """An engine's error is too close to the reference's own error bound to be measured."""


def _solve(fun, t_span, y0, t_eval, rtol, scale, args):
    solution = solve_ivp(
        fun,
        t_span,
        y0,
        method="DOP853",
        t_eval=t_eval,
        rtol=rtol,
        atol=rtol * scale,
        args=args,
    )
    if not solution.success:
        raise RuntimeError(f"DOP853 failed at rtol={rtol}: {solution.message}")
    return solution


def certified_solve(
    fun: Callable,
    t_eval,
    y0,
    *,
    t0: float = 0.0,
    rtol: float = 1e-10,
    fine_rtol: float = 1e-13,
    scale=None,
    args: tuple = (),
) -> CertifiedSolution:
    """Solve y' = fun(t, y) from y(t0) = y0 with DOP853 at two tolerances.

    Both solves use atol = rtol · scale per component, so that a component passing
    through zero is still held to the same relative standard as its typical size.

    Args:
        fun: right-hand side ``fun(t, y, *args)`` returning an array like ``y``.
        t_eval: sample times, strictly increasing, >= t0, shape (n_times,).
        y0: initial state, shape (n_components,).
        t0: initial time.
        rtol: coarse relative tolerance, > fine_rtol.
        fine_rtol: fine relative tolerance, the reference's, >= 100 ulps (2.2e-14).
        scale: typical magnitude of each component, > 0, shape (n_components,) or scalar
            (default max(|y0|, 1) per component).
        args: extra arguments passed to ``fun``.

    Returns:
        :class:`CertifiedSolution`.

    Raises:
        ValueError: on bad inputs (named in the message).
        RuntimeError: if either solve fails.
    """
    if not callable(fun):
        raise ValueError(f"fun must be callable, got {fun!r}")
    t0 = float(as_finite("t0", t0))
    t_eval = as_finite("t_eval", t_eval)
    if t_eval.ndim != 1 or t_eval.size == 0:
        raise ValueError(f"t_eval must be a non-empty 1-D array, got shape {t_eval.shape}")
    if np.any(np.diff(t_eval) <= 0):
        raise ValueError(f"t_eval must be strictly increasing, got {t_eval!r}")
    if t_eval[0] < t0:
        raise ValueError(f"t_eval must start at or after t0 = {t0}, got {t_eval[0]}")
    y0 = as_finite("y0", y0)
    if y0.ndim != 1:
        raise ValueError(f"y0 must be 1-D, got shape {y0.shape}")
    rtol = float(as_positive("rtol", rtol))
    fine_rtol = float(as_positive("fine_rtol", fine_rtol))
    if fine_rtol < _SMALLEST_RTOL:
        raise ValueError(f"fine_rtol must be >= {_SMALLEST_RTOL:.3g}, got {fine_rtol}")
    if not fine_rtol < rtol:
        raise ValueError(f"fine_rtol must be smaller than rtol = {rtol}, got {fine_rtol}")
    scale = np.maximum(np.abs(y0), 1.0) if scale is None else as_positive("scale", scale)
    scale = np.broadcast_to(scale, y0.shape)
    t_end = float(t_eval[-1])
    if t_end == t0:  # only the initial state requested
        y = y0[:, np.newaxis].copy()
        floor = _ROUNDING_FLOOR_ULPS * np.finfo(float).eps * np.abs(y0)
        return CertifiedSolution(t_eval, y, floor, np.zeros_like(y), 0)
    coarse = _solve(fun, (t0, t_end), y0, t_eval, rtol, scale, args)
    fine = _solve(fun, (t0, t_end), y0, t_eval, fine_rtol, scale, args)
    difference = np.abs(coarse.y - fine.y)
    floor = _ROUNDING_FLOOR_ULPS * np.finfo(float).eps * np.max(np.abs(fine.y), axis=1)
    bound = np.maximum(difference.max(axis=1), floor)
    return CertifiedSolution(t_eval, fine.y, bound, difference, int(coarse.nfev + fine.nfev))


def reference_margin(reference_error_bound, engine_error) -> np.ndarray:
    """engine_error / reference_error_bound per component (inf where the bound is 0).

    Args:
        reference_error_bound: the reference's bound (e.g.
            :attr:`CertifiedSolution.error_bound`), >= 0.
        engine_error: the engine's measured error |engine − reference| (max over time),
            >= 0, broadcastable with the bound.
    """
    bound = as_nonnegative("reference_error_bound", reference_error_bound)
    error = as_nonnegative("engine_error", engine_error)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(bound > 0, error / np.where(bound > 0, bound, 1.0), np.inf)
    return margin


def check_reference_is_sharper(
    reference_error_bound, engine_error, *, factor: float = SHARPNESS_FACTOR
) -> np.ndarray:
    """Refuse a comparison whose reference is not at least ``factor`` times sharper.

    An engine's measured error e_m is only meaningful if e_m >= factor · b, b the
    reference's error bound: then the true engine error lies within e_m(1 ± 1/factor).
    The default factor 10 keeps the reported error within 10%. An engine that agrees
    with the reference to within the reference's own bound fails too: its error is
    then unmeasured (use a sharper reference), not zero.

    Args:
        reference_error_bound: the reference's bound, >= 0, per component or scalar.
        engine_error: the engine's measured error, >= 0, broadcastable with the bound.
        factor: required ratio, >= 1.

    Returns:
        The margins engine_error / reference_error_bound (all >= factor).

    Raises:
        ReferenceNotSharpError: if any component's margin is below ``factor``.
        ValueError: on negative or non-finite inputs.
    """
    factor = float(as_finite("factor", factor))
    if factor < 1:
        raise ValueError(f"factor must be >= 1, got {factor}")
    margin = reference_margin(reference_error_bound, engine_error)
    short = np.flatnonzero(np.atleast_1d(margin) < factor)
    if short.size:
        raise ReferenceNotSharpError(
            f"reference not {factor:g}x sharper than the engine at component(s) "
            f"{short.tolist()}: engine error / reference bound = "
            f"{np.atleast_1d(margin)[short].tolist()}"
        )
    return margin
