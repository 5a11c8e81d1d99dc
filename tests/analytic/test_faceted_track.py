"""analytic/faceted_track.py: the pieces laid under a curve (a ball of radius r touching
them has its centre on the inscribed polygon) and the rigid ball's motion on them, solved
exactly (checked against hand-solved V-shaped tracks)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.analytic.faceted_track import faceted_motion, junction_cost, lay_track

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
    track = lay_track(_circle, -math.pi / 2, math.pi / 2, pieces, 0.05)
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
    track = lay_track(_circle, -math.pi / 2, math.pi / 2, 3, 0.0)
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
        lay_track(*args)


def test_faceted_motion_on_a_v():
    """Two chords of slope 22.5° (a circle's arc |θ| <= π/4 in 2 pieces), corner δ = 45°:
    released at rest at x0 = −0.5, at height h = 0.5 tan 22.5°, the ball slides down in
    t1 = √(2d/a), d = 0.5/cos 22.5°, a = g sin 22.5°; the corner keeps v cos 45°, so it
    rises to h cos²45° = h/2 in t2 = v cos 45°/a, and each pass halves the energy again.
    """
    track = lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    slope = math.pi / 8
    h = 0.5 * math.tan(slope)
    a = G * math.sin(slope)
    t1 = math.sqrt(2 * (0.5 / math.cos(slope)) / a)
    v1 = math.sqrt(2 * G * h) * math.cos(math.pi / 4)
    t2 = v1 / a
    motion = faceted_motion(track, -0.5, G, 2.5)
    assert_allclose(motion.crossings[0], t1, rtol=1e-14)
    assert_allclose(motion.turn_times[0], t1 + t2, rtol=1e-14)
    # Down again in t2, over the corner at v1 cos 45°, up the left chord in t2 cos 45°.
    assert_allclose(motion.turn_times[1], t1 + 2 * t2 + t2 / math.sqrt(2), rtol=1e-13)
    assert_allclose(motion.turn_energies[:3], G * h * 0.5 ** np.arange(1, 4), rtol=1e-13)


def test_faceted_motion_ends_where_the_swing_dies_out():
    # Each pass halves the energy and takes √2 times less: infinitely many turns in a
    # finite time (a geometric series); the solver stops once the swing is spent.
    track = lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    motion = faceted_motion(track, -0.5, G, 100.0)
    assert motion.turn_times[-1] < 10 and motion.turn_energies[-1] < 1e-12 * G


def test_faceted_motion_at_rest_on_the_level_bottom_stays():
    track = lay_track(_circle, -math.pi / 2, math.pi / 2, 3, 0.0)
    motion = faceted_motion(track, 0.1, G, 10.0)
    assert len(motion.turn_times) == 0 and len(motion.crossings) == 0


def test_faceted_motion_pays_the_junction_cost_at_a_corner():
    """The V of test_faceted_motion_on_a_v with a soft contact of rest penetration p: at the
    corner the ball keeps v cos 45° and then loses p n²/g per unit mass, n the load there
    (g across the bisector, level here, plus v² δ over the mean chord ℓ): it rises to
    (v² cos²45° − 2 p n²/g) / 2g, its turn energy g z that ½ v'² (the corner is at z = 0)."""
    track = lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    sink = 1e-3
    h = 0.5 * math.tan(math.pi / 8)
    v = math.sqrt(2 * G * h)
    chord = 2 * math.sin(math.pi / 8)  # both chords of the V
    load = G + v * v * (math.pi / 4) / chord
    kept = (v * math.cos(math.pi / 4)) ** 2 - 2 * junction_cost(sink, load, G)
    assert junction_cost(sink, load, G) == pytest.approx(sink * load**2 / G, rel=1e-15)
    motion = faceted_motion(track, -0.5, G, 1.0, sink=sink)
    assert_allclose(motion.turn_energies[0], kept / 2, rtol=1e-13)


def test_faceted_motion_turns_at_a_corner_it_cannot_pay():
    # A rest penetration so large that the first corner takes more than the ball has: it
    # turns there, its energy that of the corner, and rests in it (the chord runs down to it).
    track = lay_track(_circle, -math.pi / 4, math.pi / 4, 2, 0.0)
    motion = faceted_motion(track, -0.5, G, 10.0, sink=1.0)
    assert len(motion.turn_times) == 1 and len(motion.crossings) == 1
    assert motion.turn_energies[0] == pytest.approx(G * track.vertices[1, 1], abs=1e-15)
