"""The paper's numbers: the one place the parameters of the paper's robot and runs are written.

SI units.  The gait's period and amplitudes are assumptions: the paper does not state them
(docs/conventions.md, "The paper's parameters and the defaults"); they are chosen so that
|theta_h_ddot| = 0.12 rad/s^2 where theta_h_dot = 0 (the paper's value, SI S7).  Everything
else that defaults to the paper (the run settings of :mod:`curvedswim.scenario`, the gaits of
:mod:`curvedswim.gaits.paper`, the optimizer's problem, the identification) reads them here.
"""

__all__ = [
    "PAPER_AMPLITUDE",
    "PAPER_EULER_STEP",
    "PAPER_PERIOD",
    "PAPER_SPEED_RANGE",
    "PAPER_SYMMETRY_TOLERANCE",
    "PAPER_TAU_C",
    "PAPER_THETA_G",
    "PAPER_V_S",
    "SWEEPABLE_GAIT",
]

PAPER_PERIOD = 10.73  # s, T of the sinusoidal gait (assumed)
PAPER_AMPLITUDE = 0.35  # rad, theta_h's and theta_v's amplitudes, theta_v's centre (assumed)
PAPER_TAU_C = 3.4e-3  # kg m^2/s^2, the Coulomb torque of Fig. 4a
PAPER_V_S = 0.01  # rad/s, the smoothing speed of the atan law
PAPER_THETA_G = 1.2e-4  # rad, the tilt of the equator
PAPER_EULER_STEP = 3.1e-4  # s, the paper's forward-Euler step
PAPER_SPEED_RANGE = (0.035, 0.175)  # rad/s: SI S4, the speeds of the swimmer's experiments
PAPER_SYMMETRY_TOLERANCE = 0.10  # SI S4: runs only when cw and ccw friction differ by < 10 %

# The settings of the paper's sinusoidal gait that a run can vary (a sweep's or a continuation's
# parameter): the phase offset (deg), the period (s), the amplitudes and the vertical centre (rad).
SWEEPABLE_GAIT = ("phase_offset_deg", "period", "amplitude_h", "amplitude_v", "centre_v")
