"""The reaction of a smooth constraint as an output: docs/physics.md §1.

On a smooth fixed curve x(s) the particle obeys m s̈ = F·t and the reaction φ has no
tangential part:

    φ·n = m ṡ²/ρ − F·n,    φ·b = −F·b,

(t, n, b the Frenet frame, ρ = 1/κ the radius of curvature). On a smooth surface
f(x) = 0 the reaction is φ = λ∇f with

    λ |∇f|² = −m ẋ·H ẋ − F·∇f,   H the Hessian of f.

Both follow from m ẍ = F + φ and the constraint differentiated twice. The
functions take numpy vectors and broadcast over leading axes (a trajectory of
shape (N, 3), say).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._checks import as_finite, as_nonnegative, as_positive, scalar_or_array

# Unit vectors and orthogonality are checked to this tolerance.
FRAME_TOLERANCE = 1e-10


class CurveReaction(NamedTuple):
    """Reaction of a smooth fixed curve on the particle (§1)."""

    normal_component: float | np.ndarray
    """φ·n = m ṡ² κ − F·n (N)."""
    binormal_component: float | np.ndarray
    """φ·b = −F·b (N)."""
    vector: np.ndarray
    """φ = (φ·n) n + (φ·b) b, shape (..., 3); no tangential part."""


class SurfaceReaction(NamedTuple):
    """Reaction of a smooth surface f(x) = 0 on the particle (§1)."""

    multiplier: float | np.ndarray
    """λ = (−m ẋ·H ẋ − F·∇f)/|∇f|²."""
    vector: np.ndarray
    """φ = λ ∇f, shape (..., 3)."""


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis, broadcasting the others."""
    return np.einsum("...i,...i->...", a, b)


def _check_vector(name: str, value) -> np.ndarray:
    """Finite array whose last axis has length 3."""
    array = as_finite(name, value)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(f"{name} must have a last axis of length 3, got shape {array.shape}")
    return array


def curve_reaction(force, mass: float, speed, curvature, normal, binormal) -> CurveReaction:
    """Reaction of a smooth fixed curve: φ·n = m ṡ² κ − F·n, φ·b = −F·b (§1).

    Args:
        force: the applied (active) force F, shape (..., 3).
        mass: m > 0.
        speed: ṡ, shape (...).
        curvature: κ = 1/ρ >= 0 (0 on a straight stretch), shape (...).
        normal: principal unit normal n (towards the centre of curvature), (..., 3).
        binormal: unit binormal b = t × n, (..., 3), orthogonal to ``normal``.

    Returns:
        :class:`CurveReaction`.

    Raises:
        ValueError: non-finite input, mass <= 0, κ < 0, n or b not unit, n·b ≠ 0.
    """
    force = _check_vector("force", force)
    mass = float(as_positive("mass", mass))
    speed = as_finite("speed", speed)
    curvature = as_nonnegative("curvature", curvature)
    normal = _check_vector("normal", normal)
    binormal = _check_vector("binormal", binormal)
    if np.any(np.abs(np.linalg.norm(normal, axis=-1) - 1.0) > FRAME_TOLERANCE):
        raise ValueError(f"normal must be a unit vector, got {normal!r}")
    if np.any(np.abs(np.linalg.norm(binormal, axis=-1) - 1.0) > FRAME_TOLERANCE):
        raise ValueError(f"binormal must be a unit vector, got {binormal!r}")
    if np.any(np.abs(_dot(normal, binormal)) > FRAME_TOLERANCE):
        raise ValueError(f"binormal must be orthogonal to normal, got {binormal!r}")
    along_normal = mass * speed**2 * curvature - _dot(force, normal)
    along_binormal = -_dot(force, binormal)
    vector = along_normal[..., None] * normal + along_binormal[..., None] * binormal
    return CurveReaction(scalar_or_array(along_normal), scalar_or_array(along_binormal), vector)


def surface_reaction(force, mass: float, velocity, gradient, hessian) -> SurfaceReaction:
    """Reaction of a smooth surface f = 0: φ = λ∇f, λ|∇f|² = −m ẋ·Hẋ − F·∇f (§1).

    Args:
        force: applied force F, shape (..., 3).
        mass: m > 0.
        velocity: ẋ, tangent to the surface, shape (..., 3).
        gradient: ∇f at the particle, nonzero, shape (..., 3).
        hessian: H = ∇∇f at the particle, shape (..., 3, 3).

    Returns:
        :class:`SurfaceReaction`.

    Raises:
        ValueError: non-finite input, mass <= 0, ∇f = 0, wrong shapes.
    """
    force = _check_vector("force", force)
    mass = float(as_positive("mass", mass))
    velocity = _check_vector("velocity", velocity)
    gradient = _check_vector("gradient", gradient)
    hessian = as_finite("hessian", hessian)
    if hessian.ndim < 2 or hessian.shape[-2:] != (3, 3):
        raise ValueError(f"hessian must have trailing shape (3, 3), got {hessian.shape}")
    norm2 = _dot(gradient, gradient)
    if np.any(norm2 == 0.0):
        raise ValueError(f"gradient must be nonzero (a regular surface), got {gradient!r}")
    curvature_term = np.einsum("...i,...ij,...j->...", velocity, hessian, velocity)
    multiplier = (-mass * curvature_term - _dot(force, gradient)) / norm2
    return SurfaceReaction(scalar_or_array(multiplier), multiplier[..., None] * gradient)
