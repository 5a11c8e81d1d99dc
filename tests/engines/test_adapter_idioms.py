"""The idioms the adapters give scenarios: Bullet's link_chain and free_body build what the
hand-written createMultiBody calls built, MuJoCo's NamedRollout reads the columns a reader
indexed by hand, and Builders is a mapping of the engines that have one."""

from __future__ import annotations

import numpy as np
import pytest

from mechval.engines.bullet_engine import Link, free_body, link_chain
from mechval.engines.mujoco_engine import NamedRollout
from mechval.scenarios.base import Builders

pybullet = pytest.importorskip("pybullet")
mujoco = pytest.importorskip("mujoco")


@pytest.fixture
def client():
    connection = pybullet.connect(pybullet.DIRECT)
    yield connection
    pybullet.disconnect(physicsClientId=connection)


def _hand_built_pendulum(p, client, inertia):
    """The pendulum's chain as scenarios wrote it before link_chain (one revolute link)."""
    from mechval.engines.bullet_engine import free_multibody, set_inertia

    body = p.createMultiBody(
        baseMass=0,
        basePosition=[0, 0, 0],
        linkMasses=[1.0],
        linkCollisionShapeIndices=[-1],
        linkVisualShapeIndices=[-1],
        linkPositions=[[0, 0, 0]],
        linkOrientations=[[0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, -1.0]],
        linkInertialFrameOrientations=[[0, 0, 0, 1]],
        linkParentIndices=[0],
        linkJointTypes=[p.JOINT_REVOLUTE],
        linkJointAxis=[[0, -1, 0]],
        physicsClientId=client,
    )
    free_multibody(p, client, body)
    set_inertia(p, client, body, 0, 1.0, [inertia] * 3)
    return body


def _swing(p, client, body, steps=200):
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    p.setPhysicsEngineParameter(fixedTimeStep=1e-3, physicsClientId=client)
    p.resetJointState(body, 0, 1.0, 0.0, physicsClientId=client)
    for _ in range(steps):
        p.stepSimulation(physicsClientId=client)
    return p.getJointState(body, 0, physicsClientId=client)[:2]


def test_link_chain_swings_bit_for_bit_as_the_hand_built_chain():
    runs = []
    for build in ("hand", "chain"):
        connection = pybullet.connect(pybullet.DIRECT)
        try:
            if build == "hand":
                body = _hand_built_pendulum(pybullet, connection, 1e-3)
            else:
                link = Link(
                    "revolute", (0, -1, 0), mass=1.0, inertia=(1e-3,) * 3, centre=(0, 0, -1)
                )
                body = link_chain(pybullet, connection, (link,))
            runs.append(_swing(pybullet, connection, body))
        finally:
            pybullet.disconnect(physicsClientId=connection)
    assert runs[0] == runs[1]
    assert runs[0][0] != 1.0  # it moved


def test_link_chain_frees_what_bullet_adds(client):
    links = (
        Link("prismatic", (1, 0, 0)),
        Link("prismatic", (0, 0, 1), mass=2.0, inertia=(0.1, 0.2, 0.3)),
    )
    body = link_chain(pybullet, client, links, base_position=(0, 0, 1), torque_sensors=(1,))
    assert pybullet.getNumJoints(body, physicsClientId=client) == 2
    info = pybullet.getDynamicsInfo(body, 1, physicsClientId=client)
    assert info[0] == 2.0 and info[2] == (0.1, 0.2, 0.3)
    # Bullet's velocity motors would hold the joints still: freed, the z slide falls freely.
    pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
    pybullet.setPhysicsEngineParameter(fixedTimeStep=1e-3, physicsClientId=client)
    for _ in range(100):
        pybullet.stepSimulation(physicsClientId=client)
    drop = pybullet.getJointState(body, 1, physicsClientId=client)[0]
    assert drop == pytest.approx(-0.5 * 9.81 * 0.1**2, rel=0.02)  # semi-implicit Euler's 1 %


def test_free_body_keeps_its_mass_and_inertia_in_both_coordinates(client):
    for maximal in (False, True):
        body = free_body(
            pybullet, client, mass=0.5, position=(0, 0, 2), maximal=maximal, inertia=(1, 2, 3)
        )
        info = pybullet.getDynamicsInfo(body, -1, physicsClientId=client)
        assert info[0] == 0.5 and info[2] == (1.0, 2.0, 3.0)


MJCF = """
<mujoco>
  <worldbody>
    <body>
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom size="0.1" mass="1"/>
      <body>
        <joint name="ball" type="ball"/>
        <geom size="0.1" mass="1"/>
        <site name="tip" pos="0 0 -1"/>
      </body>
    </body>
  </worldbody>
  <sensor>
    <jointpos name="slide_position" joint="slide"/>
    <framepos name="tip_position" objtype="site" objname="tip"/>
  </sensor>
</mujoco>
"""


def test_named_rollout_reads_the_columns_of_each_joint_and_sensor():
    model = mujoco.MjModel.from_xml_string(MJCF)
    state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.arange(3 * state_size, dtype=float).reshape(3, state_size)
    sensors = np.arange(3 * model.nsensordata, dtype=float).reshape(3, -1)
    view = NamedRollout(model, states, sensors)
    # [time, qpos (slide 1, ball 4), qvel (slide 1, ball 3), ...]
    assert np.array_equal(view.qpos["slide"], states[:, 1])
    assert np.array_equal(view.qpos["ball"], states[:, 2:6])
    assert np.array_equal(view.qvel["slide"], states[:, 6])
    assert np.array_equal(view.qvel["ball"], states[:, 7:10])
    assert np.array_equal(view.sensor["slide_position"], sensors[:, 0])
    assert np.array_equal(view.sensor["tip_position"], sensors[:, 1:4])
    with pytest.raises(KeyError, match="nosuch"):
        view.qpos["nosuch"]


def test_builders_is_a_mapping_of_the_engines_that_have_one():
    def mujoco_builder(params, options):
        raise NotImplementedError

    builders = Builders(mujoco=mujoco_builder, others={"leapfrog": len})
    assert list(builders) == ["mujoco", "leapfrog"]
    assert builders["mujoco"] is mujoco_builder and "bullet" not in builders
    assert len(builders) == 2
    with pytest.raises(KeyError):
        builders["bullet"]
