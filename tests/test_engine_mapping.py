"""The mapping from physical parameters to each engine's, read back from the engine."""

import math

import mujoco
import numpy as np
import pybullet as p
import pymunk
import pytest

from mechval.analytic import contact as C
from mechval.engines import ENGINES, contact
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS, bounce, loop
from mechval.scenarios.pendulum import build_bullet, build_mujoco

PARAMS = SCENARIOS["pendulum"].make_params({"length": 0.7, "mass": 2.5, "g": 9.7})
P2P_INERTIA_RATIO = PARAMS.p2p_inertia_ratio
"""The free bob's inertia over m l², a parameter (the nuisance p2p_inertia_ratio)."""


@pytest.mark.parametrize("integrator", ["Euler", "RK4", "implicit", "implicitfast"])
def test_mujoco_model_carries_the_parameters(integrator):
    options = {"integrator": integrator, "cone": "elliptic", "impratio": 3, "noslip_iterations": 7}
    simulation = SCENARIOS["pendulum"].open(
        ENGINES["mujoco"], PARAMS, 0.004, ENGINES["mujoco"].check_options(options)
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
    [("reduced", None), ("maximal", P2P_INERTIA_RATIO)],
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
        assert inertia[0] == pytest.approx(P2P_INERTIA_RATIO * 2.5 * 0.7**2)
        constraint = p.getConstraintUniqueId(0, physicsClientId=client)
        p.stepSimulation(physicsClientId=client)
        if coordinates == "maximal":
            with pytest.raises(p.error):
                p.getConstraintState(constraint, physicsClientId=client)
        else:
            assert len(p.getConstraintState(constraint, physicsClientId=client)) == 3  # a force
    finally:
        p.disconnect(client)


# --- incline and slide: tilted gravity, friction by each engine's rule, resting solref ---


def _friction_scene(scenario: str, engine: str, options=None):
    params = {"incline": {"angle": 0.45, "friction": 0.35}, "slide": {"friction": 0.35}}
    chosen = SCENARIOS[scenario]
    return chosen, chosen.make_params(params[scenario]), ENGINES[engine].check_options(options)


@pytest.mark.parametrize("scenario", ["incline", "slide"])
@pytest.mark.parametrize(
    ("options", "solref"),
    [({}, (0.02, 1.0)), ({"contact_stiffness": 1e4}, (-1e4, -200.0))],
    ids=["timeconst", "stiffness"],
)
def test_mujoco_block_carries_gravity_friction_and_solref(scenario, options, solref):
    from mechval.engines.contact import incline_gravity

    chosen, params, resolved = _friction_scene(scenario, "mujoco", options)
    with chosen.open(ENGINES["mujoco"], params, 1e-3, resolved) as simulation:
        model = simulation.model
        angle = getattr(params, "angle", 0.0)
        assert tuple(model.opt.gravity) == incline_gravity(angle, 9.81)
        # MuJoCo takes the max of the two geoms' sliding friction: both carry μ.
        assert list(model.geom_friction[:, 0]) == [0.35, 0.35]
        assert [tuple(row) for row in model.geom_solref] == [solref, solref]
        assert model.body_mass[1] == 1.0


@pytest.mark.parametrize("scenario", ["incline", "slide"])
@pytest.mark.parametrize("coordinates", ["reduced", "floating_base", "maximal"])
def test_bullet_block_carries_gravity_and_friction(scenario, coordinates):
    from mechval.engines.contact import incline_gravity
    from mechval.scenarios import incline, slide

    chosen, params, options = _friction_scene(scenario, "bullet", {"coordinates": coordinates})
    builder = {"incline": incline.build_bullet, "slide": slide.build_bullet}[scenario]
    client = p.connect(p.DIRECT)
    try:
        builder(p, client, params, options)
        engine = p.getPhysicsEngineParameters(physicsClientId=client)
        gravity = tuple(engine[f"gravityAcceleration{axis}"] for axis in "XYZ")
        assert gravity == pytest.approx(incline_gravity(getattr(params, "angle", 0.0), 9.81))
        ground, block = (p.getBodyUniqueId(i, physicsClientId=client) for i in range(2))
        link = 2 if coordinates == "reduced" else -1
        # Bullet multiplies the two bodies' lateral friction: the plane carries 1.
        assert p.getDynamicsInfo(block, link, physicsClientId=client)[1] == pytest.approx(0.35)
        assert p.getDynamicsInfo(ground, -1, physicsClientId=client)[1] == 1.0
        assert p.getDynamicsInfo(block, link, physicsClientId=client)[0] == 1.0
    finally:
        p.disconnect(physicsClientId=client)


@pytest.mark.parametrize("scenario", ["incline", "slide"])
def test_pymunk_block_carries_gravity_and_friction(scenario):
    from mechval.engines.contact import incline_gravity

    chosen, params, options = _friction_scene(scenario, "pymunk")
    simulation = chosen.open(ENGINES["pymunk"], params, 1e-3, options)
    gx, _, gz = incline_gravity(getattr(params, "angle", 0.0), 9.81)
    assert tuple(simulation.space.gravity) == (gx, gz)
    # pymunk multiplies the two shapes' friction: the ground segment carries 1.
    assert sorted(shape.friction for shape in simulation.space.shapes) == [0.35, 1.0]


# --- bounce: restitution e → each engine's contact --------------------------------------

BOUNCE_ZETA_08 = 0.07435509709764059
"""ζ of the force-clipped spring-damper that rebounds at e = 0.8: mpmath.findroot of
−2ζ arccos ζ/√(1−ζ²) = ln 0.8 at 40 digits, 0.0743550970976405947..., rounded (§3's
unclipped law would give 0.0709, which MuJoCo's clipped contact rebounds at 0.808)."""

DEFAULT_K = 1 / 0.02**2
"""The stiffness of every e at the default contact_timeconst 0.02 s: 2500 /s²."""


@pytest.mark.parametrize(
    ("restitution", "options", "solref"),
    [
        (0.8, {}, (-DEFAULT_K, -2 * BOUNCE_ZETA_08 * 50.0)),
        (0.8, {"contact_timeconst": 0.005}, (-4e4, -2 * BOUNCE_ZETA_08 * 200.0)),
        # e = 1: the same stiffness, no damping (the positive form's dampratio 0 would be
        # MuJoCo's mixed format): continuous with e just below 1.
        (1.0, {}, (-DEFAULT_K, 0.0)),
        # e = 0: MuJoCo's critically damped default, as the scenarios that must not bounce
        # use it.
        (0.0, {}, (0.02, 1.0)),
        (0.8, {"contact_stiffness": 1e5}, (-1e5, -2 * BOUNCE_ZETA_08 * math.sqrt(1e5))),
        (1.0, {"contact_stiffness": 1e5}, (-1e5, 0.0)),
    ],
    ids=["default", "stiffer", "elastic", "plastic", "stiffness", "elastic-stiffness"],
)
def test_mujoco_bounce_solref_from_restitution(restitution, options, solref):
    params = SCENARIOS["bounce"].make_params({"restitution": restitution})
    simulation = SCENARIOS["bounce"].open(
        ENGINES["mujoco"], params, 2.5e-4, ENGINES["mujoco"].check_options(options)
    )
    model, data = simulation.model, simulation.data
    for geom in ("plane", "ball"):  # both carry it: MuJoCo's solmix average is this one
        geom_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        assert geom_id >= 0, geom  # -1 would index the last geom
        # ζ from Brent's method at rtol 4ε: a few ulps.
        assert tuple(model.geom_solref[geom_id]) == pytest.approx(solref, rel=1e-14, abs=0)
        assert model.geom_condim[geom_id] == 1  # frictionless
    # Push the ball 2 mm into the plane (past solimp's 1 mm ramp, so d = d_max) and read
    # the spring-damper MuJoCo builds: its reference acceleration −b v − k d x, where
    # efc_KBIP holds k and b and the impedance d; d k · d and d b are the contact's own
    # stiffness and damping.
    data.qpos[1] = params.radius - 2e-3
    mujoco.mj_forward(model, data)
    k, b, d, _ = data.efc_KBIP[0]
    stiffness, damping = k * d * d, b * d
    assert (stiffness, damping) == pytest.approx(
        contact.mujoco_stiffness_damping(solref), rel=1e-12, abs=1e-12
    )
    if solref[0] > 0:  # ω = 1/(timeconst ζ), damping ratio ζ
        timeconst, zeta = solref
        assert math.sqrt(stiffness) == pytest.approx(1 / (timeconst * zeta), rel=1e-12)
        assert damping / (2 * math.sqrt(stiffness)) == pytest.approx(zeta, rel=1e-12)
    else:
        assert stiffness == pytest.approx(-solref[0], rel=1e-12)
        assert damping == pytest.approx(-solref[1], rel=1e-12, abs=0)


def test_mujoco_restitution_mapping_is_continuous_at_one():
    # The stiffness is the same for every e, and the damping falls to 0 as e → 1 (before:
    # the positive form's 1/(timeconst ζ)² stiffness ran off to infinity, then dropped 200
    # times at e = 1 exactly).
    near, at = (contact.mujoco_restitution_solref(e, timeconst=0.02) for e in (1 - 1e-9, 1.0))
    assert near[0] == at[0] == -DEFAULT_K
    assert abs(near[1]) < 1e-6 and at[1] == 0.0


def test_mujoco_restitution_damping_gives_the_clipped_law_e():
    # The damping ratio b/(2√k) of the solref is the clipped law's inverse at e.
    for restitution in (0.3, 0.5, 0.8, 0.95):
        k, b = contact.mujoco_stiffness_damping(
            contact.mujoco_restitution_solref(restitution, timeconst=0.02)
        )
        zeta = b / (2 * math.sqrt(k))
        assert C.clipped_restitution(zeta) == pytest.approx(restitution, rel=1e-13)


@pytest.mark.parametrize("depth", [0.0, 1e-4, 4e-4, 5e-4, 7e-4, 9.9e-4, 2e-3])
def test_mujoco_impedance_is_the_built_contacts(depth):
    # solimp's sigmoid (engines/contact.py) against the impedance MuJoCo builds (efc_KBIP's
    # third column) at penetrations across its 1 mm ramp and past it.
    xml = """
<mujoco><worldbody>
  <geom type="plane" size="1 1 1"/>
  <body><joint type="slide" axis="0 0 1"/><geom type="sphere" size="0.1" mass="1"/></body>
</worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[0] = 0.1 - depth - 1e-12  # just inside, so that a contact exists at depth 0
    mujoco.mj_forward(model, data)
    assert data.ncon == 1
    assert data.efc_KBIP[0][2] == pytest.approx(
        contact.mujoco_impedance(depth + 1e-12, contact.DEFAULT_SOLIMP), rel=1e-9
    )


@pytest.mark.parametrize("coordinates", ["reduced", "floating_base", "maximal"])
def test_bullet_bounce_restitution_and_friction_by_product(coordinates):
    client = p.connect(p.DIRECT)
    try:
        params = SCENARIOS["bounce"].make_params({"restitution": 0.7, "mass": 2.0})
        options = ENGINES["bullet"].check_options(
            {"coordinates": coordinates, "contact_processing_threshold": 0.0}
        )
        bounce.build_bullet(p, client, params, options)
        plane, ball = (p.getBodyUniqueId(i, physicsClientId=client) for i in range(2))
        link = 1 if coordinates == "reduced" else -1
        mass, friction, _, _, _, restitution, *_ = p.getDynamicsInfo(
            ball, link, physicsClientId=client
        )
        if coordinates == "maximal":
            # pybullet 3.2.7's getDynamicsInfo reports 0 for a rigid body's restitution even
            # after changeDynamics set it; that it is in effect is measured instead
            # (tests/scenarios/test_bounce.py: e = 0.8 gives 0.8007 in this body).
            assert (mass, friction, restitution) == (2.0, 0.0, 0.0)
        else:
            assert (mass, friction, restitution) == (2.0, 0.0, pytest.approx(0.7, rel=1e-15))
        _, friction, _, _, _, restitution, *_ = p.getDynamicsInfo(plane, -1, physicsClientId=client)
        assert (friction, restitution) == (1.0, 1.0)  # products: 0 and 0.7
    finally:
        p.disconnect(client)


def test_pymunk_bounce_elasticity_and_friction_by_product():
    space = pymunk.Space()
    params = SCENARIOS["bounce"].make_params({"restitution": 0.7})
    bounce.build_pymunk(pymunk, space, params, ENGINES["pymunk"].check_options({}))
    circle = next(s for s in space.shapes if isinstance(s, pymunk.Circle))
    segment = next(s for s in space.shapes if isinstance(s, pymunk.Segment))
    assert circle.elasticity * segment.elasticity == 0.7
    assert circle.friction * segment.friction == 0.0
    assert circle.body.moment == math.inf  # a sliding point: no spin


# --- loop: μ by each engine's rule, restitution 0, read back from the built engines ------

LOOP_PARAMS = {"friction": 0.3, "pieces": 8}


@pytest.mark.parametrize(
    ("options", "solref"),
    [({}, (0.02, 1.0)), ({"contact_stiffness": 4e4}, (-4e4, -400.0))],
    ids=["timeconst", "stiffness"],
)
def test_mujoco_loop_friction_max_and_critical_damping(options, solref):
    params = SCENARIOS["loop"].make_params(LOOP_PARAMS)
    simulation = SCENARIOS["loop"].open(
        ENGINES["mujoco"], params, 1e-3, ENGINES["mujoco"].check_options(options)
    )
    model = simulation.model
    assert model.ngeom == 8 + 1
    # Every geom, pieces and body, carries μ: MuJoCo's max of the two is μ.
    assert model.geom_friction[:, 0].tolist() == [0.3] * 9
    assert model.geom_condim.tolist() == [3] * 9
    # Restitution 0: critically damped (dampratio 1, or b = 2√k in the negative form).
    for geom_solref in model.geom_solref:
        assert tuple(geom_solref) == pytest.approx(solref, rel=1e-15)
    # Slide joints x and z only: the body cannot turn.
    assert model.jnt_type.tolist() == [mujoco.mjtJoint.mjJNT_SLIDE] * 2
    assert model.body_mass[1] == 1.0


def test_mujoco_loop_without_friction_is_frictionless_contact():
    params = SCENARIOS["loop"].make_params({**LOOP_PARAMS, "friction": 0.0})
    simulation = SCENARIOS["loop"].open(
        ENGINES["mujoco"], params, 1e-3, ENGINES["mujoco"].check_options({})
    )
    assert simulation.model.geom_condim.tolist() == [1] * 9


def test_bullet_loop_friction_and_restitution_by_product():
    client = p.connect(p.DIRECT)
    try:
        params = SCENARIOS["loop"].make_params({**LOOP_PARAMS, "pieces": 40})
        options = ENGINES["bullet"].check_options({"contact_processing_threshold": 0.0})
        loop.build_bullet(p, client, params, options)
        bodies = [
            p.getBodyUniqueId(i, physicsClientId=client)
            for i in range(p.getNumBodies(physicsClientId=client))
        ]
        *pieces, slider = bodies
        # 40 capsules in compound static bodies of at most 16 (createCollisionShapeArray
        # keeps no more): all of them are there, where the track lays them.
        children = [p.getCollisionShapeData(b, -1, physicsClientId=client) for b in pieces]
        assert [len(shapes) for shapes in children] == [16, 16, 8]
        shapes = [shape for group in children for shape in group]
        for shape, piece in zip(shapes, loop.track(params), strict=True):
            assert shape[2] == p.GEOM_CAPSULE
            assert shape[3][:2] == pytest.approx((2 * piece.half_length, piece.radius), rel=1e-12)
            assert (shape[5][0], shape[5][2]) == pytest.approx(piece.centre, abs=1e-12)
        for piece in pieces:
            _, friction, _, _, _, restitution, *_ = p.getDynamicsInfo(
                piece, -1, physicsClientId=client
            )
            assert (friction, restitution) == (1.0, 1.0)  # neutral in both products
        mass, friction, _, _, _, restitution, *_ = p.getDynamicsInfo(
            slider, 1, physicsClientId=client
        )
        assert (mass, friction, restitution) == (1.0, pytest.approx(0.3, rel=1e-15), 0.0)
        assert p.getDynamicsInfo(slider, 0, physicsClientId=client)[0] == 0.0  # massless x link
        kinds = [p.getJointInfo(slider, j, physicsClientId=client)[2] for j in range(2)]
        assert kinds == [p.JOINT_PRISMATIC, p.JOINT_PRISMATIC]
    finally:
        p.disconnect(client)


def test_pymunk_loop_friction_and_elasticity_by_product():
    space = pymunk.Space()
    params = SCENARIOS["loop"].make_params(LOOP_PARAMS)
    loop.build_pymunk(pymunk, space, params, ENGINES["pymunk"].check_options({}))
    circle = next(s for s in space.shapes if isinstance(s, pymunk.Circle))
    segments = [s for s in space.shapes if isinstance(s, pymunk.Segment)]
    assert len(segments) == 8
    for segment in segments:
        assert circle.friction * segment.friction == 0.3
        assert circle.elasticity * segment.elasticity == 0.0
    assert circle.body.moment == math.inf  # a sliding point: no spin


@pytest.mark.parametrize(
    ("options", "solref"),
    [({}, (0.02, 1.0)), ({"contact_stiffness": 1e4}, (-1e4, -200.0))],
    ids=["timeconst", "stiffness"],
)
def test_track_contacts_do_not_bounce_in_mujoco(options, solref):
    # Restitution 0 on a segmented track: critically damped solref on every geom, condim 1.
    scenario = SCENARIOS["cycloid"]
    params = scenario.make_params({"pieces": 5})
    simulation = scenario.open(
        ENGINES["mujoco"], params, 1e-3, ENGINES["mujoco"].check_options(options)
    )
    model = simulation.model
    assert model.ngeom == 6  # five pieces and the ball
    assert (model.geom_solref == solref).all()
    assert (model.geom_condim == 1).all()


@pytest.mark.parametrize("coordinates", ["reduced", "floating_base", "maximal"])
def test_track_contacts_are_frictionless_and_inelastic_in_bullet(coordinates):
    from mechval.scenarios.tracks import build_bullet_ball

    scenario = SCENARIOS["cycloid"]
    client = p.connect(p.DIRECT)
    try:
        options = ENGINES["bullet"].check_options({"coordinates": coordinates})
        build_bullet_ball(p, client, scenario.release(scenario.make_params()), options)
        ball = p.getBodyUniqueId(p.getNumBodies(physicsClientId=client) - 1, physicsClientId=client)
        link = 1 if coordinates == "reduced" else -1
        ball_info = p.getDynamicsInfo(ball, link, physicsClientId=client)
        piece_info = p.getDynamicsInfo(0, -1, physicsClientId=client)
        assert ball_info[0] == 1.0  # the ball's mass
        assert ball_info[1] * piece_info[1] == 0.0  # lateral friction, by product
        assert ball_info[5] * piece_info[5] == 0.0  # restitution, by product
    finally:
        p.disconnect(physicsClientId=client)


def test_track_contacts_are_frictionless_and_inelastic_in_pymunk():
    import pymunk

    from mechval.scenarios.tracks import build_pymunk_ball

    scenario = SCENARIOS["circle_track"]
    space = pymunk.Space()
    build_pymunk_ball(pymunk, space, scenario.release(scenario.make_params()), {})
    ball = next(s for s in space.shapes if isinstance(s, pymunk.Circle))
    piece = next(s for s in space.shapes if isinstance(s, pymunk.Segment))
    assert ball.friction * piece.friction == 0.0 and ball.elasticity * piece.elasticity == 0.0
    assert ball.body.moment == math.inf  # it slides, never turns


# --- the oscillator's spring and damper ---------------------------------------------------


def test_oscillator_spring_and_damper_read_back_from_mujoco():
    scenario = SCENARIOS["oscillator"]
    params = scenario.make_params({"stiffness": 30.0, "damping": 0.7})
    simulation = scenario.open(ENGINES["mujoco"], params, 1e-3, ENGINES["mujoco"].check_options({}))
    model = simulation.model
    assert model.jnt_stiffness[0] == 30.0 and model.dof_damping[0] == 0.7
    assert model.qpos_spring[0] == 0.0  # springref: the equilibrium at x = 0
    assert model.nu == 1 and model.actuator_gear[0, 0] == 1.0  # the drive's motor


@pytest.mark.parametrize("coordinates", ["reduced", "maximal"])
def test_oscillator_force_in_bullet_is_the_spring_and_damper(coordinates):
    # One step from (x0, v0) undriven: m Δv/dt is the force applied, −k x0 − c v0.
    from mechval.engines.contact import bullet_spring_damper_force

    scenario = SCENARIOS["oscillator"]
    params = scenario.make_params({"x0": 0.2, "v0": -0.5, "stiffness": 30.0, "damping": 0.7})
    options = ENGINES["bullet"].check_options({"coordinates": coordinates})
    with scenario.open(ENGINES["bullet"], params, 1e-3, options) as simulation:
        rows = np.zeros((2, 2))
        simulation.advance_block(rows)
    force = params.mass * (rows[1][1] - rows[0][1]) / 1e-3
    assert force == pytest.approx(bullet_spring_damper_force(30.0, 0.7, 0.2, -0.5), rel=1e-9)


def test_oscillator_spring_reads_back_from_pymunk():
    import pymunk

    from mechval.scenarios.oscillator import build_pymunk

    scenario = SCENARIOS["oscillator"]
    space = pymunk.Space()
    build_pymunk(pymunk, space, scenario.make_params({"stiffness": 30.0, "damping": 0.7}), {})
    (spring,) = space.constraints
    assert (spring.stiffness, spring.damping, spring.rest_length) == (30.0, 0.7, 0.0)
    assert spring.a is space.static_body and tuple(spring.anchor_a) == (0.0, 0.0)
    assert spring.b.moment == math.inf  # the body slides, never turns


@pytest.mark.parametrize(
    ("restitution", "stiffness"), [(0.8, None), (0.0, None), (0.8, 1e5), (1.0, None)]
)
def test_mujoco_contact_frequency_is_the_built_contacts(restitution, stiffness):
    # The frequency the bounce's step check uses, against MuJoCo's own contact built at a
    # constant impedance d (solimp 0.95 0.95): efc_KBIP's K and d, whose acceleration
    # d·(−B v − K d x) has the stiffness d² K, so the frequency √(d² K), whatever d.
    solref = contact.mujoco_restitution_solref(restitution, timeconst=0.02, stiffness=stiffness)
    xml = f"""
<mujoco><worldbody>
  <geom type="plane" size="1 1 1" solref="{solref[0]!r} {solref[1]!r}" solimp="0.95 0.95 0.001"/>
  <body pos="0 0 0.099"><joint type="slide" axis="0 0 1"/>
    <geom type="sphere" size="0.1" mass="1" solref="{solref[0]!r} {solref[1]!r}"
          solimp="0.95 0.95 0.001"/></body>
</worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    k_built, _, impedance, _ = data.efc_KBIP[0]
    assert impedance == pytest.approx(0.95, rel=1e-12)
    assert math.sqrt(impedance**2 * k_built) == pytest.approx(
        contact.mujoco_contact_frequency(solref), rel=1e-9
    )


def test_stacked_copies_engine_rows_exactly():
    from mechval.engines.base import stacked

    rows = [pymunk.Vec2d(0.1, -2.5), (3.0, 1e-300), pymunk.Vec2d(math.pi, 7.0)]
    np.testing.assert_array_equal(stacked(rows, 2), np.array([tuple(r) for r in rows]))
    assert stacked([], 3).shape == (0, 3)
