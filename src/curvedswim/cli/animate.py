"""A 3-D animation of the swimmer, with phi(t) and the shape loop (``curvedswim animate``).

Draw the surface, the tracks and the moving masses turned by the body's phi(t), with phi(t) under
its cycle average, the cycle average alone, the shape-space loop with its direction, the
environment and the net rotation in degrees. GIF (Pillow) or MP4 (only when ffmpeg is installed).
"""

from __future__ import annotations

from pathlib import Path

from .common import add_scenario_flags, finite_float, output_path, scenario_from, verb_parser

DEFAULT_CYCLES = 4  # curvedswim.viz.animate.DEFAULT_CYCLES (not imported: --help stays quick)


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__)
    add_scenario_flags(parser, ("gait", "environment", "integrator", "start"))
    parser.add_argument(
        "--out", type=output_path, default=Path("swim.gif"), metavar="F", help=".gif or .mp4"
    )
    parser.add_argument(
        "--cycles",
        type=finite_float,
        default=float(DEFAULT_CYCLES),
        help=f"gait periods to show (default {DEFAULT_CYCLES}: the cycle average needs one, "
        "and its net drift shows over the others)",
    )
    parser.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    parser.add_argument(
        "--compare-cylinder",
        action="store_true",
        help="the cylinder beside the layout, as in the paper's Fig. 2d",
    )
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..viz.animate import animate_scenario

    scenario = scenario_from(options)
    path = animate_scenario(
        options.layout,
        scenario,
        options.out,
        cycles=options.cycles,
        fps=options.fps,
        compare_cylinder=options.compare_cylinder,
        method=scenario.method,
        dt=scenario.dt,
    )
    print(path)
    return 0
