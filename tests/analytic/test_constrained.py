"""The §1 reactions of analytic/constrained.py against m a − F computed independently."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic import constrained as K
from mechval.analytic import sphere

G = 9.81


@pytest.mark.parametrize(
    ("theta", "theta_dot"), [(0.0, 3.0), (1.0, -2.0), (2.5, 0.7)], ids=["bottom", "side", "high"]
)
def test_circle_in_a_vertical_plane_is_the_rod_tension(theta, theta_dot):
    # A ring of radius l, θ from the bottom: φ·n equals m(l θ̇² + g cos θ) (§6).
    mass, length = 0.6, 1.7
    position = length * np.array([math.sin(theta), 0.0, -math.cos(theta)])
    normal = -position / length  # towards the centre
    binormal = np.array([0.0, 1.0, 0.0])
    reaction = K.curve_reaction(
        [0.0, 0.0, -mass * G], mass, length * theta_dot, 1 / length, normal, binormal
    )
    expected = mass * (length * theta_dot**2 + G * math.cos(theta))
    assert_allclose(reaction.normal_component, expected, rtol=1e-14, atol=1e-14)
    assert reaction.binormal_component == 0.0


def test_helix_reaction_is_m_a_minus_f():
    # r(p) = (ρ cos p, ρ sin p, h p); a = r'' ṗ² + r' p̈ with p̈ from m s̈ = F·t.
    rho, pitch, mass = 1.2, 0.4, 0.9
    force = np.array([0.3, -0.2, -mass * G])
    p, p_dot = 0.7, 2.3
    d1 = np.array([-rho * math.sin(p), rho * math.cos(p), pitch])
    d2 = np.array([-rho * math.cos(p), -rho * math.sin(p), 0.0])
    speed_p = np.linalg.norm(d1)
    tangent = d1 / speed_p
    p_ddot = (force @ tangent) / (mass * speed_p)  # |r'| constant, so s̈ = |r'| p̈
    acceleration = d2 * p_dot**2 + d1 * p_ddot
    normal = -np.array([math.cos(p), math.sin(p), 0.0])
    binormal = np.cross(tangent, normal)
    kappa = rho / (rho**2 + pitch**2)
    reaction = K.curve_reaction(force, mass, speed_p * p_dot, kappa, normal, binormal)
    assert_allclose(reaction.vector, mass * acceleration - force, rtol=1e-14, atol=1e-14)
    assert abs(reaction.vector @ tangent) < 1e-14


def test_sphere_surface_reaction_matches_section_8():
    radius, mass = 1.3, 0.7
    theta, phi, theta_dot, phi_dot = 2.0, 0.3, 0.5, 1.2
    s, c = math.sin(theta), math.cos(theta)
    x = radius * np.array([s * math.cos(phi), s * math.sin(phi), c])
    v = radius * np.array(
        [
            c * math.cos(phi) * theta_dot - s * math.sin(phi) * phi_dot,
            c * math.sin(phi) * theta_dot + s * math.cos(phi) * phi_dot,
            -s * theta_dot,
        ]
    )
    energy = 0.5 * mass * v @ v + mass * G * x[2]
    reaction = K.surface_reaction([0.0, 0.0, -mass * G], mass, v, x, np.eye(3))
    lam = sphere.reaction_multiplier(theta, energy, radius=radius, g=G, mass=mass)
    assert_allclose(reaction.multiplier, lam, rtol=1e-14, atol=0)
    assert_allclose(reaction.vector, lam * x, rtol=1e-14, atol=1e-14)


def test_cylinder_is_vectorised_over_a_trajectory():
    # On x² + y² = R² turning at Ω and falling freely: φ = −m R Ω² r̂, λ = −m Ω².
    radius, mass, spin = 0.8, 1.1, 3.0
    t = np.linspace(0, 1, 5)
    position = np.stack([radius * np.cos(spin * t), radius * np.sin(spin * t), -G * t**2 / 2], -1)
    velocity = np.stack(
        [-radius * spin * np.sin(spin * t), radius * spin * np.cos(spin * t), -G * t], -1
    )
    gradient = position * [1, 1, 0]
    hessian = np.broadcast_to(np.diag([1.0, 1.0, 0.0]), (5, 3, 3))
    force = np.broadcast_to([0.0, 0.0, -mass * G], (5, 3))
    reaction = K.surface_reaction(force, mass, velocity, gradient, hessian)
    assert_allclose(reaction.multiplier, -mass * spin**2, rtol=1e-14)
    assert reaction.vector.shape == (5, 3)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        pytest.param(
            lambda: K.curve_reaction([0, 0, 1], 0.0, 1.0, 1.0, [1, 0, 0], [0, 1, 0]), "mass",
            id="mass",
        ),
        pytest.param(
            lambda: K.curve_reaction([0, 0, 1], 1.0, 1.0, -1.0, [1, 0, 0], [0, 1, 0]), "curvature",
            id="curvature",
        ),
        pytest.param(
            lambda: K.curve_reaction([0, 0, 1], 1.0, 1.0, 1.0, [2, 0, 0], [0, 1, 0]), "normal",
            id="normal-not-unit",
        ),
        pytest.param(
            lambda: K.curve_reaction([0, 0, 1], 1.0, 1.0, 1.0, [1, 0, 0], [1, 0, 0]), "binormal",
            id="not-orthogonal",
        ),
        pytest.param(
            lambda: K.curve_reaction([0, 1], 1.0, 1.0, 1.0, [1, 0, 0], [0, 1, 0]), "force",
            id="force-shape",
        ),
        pytest.param(
            lambda: K.curve_reaction([0, 0, 1], 1.0, math.nan, 1.0, [1, 0, 0], [0, 1, 0]), "speed",
            id="speed-nan",
        ),
        pytest.param(
            lambda: K.surface_reaction([0, 0, 1], 1.0, [1, 0, 0], [0, 0, 0], np.eye(3)),
            "gradient", id="gradient-zero",
        ),
        pytest.param(
            lambda: K.surface_reaction([0, 0, 1], 1.0, [1, 0, 0], [0, 0, 1], np.eye(2)),
            "hessian", id="hessian-shape",
        ),
        pytest.param(
            lambda: K.surface_reaction([0, 0, 1], 1.0, [math.inf, 0, 0], [0, 0, 1], np.eye(3)),
            "velocity", id="velocity-inf",
        ),
    ],
)  # fmt: skip
def test_invalid_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
