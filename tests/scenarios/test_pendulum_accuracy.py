"""Accuracy of each engine on the pendulum against the exact solution, with written bands.

The case: l = 1 m, g = 9.81 m/s², θ0 = 1 rad from rest (a clearly nonlinear swing,
k = sin 0.5), dt = 1 ms, 20 s (9 periods). h = ω0 dt with ω0 = √(g/l) is the
dimensionless step the linear-oscillator error theory of each method is written in.
Each band says where it comes from; none was fitted to the measurement.
"""

import math

import numpy as np
import pytest

from mechval.runner import OK, execute, make_spec
from tests.conftest import require_pair

THETA0, DT, DURATION, G, L = 1.0, 1e-3, 20.0, 9.81, 1.0
H = math.sqrt(G / L) * DT
E0_ABOVE_BOTTOM = 1 - math.cos(THETA0)  # (E0 − E_min)/(m g l)


def run(engine, options=None, dt=DT, duration=DURATION, keep=False):
    require_pair("pendulum", engine)
    spec = make_spec(
        "pendulum", engine, dt=dt, duration=duration, params={"theta0": THETA0}, options=options
    )
    record = execute(spec, keep_trajectory=keep)
    assert record.status == OK, record.message
    return record


SYMPLECTIC_EULER_FAMILY = [
    pytest.param("textbook", {"method": "symplectic_euler"}, id="textbook-symplectic_euler"),
    # MuJoCo's Euler is semi-implicit (velocity first): the same method.
    pytest.param("mujoco", {"integrator": "Euler"}, id="mujoco-Euler"),
    # Without damping MuJoCo's implicit integrator reduces to the same update.
    pytest.param("mujoco", {"integrator": "implicit"}, id="mujoco-implicit"),
    # Featherstone multibody with semi-implicit Euler.
    pytest.param("bullet", {"coordinates": "reduced"}, id="bullet-reduced"),
]


@pytest.mark.parametrize(("engine", "options"), SYMPLECTIC_EULER_FAMILY)
def test_semi_implicit_euler_period_and_bounded_energy(engine, options):
    record = run(engine, options)
    # Linear theory: the method's frequency is (2/dt) asin(ω dt/2), relative error h²/24;
    # the pendulum's lower frequency at finite amplitude only makes it smaller.
    assert record.observables["period"].rel_error < H**2 / 24
    # Its shadow Hamiltonian differs from E by at most (h/2) E in the linear case;
    # a factor 2 for the nonlinearity. A bound, not a growth: symplectic.
    assert record.observables["energy_drift"].measured < H * E0_ABOVE_BOTTOM


@pytest.mark.parametrize(("engine", "options"), SYMPLECTIC_EULER_FAMILY[1:])
def test_engines_semi_implicit_euler_is_the_textbook_method(engine, options):
    textbook = run("textbook", {"method": "symplectic_euler"}, keep=True)
    other = run(engine, options, keep=True)
    # Same method: equal up to the bob's inertia ratio ρ (2e-15 here: ω t ρ/2 ~ 6e-14
    # rad over 20 s) and the order of floating-point operations, whose rounding adds up
    # to at most ~N ε |θ| ≈ 2e4 × 2.2e-16 ≈ 4e-12 rad. A different first-order method
    # would differ by ~1e-3 rad.
    assert other.model_info["inertia_ratio"] < 1e-14
    difference = np.max(np.abs(other.trajectory["theta"] - textbook.trajectory["theta"]))
    assert difference < 1e-11


@pytest.mark.parametrize(
    ("engine", "options"),
    [
        pytest.param("textbook", {"method": "rk4"}, id="textbook-rk4"),
        pytest.param("mujoco", {"integrator": "RK4"}, id="mujoco-RK4"),
    ],
)
def test_rk4_period_and_energy(engine, options):
    record = run(engine, options)
    # Linear theory: relative frequency error h⁴/120 = 8e-13; the crossings' Hermite
    # interpolation and rounding add ~1e-13 s; 1e-11 leaves a decade for both.
    assert record.observables["period"].rel_error < 1e-11
    # RK4's energy error is O(h⁶) per step, ~N h⁶/72 ≈ 3e-13 over the run; 1e-11 leaves
    # room for the rounding of 2e4 steps.
    assert record.observables["energy_drift"].measured < 1e-11
    if engine == "mujoco":
        # Against the exact solution's tension in time: |dT/dθ| <= 3 m g and
        # |dT/dθ̇| = 2 m l θ̇ <= 2 m l ω0 √2, times the trajectory's error (< 1e-10 rad
        # by the period band over 9 periods of 2π): below 1e-9 m g.
        assert record.observables["tension"].measured < 1e-9


