"""Beyond the paper: which curvature the swimmer feels (``surfaces``).

The paper credits the sphere's swimming to its curvature and the cylinder's failure to its
flatness.  The boom-constrained body turns about its axis only, with

    L = I(s) phi_dot + A(s) . s_dot,   I = I_track + sum_i m_i rho_i^2,   A_j = sum_i m_i rho_i^2
    d lambda_i / d s_j,

so only the masses' distances rho from the axis enter (kg m^2 for I and A).  On the paper's
robot transplanted to a surface of revolution (the layouts paper2022, cylinder2022, cone2022,
torus2022, torus2022_inner, catenoid2022, disc2022; docs/layouts.md) the horizontal motors
stay on the robot's circle u = u0 (rho = rho0, so A_h = 2 m_h rho0^2 is constant, A_v = 0) and
the vertical motors move an arc length s = +-R theta_v along the profile.  The curvature is
F = -A_h (dI/d theta_v) / I^2 (rad per rad^2), and with rho^2(s) = rho0^2 (1 + 2 (rho'/rho0) s
+ chi s^2 + ...) the first-order terms of the two vertical motors cancel:

    I(theta_v) = rho0^2 (M + 2 m_v chi R^2 theta_v^2 + ...),   M = m_track + 2 m_h + 2 m_v,
    chi = (1 / (2 rho^2)) d^2(rho^2)/ds^2 = (rho'/rho)^2 - K   (1/m^2, ' = d/ds at u0),

because rho'' = -K rho on a surface of revolution (K its Gaussian curvature, 1/m^2).  rho0
cancels: to this order the phase per cycle depends on the surface only through chi R^2.  K
alone decides it only where the robot's circle is an extremum of rho (rho' = 0: the sphere's
equator, the tori's equators, the catenoid's waist); the cone and the disc (K = 0) swim through
rho'^2, the tilt of the track against the axis.

:func:`profile` gives each layout's profile curve and robot's circle, :func:`gaussian_curvature`
K from it by the standard formula (SymPy, the layout's own rho(u), z(u)), :func:`chi` the
predictor, :func:`quadratic_phase` the phase of the truncated I(theta_v) above (NumPy), and
:func:`surfaces` the figure: omega_g T per surface (theory and one force-free RK4 cycle), and
omega_g T against K R^2 and against chi R^2.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..dynamics.environment import Environment
from ..files import new_figure
from ..dynamics.simulate import simulate
from ..swimmer import Swimmer
from ..theory.averaged import Theory
from .core import Reproduction

__all__ = ["SURFACES", "chi", "gaussian_curvature", "profile", "quadratic_phase", "surfaces"]

# (label, shipped layout): the paper's robot on each surface, in the figure's order
SURFACES = (
    ("sphere", "paper2022"),
    ("cylinder", "cylinder2022"),
    ("cone", "cone2022"),
    ("torus, outer", "torus2022"),
    ("torus, inner", "torus2022_inner"),
    ("catenoid", "catenoid2022"),
    ("disc", "disc2022"),
)
STEPS_PER_CYCLE = 4096  # RK4 steps of the force-free cycle
THEORY_SAMPLES = 2048  # of the theory's periodic grid
CURVE_POINTS = 121  # of the quadratic-order curve over chi R^2


def profile(layout) -> tuple:
    """(u, rho(u), z(u), u0): the layout's profile curve as SymPy expressions of the Symbol u
    with its parameters' values (m), and u0, the profile coordinate of the robot's circle (of
    the masses whose place on the profile does not depend on the shape).  A sphere is
    rho = R cos u, z = R sin u (u the latitude, rad), a cylinder rho = R, z = u (the height,
    m)."""
    kind = layout.surface.kind
    values = layout.values
    if kind == "revolution":
        u, rho, z = layout.profile_curve
        key = "profile"
    else:
        u = sp.Symbol("u")
        R = layout.radius
        rho, z, key = {
            "sphere": (R * sp.cos(u), R * sp.sin(u), "latitude"),
            "cylinder": (R, u, "height"),
        }[kind]
    shape = set(layout.shape_symbols)
    fixed = {
        float(sp.sympify(mass.coordinates[key]).subs(values))
        for mass in layout.masses
        if key in mass.coordinates and not sp.sympify(mass.coordinates[key]).free_symbols & shape
    }
    if len(fixed) != 1:
        raise ValueError(
            f"{layout.name}: the masses fixed on the profile are at {fixed}, not one u0"
        )
    return u, sp.sympify(rho).subs(values), sp.sympify(z).subs(values), fixed.pop()


def gaussian_curvature(layout) -> float:
    """K (1/m^2) of the layout's surface at the robot's circle, by the formula for a surface of
    revolution of any profile parametrisation (rho(u), z(u)):
    K = z' (rho' z'' - rho'' z') / (rho (rho'^2 + z'^2)^2), ' = d/du."""
    u, rho, z, u0 = profile(layout)
    r1, z1 = sp.diff(rho, u), sp.diff(z, u)
    r2, z2 = sp.diff(r1, u), sp.diff(z1, u)
    K = z1 * (r1 * z2 - r2 * z1) / (rho * (r1**2 + z1**2) ** 2)
    return float(K.subs(u, u0))


def chi(layout) -> float:
    """chi = (1 / (2 rho^2)) d^2(rho^2)/ds^2 (1/m^2) at the robot's circle, s the arc length
    along the profile (d/ds = |gamma'(u)|^-1 d/du): the relative curvature of rho^2 along the
    vertical track, the quantity that sets the phase (the module's docstring)."""
    u, rho, z, u0 = profile(layout)
    speed = sp.sqrt(sp.diff(rho, u) ** 2 + sp.diff(z, u) ** 2)
    second = sp.diff(sp.diff(rho**2, u) / speed, u) / speed
    return float((second / (2 * rho**2)).subs(u, u0))


def quadratic_phase(layout, gait, chi_R2, samples: int = THEORY_SAMPLES) -> np.ndarray:
    """The phase per cycle (rad) of the gait with I truncated at second order in the track,
    I = rho0^2 (M + 2 m_v chi R^2 theta_v^2) and A_h = 2 m_h rho0^2 (rho0 cancels):
    -int_0^T A_h theta_h_dot / I dt on a periodic grid of ``samples``, for each value of
    ``chi_R2`` (dimensionless, an array of shape (N,)); masses m_v, m_h, m_track (kg) from
    the layout's parameters."""
    values = {str(symbol): value for symbol, value in layout.values.items()}
    m_v, m_h, m_track = values["m_v"], values["m_h"], values["m_track"]
    M = m_track + 2 * m_h + 2 * m_v
    t = np.arange(samples) * gait.period / samples
    (theta_h, theta_v), (theta_h_dot, _), _ = gait(t)
    x = np.asarray(chi_R2, dtype=float)[:, None]
    rate = -2 * m_h * theta_h_dot / (M + 2 * m_v * x * theta_v**2)
    return rate.mean(axis=1) * gait.period


def _study(r: Reproduction) -> dict:
    """Per surface: K, chi, omega_g T (theory) and phi after one force-free RK4 cycle."""
    rows = {key: [] for key in ("label", "layout", "K", "chi", "theory", "simulation")}
    for label, name in SURFACES:
        swimmer = Swimmer.from_layout(name)
        numeric = swimmer.numeric
        gait = r.scenario.build_gait(swimmer.layout)
        T = gait.period
        theory = Theory(numeric, gait, Environment(), samples=THEORY_SAMPLES).omega_g * T
        run = simulate(numeric, gait, Environment(), T, T / STEPS_PER_CYCLE, "rk4", samples="end")
        rows["label"].append(label)
        rows["layout"].append(name)
        rows["K"].append(gaussian_curvature(swimmer.layout))
        rows["chi"].append(chi(swimmer.layout))
        rows["theory"].append(theory)
        rows["simulation"].append(float(run.phi[-1]))
    rows["gait"] = r.scenario.build_gait(r.swimmers["sphere"].layout)
    return rows


def surfaces(r: Reproduction):
    """(a) omega_g T of the paper's gait (phi_d = 90 deg) per surface, theory bars with the
    force-free cycle's phi(T); (b) omega_g T against K R^2: no function of K; (c) against
    chi R^2, on the quadratic-order curve."""
    data = r.study("surfaces", _study)
    sphere_layout = r.swimmers["sphere"].layout
    R = sphere_layout.surface.radius  # m
    labels = data["label"]
    K_R2 = np.array(data["K"]) * R**2
    chi_R2 = np.array(data["chi"]) * R**2
    theory = np.array(data["theory"])
    simulated = np.array(data["simulation"])
    x = np.linspace(-1.2, 1.2, CURVE_POINTS)
    curve = quadratic_phase(sphere_layout, data["gait"], x)
    quadratic = quadratic_phase(sphere_layout, data["gait"], chi_R2)

    figure, (bars, against_K, against_chi) = new_figure(
        1, 3, figsize=(14.5, 4.9), gridspec_kw={"width_ratios": [1.1, 1, 1]}
    )
    figure.set_layout_engine("constrained")
    colors = [f"C{i}" for i in range(len(labels))]
    positions = -np.arange(len(labels))  # the first surface on top
    bars.barh(positions, theory, color=colors, height=0.7, label=r"theory $\omega_g T$")
    bars.plot(simulated, positions, "kx", ms=8, mew=1.6, label=r"force-free cycle, $\phi(T)$")
    bars.axvline(0, color="0.3", lw=0.8)
    bars.set_yticks(positions, [f"{name}, $KR^2 = {k:+.2g}$" for name, k in zip(labels, K_R2)])
    bars.set_xlabel(r"$\omega_g T$ (rad per cycle)")
    bars.set_title(r"(a) the paper's gait ($\varphi_d = 90^\circ$) on seven surfaces", fontsize=10)
    bars.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2)
    for axis, values, title in (
        (against_K, K_R2, r"(b) against the Gaussian curvature $K$: no function of it"),
        (against_chi, chi_R2, r"(c) against $\chi = (\rho'/\rho)^2 - K$: sign and size"),
    ):
        axis.axhline(0, color="0.7", lw=0.6)
        axis.axvline(0, color="0.7", lw=0.6)
        for value, phase, color, label in zip(values, theory, colors, labels):
            axis.plot(value, phase, "o", color=color, ms=8, label=label)
        axis.set_ylabel(r"$\omega_g T$ (rad per cycle)")
        axis.set_title(title, fontsize=10)
        axis.set_xlim(-1.3, 1.3)
    against_chi.plot(
        x,
        curve,
        "k-",
        lw=1,
        zorder=0,
        label="$I$ to order $\\theta_v^2$\n(exact for\ncone, catenoid, disc)",
    )
    against_K.set_xlabel(r"$K R^2$ at the robot's circle")
    against_chi.set_xlabel(
        r"$\chi R^2$, $\chi = \frac{1}{2\rho^2}\frac{d^2\rho^2}{ds^2}$ at the robot's circle"
    )
    against_chi.sharey(against_K)
    against_chi.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    r.save(figure, "surfaces")
    r.write_data(
        "surfaces",
        "omega_g T of the paper's robot on seven surfaces of revolution against K and chi",
        {
            "gait": "sinusoid",
            "phi_d [deg]": r.scenario.phase_offset_deg,
            "T [s]": r.scenario.period,
            "R [m]": R,
            "theory samples": THEORY_SAMPLES,
            "RK4 steps per cycle": STEPS_PER_CYCLE,
        },
        {
            "surface": labels,
            "layout": data["layout"],
            "K [1/m^2]": data["K"],
            "chi [1/m^2]": data["chi"],
            "K R^2": K_R2,
            "chi R^2": chi_R2,
            "omega_g T [rad]": theory,
            "phi(T) force-free [rad]": simulated,
            "omega_g T to order theta_v^2 [rad]": quadratic,
        },
    )
    cone, sphere = labels.index("cone"), labels.index("sphere")
    catenoid, disc = labels.index("catenoid"), labels.index("disc")
    r.add("omega_g T on the cone (K = 0)", theory[cone], "rad", "formula")
    r.add("omega_g T on the cone, one force-free cycle", simulated[cone], "rad", "simulation")
    r.add(
        "omega_g T on the cone / on the sphere",
        theory[cone] / theory[sphere],
        "",
        "formula",
        note="opposite sign: chi > 0 on the cone, chi = -K < 0 on the sphere",
    )
    r.add(
        "omega_g T on the catenoid (K = -1/R^2) minus the disc's (K = 0)",
        theory[catenoid] - theory[disc],
        "rad",
        "formula",
        note="equal rho^2 along both tracks: the same I(theta_v)",
    )
