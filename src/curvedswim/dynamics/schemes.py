"""Fixed-step schemes, written once for every integrator that takes steps.

``rhs(x, fraction)`` is the right-hand side at the stage time t + fraction dt
(fraction in [0, 1]: 0, 1/2 and 1 for RK4; 0, 1/3, 2/3, 1/2 and 1 for RK6), so a caller
decides how the stage time is formed (t = (k + fraction) h on the grid, or
t + fraction * length for a partial step).  Forward Euler and the classical RK4 are written
out (their arithmetic is a contract: runs reproduce to the last bit); any other explicit
scheme is a Butcher tableau in :data:`TABLEAUS`, stepped by :func:`tableau_step`.
"""

from __future__ import annotations

from fractions import Fraction

__all__ = [
    "FIXED_STEP_METHODS",
    "ORDER",
    "STABILITY_LIMIT",
    "TABLEAUS",
    "fixed_step",
    "tableau_step",
]


def _tableau(c, a, b):
    """(c, A, b) as floats from exact fractions; A lower triangular, row i of length i."""
    return (
        tuple(float(Fraction(value)) for value in c),
        tuple(tuple(float(Fraction(value)) for value in row) for row in a),
        tuple(float(Fraction(value)) for value in b),
    )


TABLEAUS = {
    # Butcher's sixth-order, seven-stage method (J. C. Butcher, 1964; "Numerical Methods for
    # Ordinary Differential Equations", 3rd ed., Sec. 325): rational coefficients, stage times
    # 0, 1/3, 2/3, 1/3, 1/2, 1/2, 1 (the gait at five distinct times per step).
    "rk6": _tableau(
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
    ),
}
FIXED_STEP_METHODS = ("euler", "rk4", *TABLEAUS)
ORDER = {"euler": 1, "rk4": 4, "rk6": 6}
# |lambda h| on the negative real axis up to which |R(lambda h)| <= 1, R the stability
# polynomial.  rk6: R(z) = sum_{j<=6} z^j / j! - z^7 / 2160 (b . A^6 . 1 = -1/2160), whose
# first crossing of |R| = 1 is at z = -2.8561 (tests/test_simulate.py recomputes it).
STABILITY_LIMIT = {"euler": 2.0, "rk4": 2.785, "rk6": 2.856}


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


def fixed_step(rhs, x, dt, method: str):
    """x after one step of length dt: forward Euler, classical RK4 or a scheme of TABLEAUS."""
    if method == "euler":
        return x + dt * rhs(x, 0.0)
    if method in TABLEAUS:
        return tableau_step(rhs, x, dt, TABLEAUS[method])
    k1 = rhs(x, 0.0)
    k2 = rhs(x + dt / 2 * k1, 0.5)
    k3 = rhs(x + dt / 2 * k2, 0.5)
    k4 = rhs(x + dt * k3, 1.0)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