def test_velocity_verlet_period_and_energy():
    record = run("textbook", {"method": "velocity_verlet"})
    # Same linear frequency error as symplectic Euler: h²/24.
    assert record.observables["period"].rel_error < H**2 / 24
    # Energy error of velocity Verlet oscillates with amplitude h²/4 · E (linear case);
    # a factor 4 for the nonlinearity.
    assert record.observables["energy_drift"].measured < H**2 * E0_ABOVE_BOTTOM


def test_explicit_euler_energy_grows_as_theory_says():
    record = run("textbook", {"method": "explicit_euler"}, keep=True)
    trajectory = record.trajectory
    e = L * trajectory["theta_dot"] ** 2 / (2 * G) - np.cos(trajectory["theta"])
    # Linear theory: E_{n+1} = (1 + (ω dt)²) E_n, so E grows by exp(ω² dt t) with the
    # swing's own frequency ω = 2π/T (T the exact period at this amplitude).
    exact_period = record.observables["period"].reference
    omega = 2 * math.pi / exact_period
    predicted = E0_ABOVE_BOTTOM * (math.exp(omega**2 * DT * DURATION) - 1)
    growth = e[-1] - e[0]
    # The amplitude itself grows (and ω with it falls) during the run: 15 %.
    assert growth == pytest.approx(predicted, rel=0.15)
    assert growth > 0


def test_point_mass_tension_in_reduced_coordinates_is_exact():
    # MuJoCo's force sensor and Bullet's joint reaction solve for the reaction of the
    # state itself: they must equal m(l θ̇² + g cos θ) at that state to rounding. A
    # sign or a one-step misalignment would show as ~1e-2.
    for engine in ("mujoco", "bullet"):
        record = run(engine)
        assert record.observables["tension_residual"].measured < 1e-12, engine
        assert record.observables["constraint_violation"].measured < 1e-12, engine


def test_pymunk_pin_joint():
    record = run("pymunk", keep=True)
    trajectory = record.trajectory
    # Constraint drift: pymunk corrects a fraction of the error at the rate
    # ln(1/error_bias) per second (error_bias = 0.9^60 by default), while each step
    # the rod tends to stretch by the centripetal term v²/l · dt: the balance gives
    # |r − l| <= v_max² dt / (l · ln(1/error_bias)).
    v_max2 = 2 * G * L * E0_ABOVE_BOTTOM
    assert record.observables["constraint_violation"].measured < (
        v_max2 * DT / (L * math.log(1 / 0.9**60))
    )
    # Chipmunk moves the bodies before it solves the constraints, so the pin's impulse is
    # solved at the position after the step with the velocity before it (plus its bias
    # correction): it belongs to neither row exactly. Bound: within one step's change of
    # the tension, |dT/dt| dt/(m g) = 3 max|sin θ θ̇| dt (measured: shifting the rows by
    # ±1 or ½ step does not remove it).
    offset = 3 * np.max(np.abs(np.sin(trajectory["theta"]) * trajectory["theta_dot"])) * DT
    assert record.observables["tension_residual"].measured < offset
    # Velocity-level constraints dissipate: the energy at the end is below E0.
    e = L * trajectory["theta_dot"] ** 2 / (2 * G) - np.cos(trajectory["theta"])
    assert e[-1] < e[0]


def test_pymunk_energy_loss_is_first_order_in_dt():
    losses = [run("pymunk", dt=dt).observables["energy_drift"].measured for dt in (2e-3, 1e-3)]
    # A first-order method halves its loss with dt: ratio 2, ±20 % for the pre-asymptotic
    # amplitude dependence.
    assert losses[0] / losses[1] == pytest.approx(2.0, rel=0.2)


def test_bullet_point_to_point_constraint():
    record = run("bullet", {"coordinates": "maximal"})
    # The p2p constraint is solved at velocity level with ERP = 0.2 feedback, so the rod
    # is slightly elastic. As a user-facing bound at the default profile: the rod stays
    # within 0.5 % of its length and the period within 0.1 %.
    assert record.observables["constraint_violation"].measured < 5e-3 * L
    assert record.observables["period"].rel_error < 1e-3
    # Its bob is a compound pendulum (ρ = 1e-3): the reference accounts for it exactly.
    assert record.model_info["inertia_ratio"] == pytest.approx(1e-3)


def test_bullet_point_to_point_period_needs_the_compound_reference():
    # At dt = 0.1 ms the p2p period error falls well below the √(1+ρ) − 1 = 5e-4 shift
    # of its bob's inertia (ρ = 1e-3): against the compound reference it must be under a
    # tenth of that shift, which a point-mass reference could not pass.
    record = run("bullet", {"coordinates": "maximal"}, dt=1e-4, duration=5.0)
    shift = math.sqrt(1 + record.model_info["inertia_ratio"]) - 1
    assert record.observables["period"].rel_error < shift / 10
