"""The integration schemes: one registry of self-describing :class:`Scheme` classes.

A scheme steps x' = rhs(x, fraction), the right-hand side at the stage time t + fraction dt
(fraction in [0, 1]: 0, 1/2 and 1 for RK4; 0, 1/3, 2/3, 1/2 and 1 for RK6), so a caller
decides how the stage time is formed (t = (k + fraction) h on the grid, or
t + fraction * length for a partial step).  Each scheme says what the rest of the package
needs to know of it: its order, its stability limit on the negative real axis (the step
check), its default step, whether it can take the stick-slip scheme's event-located steps
(sharp Coulomb), and one line for ``--help``.  Forward Euler and the classical RK4 are
written out (their arithmetic is a contract: runs reproduce to the last bit); any other
explicit scheme is a Butcher tableau, stepped by :func:`tableau_step`.  ``adaptive`` (CVODES,
variable order and step) is listed here too, flagged ``adaptive``: it takes no fixed steps.

A new explicit scheme is one class::

    @register
    class Heun(Scheme):
        name, order, stability_limit = "heun", 2, 2.0
        tableau = exact_tableau(("0", "1"), ((), ("1",)), ("1/2", "1/2"))
        description = "Heun's second-order Runge-Kutta"

after which ``simulate``, ``steady``, ``sweep`` and ``--method heun`` take it.  An unknown name
is an error (:class:`SchemeError`), never a silent default.
"""

from __future__ import annotations

from fractions import Fraction

from ..errors import CurvedswimError
from ..paper import PAPER_EULER_STEP

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_SCHEME",
    "SCHEMES",
    "Scheme",
    "SchemeError",
    "exact_tableau",
    "fixed_step",
    "fixed_step_method",
    "fixed_step_schemes",
    "register",
    "scheme",
    "tableau_step",
]

DEFAULT_DT = 0.01  # s: the default fixed step of every verb (RK4's), and adaptive's output spacing
DEFAULT_SCHEME = "rk4"


class SchemeError(CurvedswimError):
    """An unknown scheme, a scheme that cannot do what is asked, or an ill-formed new one."""


def exact_tableau(c, a, b):
    """(c, A, b) as floats from exact fractions (strings such as "1/3"); A lower triangular,
    row i of length i (an explicit scheme)."""
    return (
        tuple(float(Fraction(value)) for value in c),
        tuple(tuple(float(Fraction(value)) for value in row) for row in a),
        tuple(float(Fraction(value)) for value in b),
    )


def tableau_step(rhs, x, dt, tableau):
    """x after one step of length dt of the explicit Runge-Kutta scheme (c, A, b)."""
    c, a, b = tableau
    stages = []
    for fraction, row in zip(c, a):
        state = x
        for weight, stage in zip(row, stages):
            if weight:
                state = state + (dt * weight) * stage
        stages.append(rhs(state, fraction))
    increment = None
    for weight, stage in zip(b, stages):
        if weight:
            increment = weight * stage if increment is None else increment + weight * stage
    return x + dt * increment


SCHEMES: dict = {}  # name -> the registered Scheme (an instance), in the order registered


class Scheme:
    """An integrator of the body's motion, described by its class attributes.

    Attributes
    ----------
    name : str
        What ``--method`` and the API call it.
    order : int
        The global order of accuracy (error ~ dt^order).
    stability_limit : float
        |lambda dt| on the negative real axis up to which the step of x' = -lambda x stays
        bounded (|R(-lambda dt)| <= 1, R the stability polynomial); the step check refuses a
        dt beyond ``stability_limit / fastest rate``.  0 for an adaptive scheme.
    default_dt : float
        The step (s) a run takes when none is given.
    tableau : (c, A, b) or None
        The Butcher tableau of an explicit Runge-Kutta scheme (floats, A lower triangular);
        None when :meth:`step` is written out.
    events : bool
        Whether it takes steps of any length, so the stick-slip scheme can locate events with
        it (sharp Coulomb friction).
    adaptive : bool
        Variable steps with error control (CVODES): no fixed step, no period map.
    description : str
        One line for ``--help``.
    """

    name: str = ""
    order: int = 0
    stability_limit: float = 0.0
    default_dt: float = DEFAULT_DT
    tableau: tuple | None = None
    events: bool = True
    adaptive: bool = False
    description: str = ""

    def step(self, rhs, x, dt):
        """x after one step of length dt (s) of x' = rhs(x, fraction)."""
        if self.tableau is None:
            raise SchemeError(f"the scheme {self.name} takes no fixed steps")
        return tableau_step(rhs, x, dt, self.tableau)

    @property
    def fractions(self) -> tuple:
        """The distinct stage times t + f dt of a step as the fractions f, in the order the
        step first asks for them."""
        asked = []
        self.step(lambda state, fraction: asked.append(fraction) or state, 0.0, 1.0)
        return tuple(dict.fromkeys(asked))

    def __repr__(self) -> str:
        return f"<scheme {self.name}: order {self.order}>"


def _checked(cls) -> Scheme:
    """An instance of the Scheme class ``cls``, SchemeError if it does not describe itself."""
    where = f"scheme class {cls.__name__}"
    if not (isinstance(cls, type) and issubclass(cls, Scheme)):
        raise SchemeError(f"{where}: a scheme is a subclass of Scheme")
    if not (isinstance(cls.name, str) and cls.name.isidentifier()):
        raise SchemeError(f"{where}: name must be an identifier, not {cls.name!r}")
    if cls.name in SCHEMES:
        raise SchemeError(f"{where}: the scheme {cls.name!r} is already registered")
    if not (cls.description and "\n" not in cls.description):
        raise SchemeError(f"{where}: description must be one line")
    if not (cls.default_dt > 0):
        raise SchemeError(f"{where}: default_dt must be positive (s)")
    if cls.adaptive:
        return cls()
    if not (isinstance(cls.order, int) and cls.order >= 1):
        raise SchemeError(f"{where}: order must be a whole number >= 1")
    if not (cls.stability_limit > 0):
        raise SchemeError(f"{where}: stability_limit must be positive")
    _check_steps(cls, where)
    return cls()


