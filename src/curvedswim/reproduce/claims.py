"""What the paper reports as results (not inputs), each with where it says so.

The inputs of the reproduction (T, tau_C, theta_g, v_s, the Euler step) are the scenario's
defaults (:mod:`curvedswim.scenario`); the numbers here are the paper's *findings*, which
the summary table sets beside ours (``Reproduction.add(..., paper=...)``).  Claims the paper
makes without a number (omega_i matches omega_g in both directions; the cylinder does not
swim; phi_ss and L_ss have opposite signs) are rows without a ``paper`` value.
"""

from __future__ import annotations

from ..paper import PAPER_EULER_STEP, PAPER_THETA_G

__all__ = ["REPORTED"]

REPORTED = {
    # SI S5: the null gait's envelope at small friction
    "envelope_period": 120.0,  # s, "T_env is about 120 s"
    "theta_g_inferred": PAPER_THETA_G,  # rad, inferred from that envelope
    "s5_tau_c": 0.003,  # kg m^2/s^2, the friction of that experiment
    # SI S6 and Methods: forward Euler
    "euler_relative_error": 1.8,  # %, at the paper's step h = 3.1e-4 s
    "euler_order": 1.0,  # global error O(h)
    "s6_tau_c": 8.6e-3,  # kg m^2/s^2, its square gait's friction
    "s6_tau_g": 4.0e-4,  # kg m^2/s^2, its residual gravity torque
    "s6_steps": (PAPER_EULER_STEP, 6.1e-4),  # s, the two step sizes of panel (a)
    "s6_reference_step": 7.7e-5,  # s, its "truth"
    "s6_closeup_time": 650.0,  # s, the close-up of panel (a)
    # Fig. 4b: the plateau levels off at the cutoff tau_C0 = |alpha_ddot|
    "cutoff_over_alpha_ddot": 1.0,
    # Fig. 5a: the two frictions and the averaging window of phi_ss, L_ss
    "fig5a_tau_c": (2.3e-3, 8.9e-3),  # kg m^2/s^2
    "steady_window": 0.8,  # the last 80 % of the swimming stage
}
