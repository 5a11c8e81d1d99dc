"""A ball sliding without friction on a valley of flat pieces, solved exactly: the pieces'
geometry and the rigid faceted motion (the limit of many pieces is the smooth curve of
docs/physics.md §5 and §6).

Geometry (:func:`lay_track`). The ball's centre is to run on a smooth curve r(p) in the
vertical x–z plane (z up, concave up, traversed towards +x). The curve is sampled at
``pieces + 1`` parameter values p_i; the chords between them form the polygon inscribed in
the curve, which is the path of the ball's centre. Each piece is its chord moved outward
(away from the centre of curvature) by the ball's radius r, and cut where it meets its
neighbours' offset lines, so the pieces form a closed polyline: a ball of radius r touching
piece i has its centre on chord i, and at a junction, touching both pieces, its centre is on
the curve itself.

Motion (:func:`faceted_motion`). The pieces are joined at concave corners that turn the
tangent by δ_i. A rigid ball that keeps sliding (restitution 0) loses the velocity component
normal to the new piece there, v → v cos δ_i: each junction costs the fraction sin² δ_i of
the kinetic energy. On each chord the motion is uniformly accelerated; the solution strings
the chords and corners together exactly. A soft contact of rest penetration p also pays, at
each corner, the work of sinking the ball into the next piece under its load n, p n²/g per
unit mass (:func:`junction_cost`).

numpy only, as the rest of analytic/.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

Point = Callable[[float], tuple[float, float]]


# --- geometry ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Track:
    """``pieces`` flat pieces laid so that a ball of ``ball_radius`` has its centre on the
    polygon inscribed in a curve (see the module's docstring). Arrays are (x, z) rows."""

    parameters: np.ndarray
    """Curve parameters p_0 < … < p_N of the polygon's vertices, shape (N + 1,)."""
    vertices: np.ndarray
    """The ball centre's path: points r(p_i) of the curve, shape (N + 1, 2)."""
    starts: np.ndarray
    """First end of each piece's surface, shape (N, 2)."""
    ends: np.ndarray
    """Second end of each piece's surface, shape (N, 2)."""
    ball_radius: float
    """r, m: the distance between each piece's surface and the centre's chord."""

    @property
    def pieces(self) -> int:
        """Number of pieces N."""
        return len(self.starts)

    @property
    def directions(self) -> np.ndarray:
        """Unit tangent of each chord (and piece), towards +x, shape (N, 2)."""
        chords = np.diff(self.vertices, axis=0)
        return chords / np.linalg.norm(chords, axis=1)[:, None]

    @property
    def outward_normals(self) -> np.ndarray:
        """Unit normal of each piece pointing out of the valley (right of the tangent)."""
        t = self.directions
        return np.column_stack([t[:, 1], -t[:, 0]])

    @property
    def corner_angles(self) -> np.ndarray:
        """Angle δ_i by which the tangent turns at each inner vertex, rad, shape (N − 1,)."""
        angles = np.arctan2(self.directions[:, 1], self.directions[:, 0])
        return np.diff(angles)

    @property
    def lowest_height(self) -> float:
        """Height of the lowest point of the centre's path, m."""
        return float(np.min(self.vertices[:, 1]))

    def centre_height(self, x: float) -> float:
        """Height of the centre's path (the chord) above ``x``, m."""
        xs, zs = self.vertices[:, 0], self.vertices[:, 1]
        if not xs[0] <= x <= xs[-1]:
            raise ValueError(f"x = {x!r} is outside the track [{xs[0]!r}, {xs[-1]!r}]")
        return float(np.interp(x, xs, zs))


def lay_track(point: Point, p_start: float, p_end: float, pieces: int, ball_radius: float):
    """Lay ``pieces`` flat pieces under the curve ``point(p) = (x, z)``, p in [p_start,
    p_end], equally spaced in p, so that a ball of radius ``ball_radius`` touching them
    has its centre on the inscribed polygon.

    The curve must run towards +x and be concave up (a valley); each piece is its chord
    moved out of the valley by the radius and cut where it meets its neighbours.

    Args:
        point: the centre's curve, p → (x, z).
        p_start, p_end: parameter range covered, p_start < p_end.
        pieces: number of pieces N >= 1.
        ball_radius: r >= 0, m.

    Returns:
        The :class:`Track`.

    Raises:
        ValueError: a bad range, count or radius, or a curve that is not a valley.
    """
    if not p_start < p_end:
        raise ValueError(f"p_start must be < p_end, got {p_start!r} and {p_end!r}")
    if pieces < 1:
        raise ValueError(f"pieces must be >= 1, got {pieces!r}")
    if not ball_radius >= 0:
        raise ValueError(f"ball_radius must be >= 0, got {ball_radius!r}")
    parameters = np.linspace(p_start, p_end, pieces + 1)
    vertices = np.array([point(float(p)) for p in parameters], dtype=float)
    chords = np.diff(vertices, axis=0)
    if not np.all(chords[:, 0] > 0):
        raise ValueError("the curve must run towards +x over the whole range")
    t = chords / np.linalg.norm(chords, axis=1)[:, None]
    turning = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
    if not np.all(turning > 0):
        raise ValueError("the curve must be concave up (a valley) over the whole range")
    normals = np.column_stack([t[:, 1], -t[:, 0]])
    # Offset lines of chords i − 1 and i meet at V_i + r (n_{i−1} + n_i)/(1 + n_{i−1}·n_i).
    inner = (
        vertices[1:-1]
        + ball_radius
        * (normals[:-1] + normals[1:])
        / (1.0 + np.sum(normals[:-1] * normals[1:], axis=1))[:, None]
    )
    starts = np.vstack([vertices[:1] + ball_radius * normals[:1], inner])
    ends = np.vstack([inner, vertices[-1:] + ball_radius * normals[-1:]])
    return Track(parameters, vertices, starts, ends, float(ball_radius))


# --- the rigid faceted model, solved exactly ------------------------------------------------


SPENT = 1e-12
"""A faceted swing with less than this fraction of its release energy left is over."""


def junction_cost(sink: float, load: float, g: float) -> float:
    """Kinetic energy per unit mass a soft contact takes at a junction beyond the rigid
    share: the work of sinking the ball into the new piece under its load per unit mass
    ``load``, load · p(load) with p = ``sink`` · load / g the penetration at that load
    (linear in the load at fixed impedance). J/kg."""
    return sink * load * load / g


class FacetedMotion(NamedTuple):
    """The rigid ball on the rigid pieces, sliding, with restitution 0 at the corners."""

    turn_times: np.ndarray
    """Times the ball turns back (its velocity along the chord is 0), after t = 0, s."""
    turn_energies: np.ndarray
    """Mechanical energy per unit mass g z at each turn, J/kg."""
    crossings: np.ndarray
    """Times the centre passes x = 0 towards +x, s."""


def _time_to_cover(distance: float, speed: float, acceleration: float) -> float | None:
    """Time for distance >= 0 at initial speed >= 0 and constant acceleration, None if
    the motion turns back first (the stable root of d = v t + a t²/2)."""
    discriminant = speed * speed + 2.0 * acceleration * distance
    if discriminant < 0:
        return None
    root = speed + math.sqrt(discriminant)
    return 2.0 * distance / root if root > 0 else 0.0


GOES_ON, RESTS, TURNS_ON_CHORD = "goes on", "rests", "turns on its chord"
"""What a leg of :class:`_Slide` ends in: onto the next leg, at rest in a corner (the motion
is over), or at a turn inside the chord it is on (:meth:`_Slide.turn_on_chord` next)."""


class _Slide:
    """The ball's state on the polygon as :func:`faceted_motion` carries it chord by chord:
    chord ``piece``, ``u`` along it from its first vertex, velocity ``v`` along it, time
    ``t``; and what it has met so far."""

    def __init__(self, track: Track, x0: float, g: float, sink: float):
        self.track, self.g, self.sink = track, g, sink
        self.vertices, self.directions = track.vertices, track.directions
        self.lengths = np.linalg.norm(np.diff(self.vertices, axis=0), axis=1)
        self.angles = track.corner_angles
        self.cosines = np.cos(self.angles)
        # The load at corner k: gravity across the bisector of its chords and the turn's
        # centripetal share v² δ / ℓ (ℓ the mean of the two chords: the polygon's curvature).
        directions = self.directions
        self.bisector_cosines = np.cos(
            0.5 * (np.arcsin(directions[:-1, 1]) + np.arcsin(directions[1:, 1]))
        )
        self.spans = 0.5 * (self.lengths[:-1] + self.lengths[1:])
        self.piece = int(np.clip(np.searchsorted(self.vertices[:, 0], x0) - 1, 0, track.pieces - 1))
        self.u = (x0 - self.vertices[self.piece, 0]) / self.directions[self.piece, 0]
        self.v, self.t = 0.0, 0.0
        self.turn_times: list[float] = []
        self.turn_energies: list[float] = []
        self.crossings: list[float] = []

    def acceleration(self) -> float:
        """Along the chord it is on: −g times the chord's rise per length."""
        return -self.g * self.directions[self.piece, 1]

    def _over_corner(self, speed: float, corner: int) -> float:
        """The velocity along the next chord after ``corner``: v cos δ, less the junction
        cost where the contact sinks (a ball that cannot pay it is left at rest there)."""
        kept = speed * self.cosines[corner]
        if self.sink == 0.0:
            return kept
        g = self.g
        load = (
            g * self.bisector_cosines[corner]
            + speed * speed * self.angles[corner] / self.spans[corner]
        )
        left = kept * kept - 2.0 * junction_cost(self.sink, load, g)
        return math.copysign(math.sqrt(max(left, 0.0)), kept)

    def _turn(self, energy: float) -> None:
        self.turn_times.append(self.t)
        self.turn_energies.append(energy)

    def forward(self, a: float) -> str:
        """Towards +x: past x = 0 if it is on this chord, then to the far corner (or a turn
        before it)."""
        piece, u, v = self.piece, self.u, self.v
        span = _time_to_cover(self.lengths[piece] - u, v, a)
        # x = 0 on this chord, if it is there: distance along it from V_i.
        u_zero = -self.vertices[piece, 0] / self.directions[piece, 0]
        if 0.0 <= u_zero <= self.lengths[piece] and u_zero > u:
            reach = _time_to_cover(u_zero - u, v, a)
            if reach is not None and (span is None or reach <= span):
                self.crossings.append(self.t + reach)
        if span is None:
            return TURNS_ON_CHORD
        return self._at_corner(span, a, forward=True)

    def backward(self, a: float) -> str:
        """Towards −x: to the near corner (or a turn before it)."""
        span = _time_to_cover(self.u, -self.v, -a)
        if span is None:
            return TURNS_ON_CHORD
        return self._at_corner(span, a, forward=False)

    def _at_corner(self, span: float, a: float, *, forward: bool) -> str:
        """Arrived after ``span`` at the corner ahead: onto the next chord, or spent there,
        turning back onto its chord or resting in the corner if that chord runs down to it."""
        self.t += span
        corner = self.piece if forward else self.piece - 1
        if forward and corner == self.track.pieces - 1:
            raise ValueError("the ball left the track at its upper end")
        if not forward and corner < 0:
            raise ValueError("the ball left the track at its lower end")
        self.v = self._over_corner(self.v + a * span, corner)
        if (self.v > 0.0) if forward else (self.v < 0.0):
            self.piece = corner + 1 if forward else corner
            self.u = 0.0 if forward else self.lengths[self.piece]
            return GOES_ON
        self._turn(self.g * self.vertices[corner + 1, 1])
        if (a > 0) if forward else (a < 0):
            return RESTS
        self.u = self.lengths[self.piece] if forward else 0.0
        return GOES_ON

    def turn_on_chord(self, a: float) -> None:
        """It turns back on this chord: v = 0 after |v|/|a|."""
        stop = -self.v / a
        self.u += self.v * stop + 0.5 * a * stop * stop
        self.t += stop
        self.v = 0.0
        piece = self.piece
        self._turn(self.g * (self.vertices[piece, 1] + self.u * self.directions[piece, 1]))


def faceted_motion(
    track: Track, x0: float, g: float, duration: float, *, sink: float = 0.0
) -> FacetedMotion:
    """Exact motion of the ball's centre on the track's polygon, released at rest above
    ``x0``, for ``duration`` seconds (see :class:`FacetedMotion`).

    On chord i the motion is uniformly accelerated (−g times the chord's rise per length);
    at a corner the velocity keeps its part along the new chord, v → v cos δ. With a soft
    contact of rest penetration ``sink`` (m, under the load g; 0: the rigid track) each
    corner also costs the work of sinking the ball into the new piece under its load n,
    ``sink`` n²/g per unit mass (:func:`junction_cost`, measured for MuJoCo by the
    scenarios' claims); a ball that has not that much left turns at the corner.
    """
    slide = _Slide(track, x0, g, sink)
    z0 = track.centre_height(x0)
    while slide.t < duration:
        a = slide.acceleration()
        if slide.v == 0 and a == 0:  # at rest on a level chord: it stays there
            break
        moving_forward = slide.v > 0 or (slide.v == 0 and a > 0)
        leg = slide.forward(a) if moving_forward else slide.backward(a)
        if leg == RESTS:
            break
        if leg == TURNS_ON_CHORD:
            slide.turn_on_chord(a)
            # With a corner at the bottom the swings die out in finitely many seconds
            # through infinitely many turns: stop once the swing is spent.
            spent = SPENT * g * (z0 - track.lowest_height)
            if slide.turn_energies[-1] - g * track.lowest_height <= spent:
                break
    return FacetedMotion(
        np.array(slide.turn_times), np.array(slide.turn_energies), np.array(slide.crossings)
    )