def _check_steps(cls, where: str) -> None:
    """SchemeError unless the fixed-step class ``cls`` has an explicit tableau (c, A, b) of one
    length, A's row i of length i, stage times c in [0, 1], or writes out step()."""
    if cls.tableau is not None:
        c, a, b = cls.tableau
        if not (len(a) == len(b) == len(c) and all(len(row) == i for i, row in enumerate(a))):
            raise SchemeError(
                f"{where}: the tableau is (c, A, b) of one length, A's row i of length i"
            )
        if not all(0.0 <= fraction <= 1.0 for fraction in c):
            raise SchemeError(f"{where}: the stage times c must lie in [0, 1]")
    elif cls.step is Scheme.step:
        raise SchemeError(f"{where}: give a tableau or write out step()")


def register(cls):
    """Class decorator: put an instance of the :class:`Scheme` subclass ``cls`` in
    :data:`SCHEMES` under its name (SchemeError for an ill-formed one or a name taken)."""
    instance = _checked(cls)
    SCHEMES[instance.name] = instance
    return cls


def scheme(name: str, error=SchemeError) -> Scheme:
    """The registered scheme called ``name``; ``error`` (SchemeError by default) naming the
    known schemes for any other name."""
    try:
        return SCHEMES[name]
    except (KeyError, TypeError):
        raise error(
            f"unknown integration method {name!r}: the method must be one of {', '.join(SCHEMES)}"
        ) from None


def fixed_step_method(name: str) -> str:
    """The fixed-step scheme that marches where ``name`` is asked for: ``name`` itself, or the
    default scheme (DEFAULT_SCHEME) in place of an adaptive one, since a period map and an
    orbit take fixed steps; an unknown name is a SchemeError naming the known ones."""
    return DEFAULT_SCHEME if scheme(name).adaptive else name


def fixed_step_schemes() -> tuple:
    """The names of the registered schemes that take fixed steps (all but the adaptive ones)."""
    return tuple(name for name, known in SCHEMES.items() if not known.adaptive)


def fixed_step(rhs, x, dt, method: str):
    """x after one step of length dt (s) of the fixed-step scheme called ``method``
    (SchemeError for an unknown or adaptive one)."""
    chosen = scheme(method)
    if chosen.adaptive:
        raise SchemeError(
            f"{method} takes no fixed steps; the fixed-step methods are "
            f"{', '.join(fixed_step_schemes())}"
        )
    return chosen.step(rhs, x, dt)


@register
class Euler(Scheme):
    name, order, stability_limit = "euler", 1, 2.0
    default_dt = PAPER_EULER_STEP  # s
    tableau = exact_tableau(("0",), ((),), ("1",))
    description = "forward Euler, order 1 (the paper's scheme; default dt 3.1e-4 s)"

    def step(self, rhs, x, dt):
        return x + dt * rhs(x, 0.0)


@register
class RK4(Scheme):
    # R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24: |R| = 1 first at z = -2.7853
    name, order, stability_limit = "rk4", 4, 2.785
    tableau = exact_tableau(
        ("0", "1/2", "1/2", "1"), ((), ("1/2",), ("0", "1/2"), ("0", "0", "1")),
        ("1/6", "1/3", "1/3", "1/6"),
    )  # fmt: skip; for reference: the step is written out
    description = "classical Runge-Kutta, order 4 (default dt 0.01 s)"

    def step(self, rhs, x, dt):
        k1 = rhs(x, 0.0)
        k2 = rhs(x + dt / 2 * k1, 0.5)
        k3 = rhs(x + dt / 2 * k2, 0.5)
        k4 = rhs(x + dt * k3, 1.0)
        return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@register
class RK6(Scheme):
    # Butcher's sixth-order, seven-stage method (J. C. Butcher, 1964; "Numerical Methods for
    # Ordinary Differential Equations", 3rd ed., Sec. 325): rational coefficients, stage times
    # 0, 1/3, 2/3, 1/3, 1/2, 1/2, 1 (the gait at five distinct times per step).
    # R(z) = sum_{j<=6} z^j / j! - z^7 / 2160 (b . A^6 . 1 = -1/2160): |R| = 1 first at
    # z = -2.8561.
    name, order, stability_limit = "rk6", 6, 2.856
    default_dt = 0.1  # s: ~7e-10 rad at 1000 s of the paper's run (benchmarks/simulation_speed.py)
    tableau = exact_tableau(
        ("0", "1/3", "2/3", "1/3", "1/2", "1/2", "1"),
        (
            (),
            ("1/3",),
            ("0", "2/3"),
            ("1/12", "1/3", "-1/12"),
            ("-1/16", "9/8", "-3/16", "-3/8"),
            ("0", "9/8", "-3/8", "-3/4", "1/2"),
            ("9/44", "-9/11", "63/44", "18/11", "0", "-16/11"),
        ),
        ("11/120", "0", "27/40", "27/40", "-4/15", "-4/15", "11/120"),
    )
    description = "Butcher's sixth-order Runge-Kutta (default dt 0.1 s)"


@register
class Adaptive(Scheme):
    # Listed with the fixed-step schemes so --method has one list; simulate hands it to
    # CasADi's CVODES (dynamics.simulate), every other verb refuses it or takes rk4.
    name, adaptive, events = "adaptive", True, False
    description = "CVODES (variable order and step, --rtol/--atol; dt is the output spacing)"
