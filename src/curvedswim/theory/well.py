"""The averaged tilt well of the gravity law "layout", for the averaged theory.

Over one period T the potential U(phi, s) = -g sin(theta_g) (cos(phi) M_x(s) - sin(phi) M_y(s))
(:class:`curvedswim.model.symbolic.LayoutWell`) averages, with phi held, to

    <U>(phi) = -g sin(theta_g) (cos(phi) <M_x> - sin(phi) <M_y>)
             = -g sin(theta_g) |<M>| cos(phi + psi),       psi = atan2(<M_y>, <M_x>),

a well of depth tau_g,eff = g sin(theta_g) |<M>| (kg m^2/s^2) centred at phi = -psi (rad):
the ``full`` law's -tau_g,eff sin(phi - centre).  <M> (kg m) is the mean of the mass moment
over the theory's periodic grid (the trapezoid rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["AveragedWell", "averaged_well"]


@dataclass(frozen=True)
class AveragedWell:
    """-tau_g sin(phi - phi_well): the layout law's well averaged over a period.

    tau_g = g sin(theta_g) |<M>| (kg m^2/s^2), phi_well = phi_well of the law - psi (rad),
    mean_moment = (<M_x>, <M_y>) (kg m) and swing = max_t |M(t) - <M>| / |<M>| (the part
    that averages out)."""

    tau_g: float
    phi_well: float
    mean_moment: tuple
    swing: float
    law = "full"  # its shape: a sine of phi - phi_well
    needs_mass_moment = False

    def torque(self, phi):
        """-tau_g sin(phi - phi_well), kg m^2/s^2, on floats or CasADi expressions."""
        import casadi as ca

        offset = phi - self.phi_well if self.phi_well else phi
        number = isinstance(offset, (int, float))
        return -self.tau_g * (math.sin(offset) if number else ca.sin(offset))


def averaged_well(numeric, gait, t: np.ndarray, potential) -> AveragedWell:
    """The averaged well of the GravityWell ``potential`` (law "layout") for ``gait`` on the
    periodic grid t (s, one period): <M> the grid mean of numeric.mass_moment(s(t))."""
    shape = np.atleast_2d(gait(t)[0])  # (n, N)
    moment = np.asarray(numeric.require_mass_moment()(shape), dtype=float)  # (2, N)
    mean = moment.mean(axis=1)
    size = float(np.hypot(mean[0], mean[1]))
    psi = math.atan2(mean[1], mean[0])
    swing = float(np.max(np.hypot(*(moment - mean[:, None]))) / size) if size else math.inf
    tau_g = potential.gravity * math.sin(potential.theta_g) * size
    return AveragedWell(
        tau_g, float(potential.phi_well) - psi, (float(mean[0]), float(mean[1])), swing
    )
