"""scenarios/tracks.py: the pieces as each engine builds them (read back from the engine),
MuJoCo's rest penetration and contact count, the bands' claims. The pieces' geometry and the
rigid faceted model are analytic/faceted_track.py's (tests/analytic/test_faceted_track.py)."""

import math

import mujoco
import numpy as np
import pybullet as p
import pymunk
import pytest
from numpy.testing import assert_allclose

from mechval.scenarios import tracks

G = 9.81


def _circle(p_value):
    return math.sin(p_value), 1.0 - math.cos(p_value)


def _distance_to_line(point, start, end):
    """Distance from ``point`` to the line through start and end (2-D)."""
    direction = (end - start) / np.linalg.norm(end - start)
    offset = point - start
    return abs(offset[0] * direction[1] - offset[1] * direction[0])


TRACK = tracks.lay_track(_circle, -math.pi / 2, math.pi / 2, 7, 0.03)


def _check_box(centre, z_axis):
    """A box whose top face is a piece: its top centre lies r below the chord's line and its
    top face's normal points into the valley."""
    top = centre + 0.5 * tracks.PIECE_THICKNESS * z_axis
    distances = [
        _distance_to_line(top, TRACK.vertices[i], TRACK.vertices[i + 1])
        for i in range(TRACK.pieces)
    ]
    piece = int(np.argmin(np.abs(np.array(distances) - TRACK.ball_radius)))
    assert distances[piece] == pytest.approx(TRACK.ball_radius, rel=1e-9)
    assert_allclose(z_axis, -TRACK.outward_normals[piece], atol=1e-12)


def test_mujoco_boxes_carry_the_pieces():
    xml = f"""<mujoco><worldbody>
    {tracks.mujoco_track_geoms(TRACK, (0.02, 1.0))}
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert model.ngeom == TRACK.pieces
    assert np.all(model.geom_condim == 1)
    for geom in range(model.ngeom):
        rotation = data.geom_xmat[geom].reshape(3, 3)
        z_axis = rotation[:, 2]
        assert abs(z_axis[1]) < 1e-15
        _check_box(data.geom_xpos[geom][[0, 2]], z_axis[[0, 2]])


def test_bullet_bodies_carry_the_pieces():
    client = p.connect(p.DIRECT)
    try:
        bodies = tracks.bullet_track_bodies(p, client, TRACK, friction=1.0, restitution=1.0)
        assert len(bodies) == TRACK.pieces
        for body in bodies:
            position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
            rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
            _check_box(np.array(position)[[0, 2]], rotation[[0, 2], 2])
            info = p.getDynamicsInfo(body, -1, physicsClientId=client)
            assert info[0] == 0 and info[1] == 1.0 and info[5] == 1.0  # static, μ, e
    finally:
        p.disconnect(physicsClientId=client)


def test_pymunk_segments_are_the_pieces():
    space = pymunk.Space()
    segments = tracks.pymunk_track_segments(pymunk, space, TRACK, friction=1.0, elasticity=0.0)
    assert len(space.shapes) == TRACK.pieces
    for segment, start, end in zip(segments, TRACK.starts, TRACK.ends, strict=True):
        assert tuple(segment.a) == pytest.approx(tuple(start), abs=1e-15)
        assert tuple(segment.b) == pytest.approx(tuple(end), abs=1e-15)
        assert segment.radius == 0 and segment.friction == 1.0 and segment.elasticity == 0.0


def test_boxes_reach_past_their_corners_by_the_overlap():
    # The box of piece i is its surface, extended by the overlap at both ends, and the given
    # thickness deep: read back from MuJoCo's compiled sizes.
    xml = f"""<mujoco><worldbody>
    {tracks.mujoco_track_geoms(TRACK, (0.02, 1.0), thickness=0.05, overlap=0.03)}
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    lengths = np.linalg.norm(TRACK.ends - TRACK.starts, axis=1)
    assert_allclose(model.geom_size[:, 0], 0.5 * lengths + 0.03, rtol=1e-14)
    assert_allclose(model.geom_size[:, 2], 0.025, rtol=0)


@pytest.mark.parametrize("timeconst", [0.02, 0.005])
def test_mujoco_rest_penetration_is_mujocos(timeconst):
    """MuJoCo's documented constraint model (d k r = (1 − d) g, its impedance sigmoid)
    against MuJoCo itself: a frictionless ball settled on a box, solref (timeconst, 1)."""
    xml = f"""<mujoco><option gravity="0 0 -{G}" timestep="0.001"/><worldbody>
    <geom type="box" size="1 1 0.1" pos="0 0 -0.1" condim="1" solref="{timeconst} 1"/>
    <body><joint type="slide" axis="0 0 1"/>
    <geom type="sphere" size="0.02" mass="1" condim="1" solref="{timeconst} 1"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[0] = 0.02
    mujoco.mj_step(model, data, nstep=round(20 * timeconst / 1e-3) + 2000)
    sunk = 0.02 - data.qpos[0]
    # The solver's tolerance leaves ~1e-10 m; the formula is MuJoCo's own.
    assert tracks.mujoco_rest_penetration((timeconst, 1.0), G) == pytest.approx(sunk, rel=1e-6)


def test_mujoco_counts_the_balls_contacts():
    """The contacts channel is MuJoCo's own count: the contact sensor's 'found' of each
    state equals the ncon its step solved (a plain mj_step loop beside the harness run)."""
    from mechval.runner import execute, make_spec
    from mechval.scenarios import get_scenario

    scenario = get_scenario("circle_track")
    params = {"theta0": 0.75, "pieces": 101}
    record = execute(
        make_spec("circle_track", "mujoco", dt=1e-3, duration=0.5, params=params),
        keep_trajectory=True,
    )
    model_spec = tracks.build_mujoco_ball(
        scenario.release(scenario.make_params(params)),
        {"contact_timeconst": 0.02, "contact_stiffness": None},
    )
    model = mujoco.MjModel.from_xml_string(model_spec.xml)
    model.opt.timestep = 1e-3
    data = mujoco.MjData(model)
    model_spec.initialise(model, data)
    counts = []
    for _ in range(500):
        mujoco.mj_step(model, data)
        counts.append(data.ncon)
    channel = record.trajectory["contacts"]
    assert_allclose(channel[:500], counts, rtol=0, atol=0)
    assert max(counts) >= 2  # the double contact near the junctions


@pytest.mark.parametrize("name", ["cycloid", "circle_track"])
def test_every_band_cites_a_claim_of_its_scenario(name):
    from mechval.scenarios import get_scenario

    scenario = get_scenario(name)
    claims = {claim.name for claim in scenario.all_claims()}
    cited = {band.claim for band in scenario.bands if band.claim}
    assert cited and cited <= claims, cited - claims
