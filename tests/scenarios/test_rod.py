"""scenarios/rod.py: the rod-and-bob pieces the pendulum and the spherical pendulum share."""

import pytest

from mechval.scenarios import rod
from mechval.scenarios.pendulum import PendulumParams
from mechval.scenarios.spherical import SphericalParams


@pytest.mark.parametrize("params_type", [PendulumParams, SphericalParams])
@pytest.mark.parametrize("name", ["length", "mass", "g", "bob_inertia_ratio"])
def test_the_rods_parameters_must_be_positive(params_type, name):
    with pytest.raises(ValueError, match=f"parameter {name} must be > 0"):
        params_type(**{name: 0.0})


def test_the_rods_parameters_come_first():
    for params_type in (PendulumParams, SphericalParams):
        assert params_type.field_names()[:3] == ("length", "mass", "g")
        assert "bob_inertia_ratio" in params_type.field_names()


def test_the_bob_inertia_is_raised_to_mujocos_floor():
    params = PendulumParams(bob_inertia_ratio=rod.POINT_INERTIA_RATIO)
    assert rod.bob_inertia(params) > rod.POINT_INERTIA_RATIO  # the floor, 2e-15 at m = l = 1
    large = PendulumParams(bob_inertia_ratio=1e-2, length=2.0, mass=3.0)
    assert rod.bob_inertia(large) == pytest.approx(1e-2 * 3.0 * 4.0)
    assert rod.inertia_info(large, 0.12) == {"inertia_ratio": pytest.approx(1e-2)}


def test_the_mujoco_rod_puts_its_bob_at_the_rods_end():
    mujoco = pytest.importorskip("mujoco")
    params = PendulumParams(length=0.7, mass=2.0, g=9.0)
    sensors = '    <framepos name="bob_position" objtype="site" objname="bob"/>'
    built = rod.mujoco_rod("rod", '<joint name="ball" type="ball"/>', sensors, params, None, None)
    model = mujoco.MjModel.from_xml_string(built.xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert list(data.sensordata) == pytest.approx([0.0, 0.0, -0.7])
    assert model.body_mass[1] == 2.0 and list(model.opt.gravity) == [0.0, 0.0, -9.0]
    assert built.model_info["inertia_ratio"] == pytest.approx(
        rod.bob_inertia(params) / (2.0 * 0.7**2)
    )


def test_the_bullet_rod_is_one_sensed_link_with_the_bobs_mass_and_inertia():
    pybullet = pytest.importorskip("pybullet")
    client = pybullet.connect(pybullet.DIRECT)
    try:
        params = SphericalParams(length=0.5, mass=1.5)
        body = rod.bullet_rod(pybullet, client, params, "spherical", (0.0, 0.0, 1.0), 1e-3)
        assert pybullet.getNumJoints(body, physicsClientId=client) == 1
        joint = pybullet.getJointInfo(body, 0, physicsClientId=client)
        assert joint[2] == pybullet.JOINT_SPHERICAL
        info = pybullet.getDynamicsInfo(body, 0, physicsClientId=client)
        assert info[0] == 1.5 and list(info[2]) == pytest.approx([1e-3] * 3)
        assert list(info[3]) == pytest.approx([0.0, 0.0, -0.5])  # the bob's centre
    finally:
        pybullet.disconnect(client)


def test_the_joint_tension_is_the_reactions_z():
    samples = [(0.0, 0.0, (1.0, 2.0, 3.0, 0.0, 0.0, 0.0)), (0.0, 0.0, (0.0, 0.0, -4.0))]
    assert rod.joint_tension(samples) == [3.0, -4.0]


def test_dt_order_varies_dt_from_the_setup():
    setup = rod.Setup("textbook", 4e-3, 5.0, {}, {})
    claim = rod.dt_order("name", "text", setup, (4e-3, 2e-3), "period", 2)
    assert claim.vary.what == "dt" and tuple(claim.vary.values) == (4e-3, 2e-3)
    assert claim.observable == "period" and claim.expect == rod.Slope(2, 0.3)
