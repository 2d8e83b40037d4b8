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
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca

if TYPE_CHECKING:  # the SymPy model is imported only where it is derived
    from .symbolic import ShapeDynamics

__all__ = ["NumericModel"]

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
    functions built before (e.g. read back from :mod:`curvedswim.model_cache`), and then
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

        >>> from curvedswim.layout import load_layout
        >>> from curvedswim.symbolic import ShapeDynamics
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
    from .layout import LayoutError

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
