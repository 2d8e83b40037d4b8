"""Fit friction and tilt to recorded trajectories (``curvedswim identify``).

From a recording (CSV with a header: t, phi, and the shape columns): --decay, the Coulomb friction
from a free decay with the shape held (SI S4); --envelope, theta_g from the envelope period of a
null-gait run (SI S5); --fit, a joint least-squares fit of tau_C and theta_g (and --parameters) over
the full model, with 95% intervals.
"""

from __future__ import annotations

from pathlib import Path

from .common import finite_float, print_json, verb_parser


def add_parser(commands):
    from ..paper import PAPER_PERIOD, PAPER_V_S

    parser = verb_parser(commands, __name__, __doc__)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--decay", type=Path, metavar="CSV", help="a free decay: t, theta_h, theta_v, phi"
    )
    mode.add_argument(
        "--envelope", type=Path, metavar="CSV", help="a null-gait run: t, theta_h, theta_v, phi"
    )
    mode.add_argument(
        "--fit", type=Path, metavar="CSV", help="any recorded run: t, theta_h, theta_v, phi"
    )
    parser.add_argument(
        "--period",
        type=finite_float,
        default=PAPER_PERIOD,
        help=f"--envelope: the gait period, s (default {PAPER_PERIOD})",
    )
    parser.add_argument(
        "--parameters",
        default="tau_c,theta_g,phi0",
        help="--fit: what to fit, from tau_c, theta_g, v_s, I_track, phi0, L0, phi_well",
    )
    parser.add_argument(
        "--v-s",
        type=finite_float,
        default=PAPER_V_S,
        help=f"--fit: the smoothing speed, rad/s (default {PAPER_V_S})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(options) -> int:
    from .. import identify
    from ..swimmer import Swimmer

    numeric = Swimmer.from_layout(options.layout).turning_model("identify")
    if options.decay is not None:
        result = identify.decay_from_recording(numeric, identify.read_recording(options.decay))
    elif options.envelope is not None:
        result = identify.envelope_from_recording(
            numeric, identify.read_recording(options.envelope), options.period
        )
    else:
        parameters = tuple(name.strip() for name in options.parameters.split(",") if name.strip())
        result = identify.fit_trajectory(
            numeric, identify.read_recording(options.fit), fit=parameters, v_s=options.v_s
        )
    if options.json:
        print_json(result.summary())
    else:
        print(result)
    return 0
