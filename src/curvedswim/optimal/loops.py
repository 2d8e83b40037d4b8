"""Loops of more than two shape variables: where to start, the plane that keeps them to one
turn, how many turns their projections make and how the planes' bounds bound them.

With n > 2 shape variables there is no "region the loop encloses" and no planar
winding number, so :func:`curvedswim.optimal.optimize` holds the loop to one turn
in one plane (:class:`WindingPlane`):

* the start: the centre c is the centroid of the box weighted by the largest
  curvature a small loop at each point could collect (the top singular value of
  D F(s) D, D the half-widths of the box), and the plane the one of the two leading
  singular vectors x, y of D F(c) D, with D now what the box and the motors allow
  each variable to move about c in one period; the initial loop is the ellipse
  c + a D (x cos wt +- y sin wt), which collects the most curvature a small loop at c
  can (:func:`leading_plane`, :func:`initial_loop`);
* the constraint: the loop's projection p = P (s - c) onto that plane
  (P = [x; y] D^-1) turns about p = 0 one way only, keeps out of a small disc about
  it and turns by at most 3 pi, so by exactly one turn (or none), as
  :func:`~curvedswim.optimal.transcriptions.constrain_winding` does in two dimensions;
* where the solved loop makes the constraint active (it turns back about c in the
  plane, or grazes the disc), the plane is moved to the loop's own: the two leading
  principal directions of its node cloud (in units of D) about its centroid
  (:func:`principal_plane`), and the problem solved again from it.

What this excludes: loops whose projection onto that plane turns about the
loop's centre more than once, or turns back about it (not star-shaped there);
it does not count the turns the loop makes in directions out of the plane.
These are reported, not constrained: :func:`winding_report` counts the turns of
the loop's projection onto every coordinate plane (the largest |winding number|
about any point of it), and :func:`projection_report` splits the displacement
into the planes' parts and bounds it by the planes' Stokes bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import curvature_functions, pair_name
from .transcriptions import ShapePath

__all__ = [
    "KEEP_OUT",
    "WindingPlane",
    "curvature_at",
    "initial_loop",
    "leading_plane",
    "principal_plane",
    "projection_report",
    "turns",
    "winding_report",
]

KEEP_OUT = 0.01  # radius of the disc about c the projection keeps out of, in units of D
CENTRE_POINTS = 20_000  # of the grid the centre is weighted on
CONE_POINTS = 12  # Gauss-Legendre points along the cone's rays (projection_report)


@dataclass
class WindingPlane:
    """The plane a loop of n shape variables is held to one turn in: the centre c (n,), the
    orthonormal ``basis`` x, y (2, n) in units of ``scale`` D (n,), so p = P (s - c) with
    P = basis / D; ``orientation`` +1 for the turning sense x -> y; ``keep_out``: |p|^2 below
    which the loop may not pass (default: a disc of radius :data:`KEEP_OUT`)."""

    centre: np.ndarray
    basis: np.ndarray
    scale: np.ndarray
    orientation: int = 1
    keep_out: float = KEEP_OUT**2

    @property
    def projection(self) -> np.ndarray:
        """P (2, n): p = P (s - c), dimensionless."""
        return self.basis / self.scale[None, :]

    def summary(self, names) -> dict:
        """The plane in shape coordinates: the centre (name -> value) and the two unit
        directions D x / |D x|, D y / |D y| (name -> component)."""
        directions = []
        for row in self.basis:
            direction = row * self.scale
            direction = direction / np.linalg.norm(direction)
            directions.append(dict(zip(names, map(float, direction))))
        return {"centre": dict(zip(names, map(float, self.centre))), "directions": directions}


def curvature_at(numeric, points: np.ndarray, functions=None) -> np.ndarray:
    """F (M, n, n), the curvature 2-form at ``points`` (n, M) (rad per unit of s_i s_j)."""
    functions = curvature_functions(numeric) if functions is None else functions
    n, M = points.shape
    F = np.zeros((M, n, n))
    for (i, j), function in functions.items():
        F[:, i, j] = np.broadcast_to(function(*points), (M,))
        F[:, j, i] = -F[:, i, j]
    return F


def leading_plane(numeric, v_max, a_max, turning: float, functions=None) -> WindingPlane:
    """The plane of the largest curvature about the curvature's centre (module docstring),
    for motor limits v_max, a_max (n,) and the initial loop's angular rate ``turning``
    (rad/s); None if the curvature is zero at every point of the grid."""
    layout = numeric.layout
    lower, upper = layout.lower, layout.upper
    n = len(lower)
    per_axis = max(3, min(41, int(round(CENTRE_POINTS ** (1 / n)))))
    axes = [
        lower[k] + (np.arange(per_axis) + 0.5) * (upper[k] - lower[k]) / per_axis for k in range(n)
    ]
    grid = np.array([axis.ravel() for axis in np.meshgrid(*axes, indexing="ij")])
    half = (upper - lower) / 2
    F = curvature_at(numeric, grid, functions)
    weight = np.linalg.norm(half[:, None] * F * half[None, :], ord=2, axis=(1, 2))
    if not np.any(weight > 0):
        return None
    centre = grid @ weight / np.sum(weight)
    room = np.minimum(centre - lower, upper - centre)
    scale = np.minimum(room, np.minimum(v_max / turning, a_max / turning**2))
    where = centre
    scaled = scale[:, None] * curvature_at(numeric, centre[:, None], functions)[0] * scale
    if np.linalg.norm(scaled, 2) < 1e-3 * np.max(weight) * np.max(scale / half) ** 2:
        # the weighted centre is a saddle of the curvature: take the plane where it is largest
        where = grid[:, np.argmax(weight)]
        scaled = scale[:, None] * curvature_at(numeric, where[:, None], functions)[0] * scale
    U, _, Vt = np.linalg.svd(scaled)
    return WindingPlane(centre, np.vstack([U[:, 0], Vt[0]]), scale)


def initial_loop(plane: WindingPlane, times: np.ndarray, turning: float, orientation: int):
    """(s, s_dot) (n, len(times)): the ellipse c + a D (x cos wt + o y sin wt), w = ``turning``
    (rad/s), o = ``orientation``, with a = 0.8 / max_j |(x_j, y_j)|, inside the box and the
    motor limits (D is what they allow).  ``plane.orientation`` is set to o."""
    plane.orientation = orientation
    x, y = plane.basis
    amplitude = 0.8 / float(np.max(np.hypot(x, y)))
    D = plane.scale[:, None]
    cos, sin = np.cos(turning * times), np.sin(turning * times)
    s = plane.centre[:, None] + amplitude * D * (x[:, None] * cos + orientation * y[:, None] * sin)
    s_dot = amplitude * turning * D * (-x[:, None] * sin + orientation * y[:, None] * cos)
    return s, s_dot


def principal_plane(s: np.ndarray, scale: np.ndarray) -> WindingPlane:
    """The plane of the two leading principal directions of the node cloud s (n, M) in units
    of ``scale`` (n,), about its centroid, oriented the way the cloud's loop turns in it."""
    centre = s.mean(axis=1)
    z = (s - centre[:, None]) / scale[:, None]
    _, _, Vt = np.linalg.svd(z.T, full_matrices=False)
    plane = WindingPlane(centre, Vt[:2], scale)
    p = plane.projection @ (s - centre[:, None])
    area = np.sum(p[0] * np.roll(p[1], -1) - np.roll(p[0], -1) * p[1])
    plane.orientation = 1 if area >= 0 else -1
    return plane


