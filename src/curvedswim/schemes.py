"""Fixed-step schemes, written once for every integrator that takes steps.

``rhs(x, fraction)`` is the right-hand side at the stage time t + fraction dt
(fraction 0, 1/2 or 1), so a caller decides how the stage time is formed
(t = (k + fraction) h on the grid, or t + fraction * length for a partial step).
"""

from __future__ import annotations

__all__ = ["fixed_step"]


def fixed_step(rhs, x, dt, method: str):
    """x after one forward-Euler or classical fourth-order Runge-Kutta step of length dt."""
    if method == "euler":
        return x + dt * rhs(x, 0.0)
    k1 = rhs(x, 0.0)
    k2 = rhs(x + dt / 2 * k1, 0.5)
    k3 = rhs(x + dt / 2 * k2, 0.5)
    k4 = rhs(x + dt * k3, 1.0)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
