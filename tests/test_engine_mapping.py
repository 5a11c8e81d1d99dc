"""The mapping from physical parameters to each engine's, read back from the engine."""

import math

import mujoco
import pybullet as p
import pytest

from mechval.engines import ENGINES
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.pendulum import (
    BULLET_MAXIMAL_INERTIA_RATIO,
    build_bullet,
    build_mujoco,
)

PARAMS = SCENARIOS["pendulum"].make_params({"length": 0.7, "mass": 2.5, "g": 9.7})


@pytest.mark.parametrize("integrator", ["Euler", "RK4", "implicit", "implicitfast"])
def test_mujoco_model_carries_the_parameters(integrator):
    options = {"integrator": integrator, "cone": "elliptic", "impratio": 3, "noslip_iterations": 7}
    simulation = ENGINES["mujoco"].open(
        SCENARIOS["pendulum"], PARAMS, 0.004, ENGINES["mujoco"].check_options(options)
    )
    model = simulation.model
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == 3
    assert model.opt.noslip_iterations == 7
    assert model.opt.timestep == 0.004
    assert model.opt.integrator == getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    assert model.opt.gravity[2] == -9.7
    assert model.body_mass[1] == 2.5
    assert model.body_ipos[1][2] == -0.7
    # The inertia the reference is told about is the one MuJoCo integrates.
    ratio = model.body_inertia[1][1] / (2.5 * 0.7**2)
    assert ratio == pytest.approx(simulation.model_info["inertia_ratio"], rel=1e-12)
    assert ratio < 1e-14  # a point mass to MuJoCo's smallest inertia


@pytest.mark.parametrize(
    ("coordinates", "ratio"),
    [("reduced", None), ("maximal", BULLET_MAXIMAL_INERTIA_RATIO)],
)
def test_bullet_bodies_carry_the_parameters(coordinates, ratio):
    client = p.connect(p.DIRECT)
    try:
        options = ENGINES["bullet"].check_options({"coordinates": coordinates})
        model = build_bullet(p, client, PARAMS, options)
        bodies = [
            p.getBodyUniqueId(i, physicsClientId=client)
            for i in range(p.getNumBodies(physicsClientId=client))
        ]
        link = 0 if coordinates == "reduced" else -1
        body = bodies[0] if coordinates == "reduced" else bodies[-1]
        mass, _, inertia, *_ = p.getDynamicsInfo(body, link, physicsClientId=client)
        assert mass == 2.5
        assert inertia[1] / (2.5 * 0.7**2) == pytest.approx(model.model_info["inertia_ratio"])
        if ratio is not None:
            assert model.model_info["inertia_ratio"] == ratio
        # getDynamicsInfo does not return damping; that Bullet's default 0.04 is off shows
        # in test_accuracy: the multibody follows undamped symplectic Euler to 3e-8 rad.
    finally:
        p.disconnect(physicsClientId=client)


@pytest.mark.parametrize(
    ("engine", "options", "tolerance"),
    [
        # Reduced coordinates: the reaction of the initial state itself, to rounding.
        ("mujoco", {}, 1e-12),
        ("mujoco", {"integrator": "RK4"}, 1e-12),
        ("bullet", {}, 1e-12),
        # pymunk's impulse is the first step's average: within one step's change.
        ("pymunk", {}, 1e-3),
    ],
)
def test_tension_sign_in_compression(engine, options, tolerance):
    # From rest at 3 rad the rod pushes: T = m g cos(3) < 0.
    spec = make_spec(
        "pendulum", engine, dt=1e-4, duration=1e-2, params={"theta0": 3.0}, options=options
    )
    record = execute(spec, keep_trajectory=True)
    tension = record.trajectory["tension"][0]
    assert tension < 0
    assert tension == pytest.approx(9.81 * math.cos(3.0), abs=tolerance * 9.81)


def test_mujoco_xml_is_built_from_the_parameters():
    xml = build_mujoco(PARAMS, {}).xml
    assert 'mass="2.5"' in xml and 'gravity="0 0 -9.7"' in xml and 'pos="0 0 -0.7"' in xml


@pytest.mark.parametrize(
    ("engine", "options"), [("bullet", {"coordinates": "maximal"}), ("pymunk", {})]
)
def test_free_bob_energy_comes_from_its_own_state(engine, options):
    # A free bob's rod can stretch and it can move radially: E is taken from its world
    # velocity, spin and height, which at t = 0 is the exact initial energy.
    spec = make_spec(
        "pendulum",
        engine,
        dt=1e-3,
        duration=5,
        params={"theta0": 1.0, "omega0": 2.0},
        options=options,
    )
    record = execute(spec, keep_trajectory=True)
    scenario, params = SCENARIOS["pendulum"], SCENARIOS["pendulum"].make_params(spec.params)
    exact_e0 = scenario.motion(params, record.model_info["inertia_ratio"]).energy
    energy = record.trajectory["energy"]
    weight_length = params.mass * params.g * params.length
    assert energy[0] / weight_length == pytest.approx(exact_e0, abs=1e-12)
    drift = abs(energy / weight_length - exact_e0).max()
    assert record.observables["energy_drift"].measured == pytest.approx(drift, rel=1e-12)


def test_bullet_multibody_joint_velocity_is_not_capped():
    # Bullet clamps multibody joint speeds at 100 rad/s by default (bullet3 #1890); the
    # adapter raises the cap. A rotation at 150 rad/s (e ≈ 1150) would turn at 100 rad/s
    # under the cap, a period error of ~50%; raised, the error is the integrator's
    # (semi-implicit Euler at h = ω dt = 0.015: ~1e-8).
    record = execute(
        make_spec(
            "pendulum",
            "bullet",
            dt=1e-4,
            duration=1.0,
            params={"theta0": 0.0, "omega0": 150.0},
        )
    )
    assert record.status == "ok", record.message
    assert record.observables["period"].rel_error < 1e-6


@pytest.mark.parametrize("coordinates", ["floating_base", "maximal"])
def test_bullet_free_bob_variants_are_what_they_say(coordinates):
    """floating_base is a multibody (its constraint state is readable); maximal is
    pybullet's rigid body (useMaximalCoordinates), whose constraint state is not."""
    options = ENGINES["bullet"].check_options({"coordinates": coordinates})
    client = p.connect(p.DIRECT)
    try:
        build_bullet(p, client, PARAMS, options)
        bob = p.getNumBodies(physicsClientId=client) - 1
        mass, _, inertia = p.getDynamicsInfo(bob, -1, physicsClientId=client)[:3]
        assert mass == 2.5
        assert inertia[0] == pytest.approx(BULLET_MAXIMAL_INERTIA_RATIO * 2.5 * 0.7**2)
        constraint = p.getConstraintUniqueId(0, physicsClientId=client)
        p.stepSimulation(physicsClientId=client)
        if coordinates == "maximal":
            with pytest.raises(p.error):
                p.getConstraintState(constraint, physicsClientId=client)
        else:
            assert len(p.getConstraintState(constraint, physicsClientId=client)) == 3  # a force
    finally:
        p.disconnect(client)
