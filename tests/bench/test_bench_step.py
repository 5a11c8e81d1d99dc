"""The harness's cost per step against a bare step loop of the same engine.

Each test times ``execute`` (build, step with per-row channel writes and divergence
checks, compare with the exact solution) and, side by side in the same test, a bare
loop that builds the same model and reads the same state every step into a list.
The bare loop's values are checked to equal the harness's, so both do the same
work; the figures are medians of interleaved repetitions and their ratio.

Run with timings:  python -m pytest tests/bench --benchmark-enable -s
Without --benchmark-enable (the default) every function runs once, as a test.
"""

import math
import statistics
import time

import numpy as np
import pytest

from mechval.engines import ENGINES
from mechval.runner import execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.pendulum import _point_inertia, build_mujoco, build_textbook

DT, DURATION = 1e-3, 5.0  # 5000 steps: large against the build, small for CI
PARAMS = {"theta0": 1.0}
REPEATS = 7


def bare_mujoco(spec):
    import mujoco

    params = SCENARIOS["pendulum"].make_params(spec.params)
    model = mujoco.MjModel.from_xml_string(build_mujoco(params, spec.options).xml)
    model.opt.timestep = spec.dt
    data = mujoco.MjData(model)
    data.qpos[0], data.qvel[0] = params.theta0, params.omega0
    mujoco.mj_forward(model, data)
    rows = []
    for _ in range(spec.n_steps + 1):
        theta, theta_dot = data.qpos[0], data.qvel[0]
        mujoco.mj_step(model, data)
        s = data.sensordata
        x, y, z = s[3], s[4], s[5]
        rows.append((theta, theta_dot, s[2], math.sqrt(x * x + y * y + z * z)))
    return np.array(rows)


def bare_pymunk(spec):
    import pymunk

    params = SCENARIOS["pendulum"].make_params(spec.params)
    l, m, g = params.length, params.mass, params.g
    space = pymunk.Space()
    space.gravity = (0.0, -g)
    bob = pymunk.Body(m, _point_inertia(params))
    bob.position = (l * math.sin(params.theta0), -l * math.cos(params.theta0))
    joint = pymunk.PinJoint(space.static_body, bob, (0, 0), (0, 0))
    space.add(bob, joint)
    rows = []
    for _ in range(spec.n_steps + 1):
        x, y = bob.position
        vx, vy = bob.velocity
        space.step(spec.dt)
        rows.append((x, y, vx, vy, joint.impulse))
    return np.array(rows)


def bare_bullet(spec):
    import pybullet as p

    params = SCENARIOS["pendulum"].make_params(spec.params)
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -params.g, physicsClientId=client)
        p.setPhysicsEngineParameter(fixedTimeStep=spec.dt, physicsClientId=client)
        body = p.createMultiBody(
            baseMass=0,
            linkMasses=[params.mass],
            linkCollisionShapeIndices=[-1],
            linkVisualShapeIndices=[-1],
            linkPositions=[[0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, -params.length]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]],
            linkParentIndices=[0],
            linkJointTypes=[p.JOINT_REVOLUTE],
            linkJointAxis=[[0, -1, 0]],
            physicsClientId=client,
        )
        p.setJointMotorControl2(body, 0, p.VELOCITY_CONTROL, force=0, physicsClientId=client)
        for link in (-1, 0):
            p.changeDynamics(
                body,
                link,
                linearDamping=0,
                angularDamping=0,
                jointDamping=0,
                physicsClientId=client,
            )
        inertia = [_point_inertia(params)] * 3
        p.changeDynamics(body, 0, localInertiaDiagonal=inertia, physicsClientId=client)
        p.enableJointForceTorqueSensor(body, 0, True, physicsClientId=client)
        p.resetJointState(body, 0, params.theta0, 0.0, physicsClientId=client)
        rows = []
        for _ in range(spec.n_steps + 1):
            theta, theta_dot, _, _ = p.getJointState(body, 0, physicsClientId=client)
            position = p.getLinkState(body, 0, computeForwardKinematics=1, physicsClientId=client)
            p.stepSimulation(physicsClientId=client)
            tension = p.getJointState(body, 0, physicsClientId=client)[2][2]
            rows.append((theta, theta_dot, tension, position[0][0]))
        return np.array(rows)
    finally:
        p.disconnect(physicsClientId=client)


def bare_textbook(spec):
    params = SCENARIOS["pendulum"].make_params(spec.params)
    ode = build_textbook(params, spec.options)
    from mechval.engines.textbook import TextbookSimulation

    simulation = TextbookSimulation(ode, spec.dt, spec.options["method"], ())
    rows = []
    for _ in range(spec.n_steps + 1):
        rows.append((simulation._q[0], simulation._v[0]))
        simulation._step()
    return np.array(rows)


BARE = {
    "mujoco": (bare_mujoco, ["theta", "theta_dot", "tension", "rod_length"]),
    # The harness's rollout path against the same bare mj_step loop: the fast path's gain.
    "mujoco-rollout": (bare_mujoco, ["theta", "theta_dot", "tension", "rod_length"]),
    "pymunk": (bare_pymunk, None),
    "bullet": (bare_bullet, ["theta", "theta_dot", "tension"]),
    "textbook": (bare_textbook, ["theta", "theta_dot"]),
}


def _interleaved_medians(first, second, spec, repeats=REPEATS) -> tuple[float, float]:
    """Median seconds of ``first(spec)`` and ``second(spec)``, timed alternately so that
    a change in the machine's load falls on both alike."""
    samples: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for function, bucket in zip((first, second), samples, strict=True):
            started = time.perf_counter()
            function(spec)
            bucket.append(time.perf_counter() - started)
    return statistics.median(samples[0]), statistics.median(samples[1])


@pytest.mark.parametrize("case", list(BARE))
def test_harness_cost_per_step(benchmark, case):
    engine, _, path = case.partition("-")
    if not ENGINES[engine].available():
        pytest.skip(f"{engine} is not installed")
    options = {"stepping": path} if path else None
    spec = make_spec("pendulum", engine, dt=DT, duration=DURATION, params=PARAMS, options=options)
    bare, channels = BARE[case]

    # Same work: the bare loop reads what the harness writes (pymunk's bare loop keeps
    # raw positions, so compare θ derived from them).
    record = execute(spec, keep_trajectory=True)
    bare_rows = bare(spec)
    if channels is None:
        theta = np.arctan2(bare_rows[:, 0], -bare_rows[:, 1])
        np.testing.assert_allclose(theta, record.trajectory["theta"], rtol=0, atol=1e-15)
    else:
        for column, name in enumerate(channels):
            np.testing.assert_array_equal(bare_rows[:, column], record.trajectory[name])

    benchmark.group = f"pendulum-{case}"
    benchmark.pedantic(execute, args=(spec,), rounds=REPEATS, iterations=1)
    harness, bare_seconds = _interleaved_medians(execute, bare, spec)
    steps = spec.n_steps + 1
    ratio = harness / bare_seconds
    benchmark.extra_info.update(
        harness_us_per_step=1e6 * harness / steps,
        bare_us_per_step=1e6 * bare_seconds / steps,
        ratio=ratio,
    )
    print(
        f"\n{case}: harness {1e6 * harness / steps:.2f} us/step, bare loop "
        f"{1e6 * bare_seconds / steps:.2f} us/step, ratio {ratio:.2f} (medians of {REPEATS})"
    )
