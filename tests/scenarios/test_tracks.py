"""scenarios/tracks.py: the pieces' geometry, the rigid faceted model solved exactly, and
the pieces as each engine builds them (read back from the engine)."""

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


@pytest.mark.parametrize("pieces", [3, 8, 101])
def test_pieces_lie_one_ball_radius_below_the_chords(pieces):
    track = tracks.lay_track(_circle, -math.pi / 2, math.pi / 2, pieces, 0.05)
    # The centre's path is the inscribed polygon: vertices on the curve.
    assert_allclose(np.hypot(track.vertices[:, 0], track.vertices[:, 1] - 1), 1, rtol=0, atol=1e-15)
    # A closed polyline: each piece ends where the next begins.
    assert_allclose(track.ends[:-1], track.starts[1:], rtol=0, atol=0)
    for i in range(pieces):
        for vertex in track.vertices[i : i + 2]:  # both ends of chord i are r from piece i
            distance = _distance_to_line(vertex, track.starts[i], track.ends[i])
            assert distance == pytest.approx(0.05, rel=1e-12)
        # ... on the outer side, below the valley.
        middle = 0.5 * (track.starts[i] + track.ends[i])
        chord_middle = 0.5 * (track.vertices[i] + track.vertices[i + 1])
        assert np.dot(middle - chord_middle, track.outward_normals[i]) > 0
    # Equally spaced in θ on a circle: every junction turns by π/N.
    assert_allclose(track.corner_angles, math.pi / pieces, rtol=1e-12)


def test_centre_height_is_the_chords():
    track = tracks.lay_track(_circle, -math.pi / 2, math.pi / 2, 3, 0.0)
    x, z = track.vertices[1]
    assert track.centre_height(x) == pytest.approx(z, rel=1e-15)
    assert track.centre_height(0.0) == pytest.approx(track.vertices[1, 1], rel=1e-15)
    with pytest.raises(ValueError, match="outside the track"):
        track.centre_height(2.0)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((_circle, 1.0, -1.0, 10, 0.01), "p_start"),
        ((_circle, -1.0, 1.0, 0, 0.01), "pieces"),
        ((_circle, -1.0, 1.0, 10, -0.01), "ball_radius"),
        ((lambda q: (q, -(q * q)), -1.0, 1.0, 10, 0.01), "concave up"),
        ((lambda q: (-q, q * q), -1.0, 1.0, 10, 0.01), r"towards \+x"),
    ],
    ids=["range", "pieces", "radius", "hill", "backwards"],
)
def test_bad_track_is_refused(args, match):
    with pytest.raises(ValueError, match=match):
        tracks.lay_track(*args)


def test_faceted_motion_on_a_v():
    """Two chords of slope 22.5° (a circle's arc |θ| <= π/4 in 2 pieces), corner δ = 45°:
    released at rest at x0 = −0.5, at height h = 0.5 tan 22.5°, the ball slides down in
    t1 = √(2d/a), d = 0.5/cos 22.5°, a = g sin 22.5°; the corner keeps v cos 45°, so it
    rises to h cos²45° = h/2 in t2 = v cos 45°/a, and each pass halves the energy again.
    """
    track = tracks.lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    slope = math.pi / 8
    h = 0.5 * math.tan(slope)
    a = G * math.sin(slope)
    t1 = math.sqrt(2 * (0.5 / math.cos(slope)) / a)
    v1 = math.sqrt(2 * G * h) * math.cos(math.pi / 4)
    t2 = v1 / a
    motion = tracks.faceted_motion(track, -0.5, G, 2.5)
    assert_allclose(motion.crossings[0], t1, rtol=1e-14)
    assert_allclose(motion.turn_times[0], t1 + t2, rtol=1e-14)
    # Down again in t2, over the corner at v1 cos 45°, up the left chord in t2 cos 45°.
    assert_allclose(motion.turn_times[1], t1 + 2 * t2 + t2 / math.sqrt(2), rtol=1e-13)
    assert_allclose(motion.turn_energies[:3], G * h * 0.5 ** np.arange(1, 4), rtol=1e-13)


def test_faceted_motion_ends_where_the_swing_dies_out():
    # Each pass halves the energy and takes √2 times less: infinitely many turns in a
    # finite time (a geometric series); the solver stops once the swing is spent.
    track = tracks.lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    motion = tracks.faceted_motion(track, -0.5, G, 100.0)
    assert motion.turn_times[-1] < 10 and motion.turn_energies[-1] < 1e-12 * G


def test_faceted_motion_at_rest_on_the_level_bottom_stays():
    track = tracks.lay_track(_circle, -math.pi / 2, math.pi / 2, 3, 0.0)
    motion = tracks.faceted_motion(track, 0.1, G, 10.0)
    assert len(motion.turn_times) == 0 and len(motion.crossings) == 0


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


def test_faceted_motion_pays_the_junction_cost_at_a_corner():
    """The V of test_faceted_motion_on_a_v with a soft contact of rest penetration p: at the
    corner the ball keeps v cos 45° and then loses p n²/g per unit mass, n the load there
    (g across the bisector, level here, plus v² δ over the mean chord ℓ): it rises to
    (v² cos²45° − 2 p n²/g) / 2g, its turn energy g z that ½ v'² (the corner is at z = 0)."""
    track = tracks.lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    sink = 1e-3
    h = 0.5 * math.tan(math.pi / 8)
    v = math.sqrt(2 * G * h)
    chord = 2 * math.sin(math.pi / 8)  # both chords of the V
    load = G + v * v * (math.pi / 4) / chord
    kept = (v * math.cos(math.pi / 4)) ** 2 - 2 * tracks.junction_cost(sink, load, G)
    assert tracks.junction_cost(sink, load, G) == pytest.approx(sink * load**2 / G, rel=1e-15)
    motion = tracks.faceted_motion(track, -0.5, G, 1.0, sink=sink)
    assert_allclose(motion.turn_energies[0], kept / 2, rtol=1e-13)


def test_faceted_motion_turns_at_a_corner_it_cannot_pay():
    # A rest penetration so large that the first corner takes more than the ball has: it
    # turns there, its energy that of the corner, and rests in it (the chord runs down to it).
    track = tracks.lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    motion = tracks.faceted_motion(track, -0.5, G, 10.0, sink=1.0)
    assert len(motion.turn_times) == 1 and len(motion.crossings) == 1
    assert motion.turn_energies[0] == pytest.approx(G * track.vertices[1, 1], abs=1e-15)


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