def turns(p: np.ndarray, widths=(1.0, 1.0), resolution: int = 64) -> int:
    """The largest |winding number| of the closed curve p (2, M) (its samples in order) about
    any point of a grid over its bounding box: 1 for a simple loop, 2 for one that goes round
    twice, 0 for a segment.  A curve narrower than 1e-6 of ``widths`` (the box's, in p's units)
    in either direction is a segment.  The winding number about a point is the signed count of
    the curve's crossings of the ray to its right (half-open in y, so a vertex counts once);
    the grid's offsets differ in x and y so that no grid point lies on a diagonal."""
    p = np.asarray(p, dtype=float) / np.reshape(widths, (2, 1))
    low, high = p.min(axis=1), p.max(axis=1)
    extent = high - low
    if not np.all(extent > 1e-6):
        return 0  # a segment or a point: it winds round nothing
    offsets = [(np.arange(resolution) + 0.5 + shift) / (resolution + 1) for shift in (0.318, 0.368)]
    gx, gy = np.meshgrid(low[0] + offsets[0] * extent[0], low[1] + offsets[1] * extent[1])
    x, y = gx.ravel()[:, None], gy.ravel()[:, None]
    x0, y0 = p[0][None, :], p[1][None, :]
    x1, y1 = np.roll(p[0], -1)[None, :], np.roll(p[1], -1)[None, :]
    upward = (y0 <= y) & (y < y1)
    downward = (y1 <= y) & (y < y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    right = crossing > x
    winding = np.sum(upward & right, axis=1) - np.sum(downward & right, axis=1)
    return int(np.max(np.abs(winding)))


def winding_report(
    names, widths, s: np.ndarray, plane: WindingPlane | None, active: bool | None
) -> dict:
    """The turns of the loop s (n, M) (samples over one period): about the constrained plane's
    centre (``constrained``: its winding number there), and the largest |winding number| of its
    projection onto the plane (``plane``) and onto each coordinate plane (``coordinate_planes``:
    "s_i,s_j" -> turns, :func:`turns`), with the plane itself (None without the constraint:
    two variables, or winding off) and whether its constraints were active at the optimum."""
    n = s.shape[0]
    report = {
        "coordinate_planes": {
            pair_name(names, i, j): turns(s[[i, j]], widths[[i, j]])
            for i in range(n)
            for j in range(i + 1, n)
        },
        "plane": None,
        "constrained": None,
        "active": active,
    }
    if plane is not None:
        p = plane.projection @ (s - plane.centre[:, None])
        closed = np.hstack([p, p[:, :1]])
        angles = np.unwrap(np.arctan2(closed[1], closed[0]))
        report.update(
            plane=plane.summary(names),
            constrained=int(np.rint((angles[-1] - angles[0]) / (2 * np.pi))),
            plane_turns=turns(p, (1.0, 1.0)),
        )
    return report


def projection_report(numeric, box: dict, path: ShapePath, functions=None) -> dict:
    """The displacement split among the coordinate planes and bounded by them (rad).

    With c the centroid of the loop's Gauss points (inside the convex box), Stokes' theorem on
    the cone from c over the loop gives the force-free displacement as sum_{i<j} D_ij,

        D_ij = int_0^T int_0^1 F_ij(c + r (s - c)) r [(s_i - c_i) s_dot_j - (s_j - c_j) s_dot_i]
               dr dt,

    the loop's part in the plane (s_i, s_j) (``loop``).  Where the loop's projection onto that
    plane turns about (c_i, c_j) one way only, by at most a turn (``star_shaped``), the cone's
    projection covers each point of the loop's projection once, so D_ij lies between the
    plane's ``negative`` and ``positive`` bounds (:func:`curvedswim.geometry.projection_bounds`,
    given as ``box``); so it does where F_ij is identically zero (D_ij = 0): ``bounded``.  Hence,
    when every plane is bounded (``holds``), |displacement| <= ``bound`` = the sum over the
    planes of max(positive, -negative).
    ``loop_sum`` is sum D_ij (it equals the displacement up to the quadrature)."""
    functions = curvature_functions(numeric) if functions is None else functions
    names = numeric.names
    s, v, weights = path.gauss_s, path.gauss_v, np.ravel(path.weights)
    centre = np.sum(s * weights, axis=1) / np.sum(weights)
    a = s - centre[:, None]
    nodes, node_weights = np.polynomial.legendre.leggauss(CONE_POINTS)
    r, r_weights = (nodes + 1) / 2, node_weights / 2
    cone = centre[:, None, None] + r[None, :, None] * a[:, None, :]  # (n, R, M)
    widths = numeric.layout.upper - numeric.layout.lower
    pairs = [tuple(names.index(name) for name in key.split(",")) for key in box]
    crosses = [a[i] * v[j] - a[j] * v[i] for i, j in pairs]
    # a plane the loop moves in by less than 1e-9 of the most it moves in any (in units of the
    # box) is a segment there: IPOPT's noise is not a turn
    sizes = [
        np.max(np.abs(cross)) / (widths[i] * widths[j]) for cross, (i, j) in zip(crosses, pairs)
    ]
    floor = 1e-9 * max(sizes)
    planes, total, holds = {}, 0.0, True
    for (key, bounds), (i, j), cross, size in zip(box.items(), pairs, crosses, sizes):
        star = bool(size <= floor or _one_way(cross, a[i], a[j], weights))
        loop = 0.0
        if (i, j) in functions:
            F = np.broadcast_to(functions[(i, j)](*cone), cone.shape[1:])
            loop = float(np.sum(F * (r * r_weights)[:, None] * (cross * weights)[None, :]))
        bounded = star or (i, j) not in functions  # F_ij = 0: its part is 0, within any bound
        planes[key] = {**bounds, "loop": loop, "star_shaped": star, "bounded": bounded}
        total += max(bounds["positive"], -bounds["negative"])
        holds = holds and bounded
    return {
        "planes": planes,
        "bound": total,
        "holds": holds,
        "loop_sum": float(sum(plane["loop"] for plane in planes.values())),
        "centre": dict(zip(names, map(float, centre))),
    }


def _one_way(cross, a_i, a_j, weights, tolerance=1e-6) -> bool:
    """Does the projection turn about its centre one way only, by at most a turn?  (A segment
    through it, cross = 0 throughout, does.)"""
    largest = float(np.max(np.abs(cross)))
    if largest == 0:
        return True
    if not (np.all(cross >= -tolerance * largest) or np.all(cross <= tolerance * largest)):
        return False
    distance = a_i**2 + a_j**2
    turning = abs(float(np.sum(weights * cross / np.maximum(distance, 1e-300))))
    return turning <= 2 * math.pi * (1 + 1e-3)
