"""The numeric model: CasADi functions of a layout's shape dynamics.

One object feeds the simulator, the theory and the optimiser.  Its functions
take the shape s as an n-vector in the layout's order, with every parameter
substituted:

    inertia_zz(s) -> I                  kg m^2
    connection(s) -> A (n x 1)          kg m^2 per unit of s_j;  L = I phi_dot + A . s_dot
    internal_momentum(s, s_dot) -> a    kg m^2/s, A . s_dot (alpha_dot where A is exact)
    phi_dot(s, s_dot, L) -> phi_dot     rad/s, (L - A . s_dot) / I
    mass_moment(s) -> (M_x, M_y)        kg m, the horizontal mass moment in the body frame
                                        (sum_i m_i (x_i, y_i) + bodies' m_b (x_b, y_b)), for the
                                        gravity law "layout"; None when a body with a mass has
                                        no centre (``mass_moment_problem`` says which)

Every verb that integrates or averages a gait first asks :meth:`NumericModel.check_path`
whether I and A are finite along the gait's own path (a pole the box check could not see: the
layout's box is checked at load, a gait is checked here, in or out of the box).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

if TYPE_CHECKING:  # the SymPy model is imported only where it is derived
    from .symbolic import ShapeDynamics

__all__ = ["NumericModel"]

PATH_SAMPLES = 4097  # evenly spaced times of one period at which check_path evaluates I and A
PEAKS = 8  # the highest local peaks of each of |I|, |A_j| that check_path zooms into
SHARP = 1.5  # a peak this many times above the samples two steps either side is zoomed into
ZOOM_STEPS = 64  # golden-section steps of the zoom: a bracket shrinks by 0.618**64 ~ 4e-14
# A peak that the zoom finds this many times above the samples beside it (and above the
# path's median) grows without bound: a pole between the samples (a smooth peak cannot grow
# by more than a few per cent between neighbouring samples of 4097)
POLE_GROWTH = 1e6

FUNCTIONS = (
    "inertia_zz",
    "connection",
    "internal_momentum",
    "phi_dot",
    "internal_momentum_rate",
    "mass_moment",
)


class NumericModel:
    """CasADi functions of a :class:`ShapeDynamics` model (parameters substituted).

    ``NumericModel(model)`` builds them from the SymPy model; :meth:`from_functions` takes
    functions built before (e.g. read back from :mod:`curvedswim.store.model_cache`), and then
    ``model`` is derived only when first asked for.
    """

    def __init__(self, model: ShapeDynamics):
        from .codegen import to_casadi  # here: SymPy's printers, not needed by from_functions

        self.model = model
        self.layout = model.layout
        self.names = tuple(symbol.name for symbol in model.shape)
        n = len(self.names)
        s = ca.SX.sym("s", n)
        s_dot = ca.SX.sym("s_dot", n)
        L = ca.SX.sym("L")
        symbols = dict(zip(model.shape, [s[j] for j in range(n)]))
        inertia = to_casadi(model.evaluate(model.inertia_zz), symbols)
        coupling = ca.vertcat(
            *[to_casadi(model.evaluate(A_j), symbols) for A_j in model.connection]
        )
        self.inertia_zz = ca.Function("inertia_zz", [s], [inertia], ["s"], ["I"])
        self.connection = ca.Function("connection", [s], [coupling], ["s"], ["A"])
        self.internal_momentum = ca.Function(
            "internal_momentum",
            [s, s_dot],
            [ca.dot(coupling, s_dot)],
            ["s", "s_dot"],
            ["alpha_dot"],
        )
        self.phi_dot = ca.Function(
            "phi_dot",
            [s, s_dot, L],
            [(L - ca.dot(coupling, s_dot)) / inertia],
            ["s", "s_dot", "L"],
            ["phi_dot"],
        )
        # d(A . s_dot)/dt = (dA/ds s_dot) . s_dot + A . s_ddot: the torque that holds phi_dot = 0
        s_ddot = ca.SX.sym("s_ddot", n)
        internal_rate = ca.dot(ca.jtimes(coupling, s, s_dot), s_dot) + ca.dot(coupling, s_ddot)
        self.internal_momentum_rate = ca.Function(
            "internal_momentum_rate",
            [s, s_dot, s_ddot],
            [internal_rate],
            ["s", "s_dot", "s_ddot"],
            ["alpha_ddot"],
        )
        self.mass_moment, self.mass_moment_problem = _mass_moment(model, s, symbols)
        self.total_mass = float(model.evaluate(model.total_mass))  # kg
        self.radius = self.layout.surface.radius  # m

    def require_mass_moment(self) -> ca.Function:
        """``mass_moment``, or the LayoutError of the body that has a mass but no centre."""
        if self.mass_moment is None:
            key, problem = self.mass_moment_problem
            raise self.layout.error(key, problem)
        return self.mass_moment

    def check_path(self, gait) -> None:
        """LayoutError naming the time (s) and the shape where I or A stops being finite (or I
        positive) along one period of ``gait`` (a Sequence: its whole duration), before a run.

        I and A are evaluated at PATH_SAMPLES evenly spaced times and at the gait's own times
        (its samples, corners and extremes, as ``check_limits`` looks at them); then each of the
        PEAKS highest sharp local peaks of |I| and |A_j| (SHARP times the samples two steps
        away) is zoomed into by golden section between its neighbouring samples, so that a
        pole crossed between two samples is found too.  A gait
        of CasADi symbols (a sweep's) is checked per value where it is built, not here.  Checked
        once per gait content.
        """
        if getattr(gait, "symbolic", False):
            return
        checked = self.__dict__.setdefault("_checked_paths", set())
        if gait.content_hash in checked:
            return
        times = np.unique(gait._check_times(PATH_SAMPLES))
        labels = ["inertia_zz (I)"] + [f"connection (A[{name}])" for name in self.names]
        values = self._path_values(gait, times)
        bad = ~np.isfinite(values)
        bad[0] |= values[0] <= 0
        if bad.any():
            row, column = np.unravel_index(np.argmax(bad), bad.shape)
            what = "is not positive" if np.isfinite(values[row, column]) else "is not finite"
            raise self._path_error(gait, labels[row], times[column], what)
        self._zoom_peaks(gait, times, values, labels)
        checked.add(gait.content_hash)

    def _path_values(self, gait, times: np.ndarray) -> np.ndarray:
        """I and A (rows, (1 + n, N)) at ``times`` (N,) of the gait."""
        shape = np.atleast_2d(gait(times)[0])
        with np.errstate(all="ignore"):
            inertia = np.asarray(self.inertia_zz(shape), dtype=float).reshape(1, -1)
            coupling = np.asarray(self.connection(shape), dtype=float).reshape(len(self.names), -1)
        return np.vstack([inertia, coupling])

    def _zoom_peaks(self, gait, times, values, labels) -> None:
        """Golden section on each row of |values| (I, A_j at ``times``) between the neighbours of
        its highest local peaks, all at once; LayoutError where one grows by POLE_GROWTH over the
        samples beside it and over the path's median."""
        size = np.abs(values)
        if size.shape[1] < 3:
            return
        rows, peaks = [], []
        for row in range(size.shape[0]):
            line = size[row]
            interior = np.flatnonzero((line[1:-1] >= line[:-2]) & (line[1:-1] >= line[2:])) + 1
            interior = interior[(interior >= 2) & (interior < line.size - 2)]
            # a pole of order p a fraction d <= 1/2 of a step from its nearest sample k makes
            # |v_k| / |v_(k+-2)| >= ((2 - d) / d)^p >= 3; a smooth peak gives ~1: not zoomed
            sharp = line[interior] > SHARP * np.maximum(line[interior - 2], line[interior + 2])
            interior = interior[sharp]
            highest = interior[np.argsort(line[interior])[::-1][:PEAKS]]
            rows += [row] * highest.size
            peaks += highest.tolist()
        if not peaks:
            return
        rows, peaks = np.array(rows), np.array(peaks)
        count = peaks.size
        low, high = times[peaks - 1].copy(), times[peaks + 1].copy()
        beside = np.maximum(size[rows, peaks - 1], size[rows, peaks + 1])
        level = np.maximum(beside, np.median(size, axis=1)[rows])
        ratio = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(ZOOM_STEPS):
            left, right = high - ratio * (high - low), low + ratio * (high - low)
            found = np.abs(self._path_values(gait, np.concatenate([left, right])))
            size_left = found[rows, np.arange(count)]
            size_right = found[rows, count + np.arange(count)]
            for sizes, where in ((size_left, left), (size_right, right)):
                if not np.isfinite(sizes).all():
                    k = int(np.argmax(~np.isfinite(sizes)))
                    raise self._path_error(gait, labels[rows[k]], where[k], "is not finite")
            toward_left = size_left >= size_right
            high = np.where(toward_left, right, high)
            low = np.where(toward_left, low, left)
        middle = 0.5 * (low + high)
        peak = np.abs(self._path_values(gait, middle))[rows, np.arange(count)]
        grown = ~np.isfinite(peak) | (peak > POLE_GROWTH * level) & (peak > 0)
        if grown.any():
            k = int(np.argmax(grown))
            raise self._path_error(
                gait,
                labels[rows[k]],
                middle[k],
                f"grows without bound (a pole: {peak[k]:.3g} here, {level[k]:.3g} beside it)",
            )

    def _path_error(self, gait, label: str, time: float, what: str):
        from .layout_box import describe_point

        shape = np.atleast_1d(np.asarray(gait(float(time))[0], dtype=float))
        return self.layout.error(
            label,
            f"{what} on the gait's path at t = {time:.6g} s "
            f"({describe_point(self.layout, shape)}): the layout's expressions have a pole or "
            "leave their domain there",
        )

    @cached_property
    def model(self) -> ShapeDynamics:
        """The SymPy model (set by the constructor; derived on first use after from_functions)."""
        return self._derive()

    @classmethod
    def from_functions(
        cls,
        layout,
        functions: dict,
        names,
        total_mass: float,
        radius: float,
        derive=None,
        mass_moment_problem=None,
    ) -> "NumericModel":
        """A NumericModel of ``layout`` from its CasADi functions, without SymPy.

        Parameters
        ----------
        layout : Layout
            The layout the functions were built from.
        functions : dict
            name -> casadi.Function, one for each name in ``FUNCTIONS``.
        names : sequence of str
            The shape variables' names, in the layout's order.
        total_mass, radius : float
            kg and m, as the constructor computes them.
        derive : callable, optional
            Returns the ShapeDynamics when ``model`` is first used (default: derive it).
        mass_moment_problem : (key, problem), optional
            Why the layout has no ``mass_moment`` (then ``functions`` lacks it).

        >>> from curvedswim.model.layout import load_layout
        >>> from curvedswim.model.symbolic import ShapeDynamics
        >>> built = NumericModel(ShapeDynamics(load_layout("paper2022")))
        >>> functions = {n: getattr(built, n) for n in FUNCTIONS if getattr(built, n) is not None}
        >>> again = NumericModel.from_functions(built.layout, functions, built.names,
        ...                                     built.total_mass, built.radius,
        ...                                     mass_moment_problem=built.mass_moment_problem)
        >>> float(again.inertia_zz([0.1, 0.2])) == float(built.inertia_zz([0.1, 0.2]))
        True
        """
        missing = [name for name in FUNCTIONS if name not in functions]
        if mass_moment_problem is not None and missing == ["mass_moment"]:
            missing = []  # the layout has none, and says why
        if missing:
            raise ValueError(f"from_functions needs the functions {', '.join(missing)}")
        numeric = cls.__new__(cls)
        numeric.layout = layout
        numeric.names = tuple(names)
        for name in FUNCTIONS:
            setattr(numeric, name, functions.get(name))
        numeric.mass_moment_problem = (
            None if mass_moment_problem is None else tuple(mass_moment_problem)
        )
        numeric.total_mass, numeric.radius = total_mass, radius
        numeric._derive = derive if derive is not None else (lambda: _derived(layout))
        return numeric


def _mass_moment(model, s, symbols) -> tuple:
    """(mass_moment, None), the CasADi function s -> (M_x, M_y) (kg m) of the model's tilt
    well, or (None, (key, problem)) when a body with a mass has no centre."""
    from .codegen import to_casadi
    from .layout_schema import LayoutError

    try:
        M_x, M_y = model.well.mass_moment
    except LayoutError as problem:
        return None, (problem.key, problem.problem)
    moment = ca.vertcat(*(to_casadi(model.evaluate(M), symbols) for M in (M_x, M_y)))
    return ca.Function("mass_moment", [s], [moment], ["s"], ["M"]), None


def _derived(layout) -> "ShapeDynamics":
    """The SymPy model of ``layout``, derived now."""
    from .symbolic import ShapeDynamics

    return ShapeDynamics(layout)
