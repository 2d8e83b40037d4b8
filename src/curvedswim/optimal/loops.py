"""Loops of more than two shape variables: where to start, the planes that keep them to one
turn, how many turns their projections make and how the planes' bounds bound them.

With n > 2 shape variables there is no "region the loop encloses" and no planar
winding number.  :func:`curvedswim.optimal.optimize` holds the loop to one turn in
every coordinate plane that carries curvature:

* the start (:func:`leading_plane`, :func:`initial_loop`): the centre c is the
  centroid of the box weighted by the largest curvature a small loop at each point
  could collect (the top singular value of H F(s) H, H the half-widths of the box);
  D is what the box and the motors let each variable move about c in one period
  (min(room to the wall, v_max / w, a_max / w^2)), and the initial loop the ellipse
  c + a D (x cos wt +- y sin wt) in the plane of the two leading singular vectors
  x, y of D F(c) D: the plane where a small loop at c collects the most;
* the constraint (:func:`coordinate_planes`): in each coordinate plane (s_i, s_j)
  where F_ij is not identically zero, the loop's projection, in units of D,
  p = ((s_i - c_i) / D_i, (s_j - c_j) / D_j), turns about p = 0 one way only (the
  way the initial loop turns there), keeps out of the disc |p| < :data:`KEEP_OUT` and
  turns by at most 3 pi: by exactly one turn, as
  :func:`~curvedswim.optimal.transcriptions.constrain_winding` holds a two-variable
  loop (with two variables the one plane is the (s1, s2) plane, as it always was).

What this excludes: loops whose projection onto a plane with curvature turns about
c's projection more than once, turns back about it (is not star-shaped about it) or
passes within the disc; so every variable that shares a plane with curvature moves
about c (at least 1 % of D).  Planes without curvature are not constrained: a loop
may do there what it likes, which adds nothing to the displacement.  One plane alone
would not do: a loop can turn once in a plane while the variables it mixes go round
twice each (measured on three_arms, from a start that turns twice: 0.043 rad per
cycle against the planes' bound of 0.033).  :func:`winding_report` counts the
turns of the loop's projection onto every coordinate plane (the largest |winding
number| about any point of it), and :func:`projection_report` splits the
displacement into the planes' parts and bounds it by the planes' Stokes bounds.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..store.compile_cache import compiled_once
from ..model.geometry import curvature_functions, pair_name
from ..store import ContentStore
from .transcriptions import ShapePath, quadratic

__all__ = [
    "KEEP_OUT",
    "WindingPlane",
    "constrain_one_turn",
    "coordinate_planes",
    "curvature_at",
    "initial_loop",
    "leading_plane",
    "projection_report",
    "turns",
    "winding_report",
]

KEEP_OUT = 0.01  # radius of the disc about c each projection keeps out of, in units of D
CENTRE_POINTS = 20_000  # of the grid the centre is weighted on
CONE_POINTS = 12  # Gauss-Legendre points along the cone's rays (projection_report)


@dataclass
class WindingPlane:
    """A plane of shape space about a centre c (n,): the orthonormal ``basis`` x, y (2, n) in
    units of ``scale`` D (n,), so p = P (s - c) with P = basis / D; ``orientation`` +1 for the
    turning sense x -> y; ``keep_out``: |p|^2 below which a loop held to it may not pass
    (default: a disc of radius :data:`KEEP_OUT`); ``name``: "s_i,s_j" for a coordinate
    plane.  The initial loop's plane (:func:`leading_plane`) and each constrained coordinate
    plane (:func:`coordinate_planes`) are one."""

    centre: np.ndarray
    basis: np.ndarray
    scale: np.ndarray
    orientation: int = 1
    keep_out: float = KEEP_OUT**2
    name: str = ""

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


def coordinate_planes(numeric, start: WindingPlane, s0: np.ndarray, functions=None) -> list:
    """The coordinate planes (s_i, s_j) with F_ij not identically zero, about the centre of
    ``start`` in its units D, each oriented the way the initial loop s0 (n, M) turns in it
    (where it does not, the way that collects the curvature at c in the direction the
    initial loop collects it: sign of F_ij(c) times the initial loop's own turning sense)."""
    functions = curvature_functions(numeric) if functions is None else functions
    names, n = numeric.names, len(numeric.names)
    F = curvature_at(numeric, start.centre[:, None], functions)[0]
    planes = []
    for i, j in sorted(functions):
        basis = np.zeros((2, n))
        basis[0, i] = basis[1, j] = 1.0
        plane = WindingPlane(start.centre, basis, start.scale, name=pair_name(names, i, j))
        p = plane.projection @ (s0 - start.centre[:, None])
        area = float(np.sum(p[0] * np.roll(p[1], -1) - np.roll(p[0], -1) * p[1]))
        if abs(area) > 1e-6:
            plane.orientation = 1 if area > 0 else -1
        else:
            plane.orientation = int(np.sign(F[i, j]) or 1) * start.orientation
        planes.append(plane)
    return planes


def constrain_one_turn(opti, path: ShapePath, plane: WindingPlane):
    """Hold the loop's projection p = P (s - c) onto ``plane`` to one turn about p = 0, the
    way ``plane.orientation`` says.

    At the Gauss points, as in two variables, the turning rate about 0 is of that sign and
    |p|^2 >= ``plane.keep_out``.  The turns are counted on the polygon of the Gauss points
    (in order, closed): each step from one to the next turns the chosen way by less than a
    quarter turn (cross >= 0, dot >= 0), and the steps' angles atan2(cross, dot), which are
    exact, sum to at most 3 pi.  (Two variables sum the rate over |p|^2 by the quadrature
    instead, which a path that rushes past the disc between Gauss points fools: measured on
    paper2022 from a start that turns twice, the optimum kept both turns, 150 % of the Stokes
    bound.)  A step of a quarter turn at most keeps the loop at least about v dt / (pi / 2)
    from c, dt the longest gap between Gauss points (0.39 of an interval)."""
    points = path.gauss_s.shape[1]
    P = ca.DM(plane.projection)
    a = ca.mtimes(P, path.gauss_s - np.repeat(plane.centre[:, None], points, axis=1))
    v = ca.mtimes(P, path.gauss_v)
    o = plane.orientation
    opti.subject_to(o * (a[0, :] * v[1, :] - a[1, :] * v[0, :]) >= 0)
    opti.subject_to(ca.sum1(a**2) >= plane.keep_out)
    following = ca.horzcat(a[:, 1:], a[:, :1])
    cross = o * (a[0, :] * following[1, :] - a[1, :] * following[0, :])
    dot = a[0, :] * following[0, :] + a[1, :] * following[1, :]
    opti.subject_to(cross >= 0)
    opti.subject_to(dot >= 0)
    opti.subject_to(ca.sum2(ca.atan2(cross, dot)) <= 3 * math.pi)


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
    # the grid's rows share their y: each edge's crossing of a row is found once per row
    x = (low[0] + offsets[0] * extent[0])[None, :, None]  # (1, columns, 1)
    y = (low[1] + offsets[1] * extent[1])[:, None]  # (rows, 1)
    x0, y0 = p[0][None, :], p[1][None, :]
    x1, y1 = np.roll(p[0], -1)[None, :], np.roll(p[1], -1)[None, :]
    upward = (y0 <= y) & (y < y1)  # (rows, M)
    downward = (y1 <= y) & (y < y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    right = crossing[:, None, :] > x  # (rows, columns, M)
    winding = np.sum(upward[:, None, :] & right, axis=2) - np.sum(
        downward[:, None, :] & right, axis=2
    )
    return int(np.max(np.abs(winding)))


def winding_report(names, widths, s: np.ndarray, planes, active: bool | None) -> dict:
    """The turns of the loop s (n, M) (samples over one period): ``coordinate_planes``, the
    largest |winding number| of its projection onto each coordinate plane ("s_i,s_j" ->
    turns, :func:`turns`; ``widths`` (n,), the box's, tell a segment from a loop);
    ``constrained``, for each plane the winding constraint held ("s_i,s_j" -> the signed
    winding number of the projection about the centre's, in the plane's orientation: 1), with
    the ``centre`` (name -> value) and whether any constraint was ``active`` at the optimum
    (None, and no planes, without the constraint)."""
    n = s.shape[0]
    report = {
        "coordinate_planes": {
            pair_name(names, i, j): turns(s[[i, j]], widths[[i, j]])
            for i in range(n)
            for j in range(i + 1, n)
        },
        "constrained": None,
        "centre": None,
        "active": active,
    }
    if planes:
        constrained = {}
        for plane in planes:
            p = plane.projection @ (s - plane.centre[:, None])
            angles = np.unwrap(np.arctan2(p[1], p[0]))
            step = np.angle(np.exp(1j * (angles[0] - angles[-1])))  # the closing step
            total = angles[-1] + step - angles[0]
            constrained[plane.name] = int(np.rint(plane.orientation * total / (2 * np.pi)))
        report["constrained"] = constrained
        report["centre"] = dict(zip(names, map(float, planes[0].centre)))
    return report


def projection_report(numeric, box: dict, path: ShapePath, apex=None, functions=None) -> dict:
    """The displacement split among the coordinate planes and bounded by them (rad).

    With c = ``apex`` (n,) (default: the centroid of the loop's Gauss points; any point of the
    convex box will do), Stokes' theorem on the cone from c over the loop gives the force-free
    displacement as sum_{i<j} D_ij,

        D_ij = int_0^T int_0^1 F_ij(c + r (s - c)) r [(s_i - c_i) s_dot_j - (s_j - c_j) s_dot_i]
               dr dt,

    the loop's part in the plane (s_i, s_j) (``loop``).  Where the loop's projection onto that
    plane turns about (c_i, c_j) one way only, by at most a turn (``star_shaped``), the cone's
    projection covers each point of the loop's projection once, so D_ij lies between the
    plane's ``negative`` and ``positive`` bounds
    (:func:`curvedswim.model.geometry.projection_bounds`, given as ``box``); so it does where F_ij
    is identically zero (D_ij = 0): ``bounded``.  Hence, when every plane is bounded (``holds``),
    |displacement| <= ``bound`` = the sum over the planes of max(positive, -negative).
    ``loop_sum`` is sum D_ij (it equals the displacement up to the quadrature)."""
    functions = curvature_functions(numeric) if functions is None else functions
    names = numeric.names
    s, v, weights = path.gauss_s, path.gauss_v, np.ravel(path.weights)
    centre = np.sum(s * weights, axis=1) / np.sum(weights) if apex is None else np.asarray(apex)
    a = s - centre[:, None]
    nodes, node_weights = np.polynomial.legendre.leggauss(CONE_POINTS)
    r, r_weights = (nodes + 1) / 2, node_weights / 2
    cone = centre[:, None, None] + r[None, :, None] * a[:, None, :]  # (n, R, M)
    widths = numeric.layout.upper - numeric.layout.lower
    dense, rates = _dense(path)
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
        star = bool(size <= floor or _one_way(dense[[i, j]] - centre[[i, j], None], rates[[i, j]]))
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


def _dense(path: ShapePath, per_interval: int = 16):
    """(s, s_dot) (n, per_interval N) on the exact piecewise-quadratic path of a solved path."""
    S, V, U = (np.asarray(x, dtype=float) for x in (path.S, path.V, path.U))
    n, N = U.shape
    tau = np.arange(per_interval) / per_interval * float(path.h)
    s, s_dot = quadratic(S[:, :N, None], V[:, :N, None], U[:, :, None], tau[None, None, :])
    return s.reshape(n, -1), s_dot.reshape(n, -1)


def _one_way(p, p_dot, tolerance=1e-6) -> bool:
    """Does the closed curve p (2, M) (dense samples, p_dot its rates) turn about 0 one way
    only, by at most one turn?  The rate cross(p, p_dot) keeps one sign (to ``tolerance`` of
    its largest), and the polygon of the samples turns by at most 2 pi (its steps' angles
    atan2(cross, dot), exact for the polygon).  A segment through 0 (cross = 0) does."""
    cross = p[0] * p_dot[1] - p[1] * p_dot[0]
    largest = float(np.max(np.abs(cross)))
    if largest == 0:
        return True
    if not (np.all(cross >= -tolerance * largest) or np.all(cross <= tolerance * largest)):
        return False
    following = np.roll(p, -1, axis=1)
    steps = np.arctan2(p[0] * following[1] - p[1] * following[0], np.sum(p * following, axis=0))
    return abs(float(np.sum(steps))) <= 2 * math.pi * (1 + tolerance)


# -- the curvature of two shape variables without SymPy ----------------------------------

_HEIGHT_FUNCTIONS: dict = {}  # layout content hash -> {(0, 1): F_12} or None, in this process
_STOKES_BOUNDS: dict = {}  # layout content hash -> (positive, negative), in this process
_HEIGHT_DIGESTS: dict = {}  # layout content hash -> SHA-256 of F_12's CasADi serialization
STOKES_RESOLUTION = 1200  # of the Stokes bound's grid (each way)
NUMBERS_FILE_VERSION = "1"  # of the saved numbers' files: raise it when their computation changes
NUMBERS = ContentStore("numbers", f"saved numbers {NUMBERS_FILE_VERSION}")
GRID_BLOCK = 1 << 15  # points of the curvature grid evaluated at once
ROUNDING = 1e-13  # relative to the grid's largest |F|: below it, F is taken as 0
FLAT = 1e-12  # rad: a box whose |F| integrates below this is left to SymPy (exact zeros)


def _compiled_grid(name: str, point: ca.Function) -> ca.Function:
    """``point`` (two scalars -> one) mapped over GRID_BLOCK points and compiled to C, cached by
    content."""

    def build():
        first, second = ca.MX.sym("s1", 1, GRID_BLOCK), ca.MX.sym("s2", 1, GRID_BLOCK)
        return [ca.Function("F_grid", [first, second], [point.map(GRID_BLOCK)(first, second)])]

    key = f"{point.serialize()}|{GRID_BLOCK}"
    return compiled_once(f"height_function_{name}", key, build)["F_grid"]


def _on_arrays(function: ca.Function):
    """``function`` of two scalars (a map over GRID_BLOCK points, compiled) as a function of two
    arrays of one shape, evaluated block by block."""

    def evaluate(first, second):
        first, second = np.broadcast_arrays(np.asarray(first, float), np.asarray(second, float))
        points = np.vstack([first.ravel(), second.ravel()])
        values = np.empty(points.shape[1])
        for start in range(0, points.shape[1], GRID_BLOCK):
            block = points[:, start : start + GRID_BLOCK]
            padded = np.pad(block, ((0, 0), (0, GRID_BLOCK - block.shape[1])), mode="edge")
            values[start : start + block.shape[1]] = np.asarray(
                function(padded[:1], padded[1:])
            ).ravel()[: block.shape[1]]
        return values.reshape(first.shape)

    return evaluate


def height_functions(numeric):
    """{(0, 1): F_12(s1, s2)} of a two-variable layout, as :func:`curvedswim.model.geometry.
    curvature_functions` gives it, from the CasADi model (F_12 = d_1(-A_2/I) - d_2(-A_1/I) by
    automatic differentiation, compiled: no SymPy derivation); None where that cannot stand in
    for SymPy's (more variables, no content hash, or a box so flat that rounding could
    replace SymPy's exact zeros).  Kept per layout content in this process."""
    layout = numeric.layout
    if len(numeric.names) != 2 or not layout.content_hash:
        return None
    if layout.content_hash not in _HEIGHT_FUNCTIONS:
        s = ca.SX.sym("s", 2)
        omega = -numeric.connection(s) / numeric.inertia_zz(s)
        height = ca.jacobian(omega[1], s)[0] - ca.jacobian(omega[0], s)[1]
        point = ca.Function("F", [s[0], s[1]], [height])
        digest = hashlib.sha256(point.serialize().encode()).hexdigest()
        _HEIGHT_DIGESTS[layout.content_hash] = digest
        # mapped and compiled to C (cached by content): the Stokes bound needs 1.4 million points
        function = _on_arrays(_compiled_grid(layout.name, point))
        lower, upper = layout.lower, layout.upper
        grid = np.meshgrid(*(np.linspace(lower[k], upper[k], 41) for k in range(2)))
        largest = float(np.max(np.abs(function(*grid))))
        if not largest * float(np.prod(upper - lower)) > FLAT:
            function = None  # a flat box: SymPy's exact zeros decide
        _HEIGHT_FUNCTIONS[layout.content_hash] = None if function is None else {(0, 1): function}
    return _HEIGHT_FUNCTIONS[layout.content_hash]


def curvature_grid(layout, function, resolution: int) -> tuple:
    """(s1, s2, F) of :func:`curvedswim.model.geometry.curvature_map`, from ``function`` (F_12)."""
    (low1, low2), (high1, high2) = layout.lower, layout.upper
    s1 = low1 + (np.arange(resolution) + 0.5) * (high1 - low1) / resolution
    s2 = low2 + (np.arange(resolution) + 0.5) * (high2 - low2) / resolution
    grid1, grid2 = np.meshgrid(s1, s2)
    F = np.empty(grid1.shape)
    rows = max(1, GRID_BLOCK // resolution)  # a block of rows at a time: each step in cache
    for start in range(0, resolution, rows):
        block = slice(start, start + rows)
        F[block] = np.broadcast_to(function(grid1[block], grid2[block]), grid1[block].shape)
    # rounding where SymPy's F is exactly zero (on a line, say) is not curvature of either sign
    F[np.abs(F) <= ROUNDING * np.max(np.abs(F))] = 0.0
    return s1, s2, F


def stokes_bound(numeric, functions) -> tuple[float, float]:
    """:func:`curvedswim.model.geometry.stokes_bound` of a two-variable layout from ``functions``
    (:func:`height_functions`), with geometry's grid and sums; kept per layout content in this
    process and in the content store ``numbers`` (:data:`NUMBERS`, tagged: a planted or edited
    file is refused), keyed by the SHA-256 of everything the two numbers depend on (the
    layout's content, F_12's CasADi function, the grid, CasADi's version): the grid of 1.44
    million points costs ~0.3 s, reading the file a millisecond."""
    key = numeric.layout.content_hash
    if key not in _STOKES_BOUNDS:
        saved = _stokes_file(key)
        bounds = _read_bounds(saved)
        if bounds is None:
            s1, s2, F = curvature_grid(numeric.layout, functions[(0, 1)], STOKES_RESOLUTION)
            cell = (s1[1] - s1[0]) * (s2[1] - s2[0])
            positive = np.sum(np.clip(F, 0, None)) * cell
            negative = np.sum(np.clip(F, None, 0)) * cell
            bounds = float(positive), float(negative)
            _write_bounds(saved, bounds)
        _STOKES_BOUNDS[key] = bounds
    return _STOKES_BOUNDS[key]


def _stokes_file(content_hash: str):
    """The store key of a layout's Stokes bound (None: F_12's digest unknown, nothing saved)."""
    return _numbers_file("stokes_bound", content_hash, [str(STOKES_RESOLUTION), repr(ROUNDING)])


def layout_file(numeric, kind: str, *parts: str):
    """The key, in the content store ``numbers``, of numbers of ``kind`` that depend on the
    layout's content, its CasADi model (F_12's function) and ``parts`` (a SHA-256 of them all);
    None where these are unknown (more than two shape variables, no content hash): then
    nothing is saved."""
    if len(numeric.names) != 2 or not numeric.layout.content_hash:
        return None
    height_functions(numeric)  # F_12's digest
    return _numbers_file(kind, numeric.layout.content_hash, list(parts))


def _numbers_file(kind: str, content_hash: str, parts: list):
    """The content-store key of the numbers of ``kind`` (see :func:`layout_file`), or None."""
    digest = _HEIGHT_DIGESTS.get(content_hash)
    if digest is None:
        return None
    key = "|".join([NUMBERS_FILE_VERSION, kind, content_hash, digest, *parts, ca.__version__])
    return f"{kind}_{hashlib.sha256(key.encode()).hexdigest()}"


def _read_bounds(path):
    """(positive, negative) from the saved numbers ``path``, or None (absent, refused or not
    two finite numbers of the right signs: then it is computed again and saved again)."""
    numbers = read_numbers(path, ("positive", "negative"))
    if numbers is None or not numbers[0] >= 0 >= numbers[1]:
        return None
    return numbers


def _write_bounds(path, bounds) -> None:
    write_numbers(path, {"positive": bounds[0], "negative": bounds[1]})


def read_numbers(path, keys) -> tuple | None:
    """The finite numbers ``keys`` saved under the key ``path`` (:func:`layout_file`) in the
    content store ``numbers`` (:data:`NUMBERS`), or None: none saved, a file that this user's
    process did not write (refused by its tag, see :mod:`curvedswim.store.content`), a key
    missing or not a finite number."""
    if path is None:
        return None
    content = NUMBERS.get_json(path)
    try:
        numbers = tuple(float(content[key]) for key in keys)
    except (ValueError, TypeError, KeyError):
        return None
    return numbers if all(math.isfinite(number) for number in numbers) else None


def write_numbers(path, numbers: dict) -> None:
    """Save ``numbers`` under the key ``path`` in the content store (whole, tagged); a cache
    folder that cannot be written is no error (the numbers are computed again next time)."""
    if path is not None:
        NUMBERS.put_json(path, numbers)


CENTRE_RESOLUTION = 200  # of the region centre's grid (each way)


def region_centre(numeric, functions, sign_of_region: int) -> np.ndarray:
    """:func:`curvedswim.model.geometry.region_centre` from ``functions``
    (:func:`height_functions`), kept beside the compiled models as the Stokes bound is
    (:func:`stokes_bound`)."""
    saved = _numbers_file(
        "region_centre",
        numeric.layout.content_hash,
        [str(CENTRE_RESOLUTION), repr(ROUNDING), str(int(sign_of_region))],
    )
    numbers = read_numbers(saved, ("s1", "s2"))
    if numbers is not None:
        return np.array(numbers)
    s1, s2, F = curvature_grid(numeric.layout, functions[(0, 1)], CENTRE_RESOLUTION)
    weight = np.clip(sign_of_region * F, 0, None)
    grid1, grid2 = np.meshgrid(s1, s2)
    centre = np.array([np.sum(weight * grid1), np.sum(weight * grid2)]) / np.sum(weight)
    if np.all(np.isfinite(centre)):
        write_numbers(saved, {"s1": float(centre[0]), "s2": float(centre[1])})
    return centre
