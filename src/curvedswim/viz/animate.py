"""Animations of a swimmer: the surface, its tracks and its moving masses in 3-D,
beside phi(t) with its cycle average and the loop in shape space (paper Fig. 1a;
Fig. 2d for a sphere and a cylinder side by side).

    from curvedswim.viz.animate import animate_scenario
    from curvedswim.scenario import Scenario

    animate_scenario("paper2022", Scenario(), "swim.gif")                  # 4 cycles, 10 fps
    animate_scenario("paper2022", Scenario(), "fig2d.gif", compare_cylinder=True)  # | cylinder2022
    animate_scenario("paper2022", Scenario(), "tiny.gif", frames=4)       # a test: 4 frames

The body is simulated by :func:`curvedswim.dynamics.simulate.simulate` (RK4, dt = 0.01 s by
default) from t = 0 to ``cycles`` periods of the gait; every frame draws the masses
at their body-frame positions r_i(s(t)) (from ``ShapeDynamics.positions``) turned by
phi(t) about +z, and the tracks (the curves each mass can reach over the layout's
shape box) turned with them.  Time runs ``frames_per_cycle`` frames per period of the
gait (the video plays faster than real time: one 10.73 s period in 2.4 s at 10 fps).

The frame states the environment (friction law and tau_C, tilt theta_g, or "no friction,
no tilt"), draws phi(t) thin under its cycle average phi-bar in bold, phi-bar alone on its
own scale (its drift, about 1 degree a cycle for the paper's robot, is what swims), the loop
in shape space with arrows along its direction and the current shape, a legend for the
tracks and markers, and the net rotation phi(t) - phi(0) in degrees.  The default is
DEFAULT_CYCLES = 4 periods: phi-bar needs one before it starts.

A ``.gif`` is written with Pillow (the still parts of the frame drawn once); a ``.mp4``
needs ``ffmpeg`` on PATH (else an :class:`AnimationError` suggests a ``.gif``).  The file
appears atomically (a temporary file in the same folder, then ``os.replace``).  No pyplot is
used: the figure has its own Agg canvas, so a notebook's backend is left alone, and
:func:`build_animation` gives the figure and the ``FuncAnimation`` for
``animation.to_jshtml()``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..limits import check_size
from ..dynamics.schemes import DEFAULT_DT, DEFAULT_SCHEME
from .scene import (  # the figure, re-exported: the public names of animations
    DPI,
    AnimatedRun,
    AnimationError,
    _count,
    _cycle,
    _positive,
    _scene,
    _Scene,
    build_animation,
    describe_environment,
    position_function,
    snapshot,
    track_curves,
)

Swimmer = AnimatedRun
"""Deprecated: the old name of :class:`AnimatedRun`, kept so that old imports work; it is not
:class:`curvedswim.Swimmer` (the robot), whose name it shares."""

__all__ = [
    "AnimatedRun",
    "AnimationError",
    "FORMATS",
    "Swimmer",
    "animate",
    "animate_scenario",
    "build_animation",
    "check_output",
    "describe_environment",
    "frame_times",
    "position_function",
    "prepare",
    "save_animation",
    "snapshot",
    "track_curves",
]

FORMATS = (".gif", ".mp4")
FRAMES_PER_CYCLE = 24
DEFAULT_CYCLES = 4  # phi-bar needs one cycle; three more show its drift of about 1 deg a cycle
MAX_DEFAULT_FRAMES = 400  # a long run (a Sequence) is shown coarser rather than as a huge file
# -- one simulated swimmer ----------------------------------------------------------------------


def _numeric(model):
    """The NumericModel of a Swimmer (its ``numeric``), a NumericModel (itself), a ShapeDynamics
    (the model of that object), or a Layout, a layout name or path (``Swimmer.from_layout``)."""
    from ..model.layout_schema import Layout
    from ..model.numeric import NumericModel
    from ..swimmer import Swimmer as Robot
    from ..swimmer import SwimmerError
    from ..model.symbolic import ShapeDynamics

    if isinstance(model, NumericModel):
        return model
    if isinstance(model, ShapeDynamics):
        return NumericModel(model)
    if not isinstance(model, (Robot, Layout, str, os.PathLike)):
        raise AnimationError(
            f"expected a Swimmer, a NumericModel, a ShapeDynamics, a Layout or a layout name "
            f"or path, not {model!r}"
        )
    try:
        return Robot.from_layout(model).turning_model("animate")
    except SwimmerError as error:  # a free (so3) layout: no body turning about z to draw
        raise AnimationError(str(error)) from error


def prepare(
    model,
    gait,
    environment=None,
    t_end: float | None = None,
    *,
    method: str = DEFAULT_SCHEME,
    dt: float = DEFAULT_DT,
    phi0: float = 0.0,
    L0: float = 0.0,
    label: str | None = None,
    output_dt: float | None = None,
) -> AnimatedRun:
    """Simulate one swimmer for an animation.

    model: a Swimmer, NumericModel, ShapeDynamics, Layout or layout name/path.  gait: a Gait of
    its shape variables.  environment: an Environment, a function numeric ->
    Environment (so one recipe fits models of different mass), or None (force-free).
    t_end (s): default DEFAULT_CYCLES (4) periods of the gait (a Sequence: all of it).  The run
    keeps samples every ``output_dt`` (default period / 64) for the phi(t) panel.
    """
    from ..dynamics.simulate import simulate

    numeric = _numeric(model)
    gait.check_limits(numeric.layout)  # GaitError: other shape variables, or outside the box
    if callable(environment) and not hasattr(environment, "torque"):
        environment = environment(numeric)
    if environment is None:
        from ..dynamics.environment import Environment

        environment = Environment()
    t_end = _default_end(gait) if t_end is None else _positive(t_end, "t_end (s)")
    output_dt = min(_cycle(gait) / 64, t_end / 32) if output_dt is None else output_dt
    run = simulate(
        numeric, gait, environment, t_end, dt, method=method, phi0=phi0, L0=L0, output_dt=output_dt
    )
    return AnimatedRun(
        label or numeric.layout.name,
        numeric,
        gait,
        run,
        position_function(numeric.model),
        track_curves(numeric.model),
        environment,
    )


def _default_end(gait) -> float:
    """DEFAULT_CYCLES periods of a periodic gait; the whole of a Sequence."""
    from ..gaits import Sequence

    return float(gait.period) if isinstance(gait, Sequence) else DEFAULT_CYCLES * float(gait.period)


def _default_frames(t_end: float, cycle: float, frames_per_cycle) -> int:
    frames = round(_count(frames_per_cycle, "frames_per_cycle") * t_end / cycle) + 1
    return int(min(max(2, frames), MAX_DEFAULT_FRAMES))


def frame_times(t_end: float, frames: int) -> np.ndarray:
    """The times (s) of ``frames`` frames from 0 to t_end, both ends included."""
    frames = _count(frames, "frames")
    return np.linspace(0.0, t_end, frames) if frames > 1 else np.array([0.0])


# -- files ---------------------------------------------------------------------------------------


def check_output(out, fps: int = 10):
    """The matplotlib writer for ``out`` (.gif: Pillow; .mp4: ffmpeg, which must be on PATH).
    Raises AnimationError before any work is done when the file cannot be written."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    fps = _count(fps, "fps")
    suffix = Path(out).suffix.lower()
    if suffix == ".gif":
        return PillowWriter(fps=fps)
    if suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise AnimationError(
                f"cannot write {out}: an .mp4 needs the ffmpeg program on PATH, and it was not "
                "found; write a .gif instead (for example --out swim.gif), which needs only Pillow"
            )
        return FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    raise AnimationError(
        f"cannot write {out}: the animation file must end in "
        f"{' or '.join(FORMATS)}, not {suffix or 'nothing'!r}"
    )


def save_animation(animation, out, fps: int = 10, dpi: int = DPI) -> Path:
    """Write an animation from :func:`build_animation` (or any FuncAnimation) to ``out``
    (.gif or .mp4) atomically; returns the path."""
    return _write(getattr(animation, "scene", None) or animation, out, fps, dpi)


def _write(what, out, fps, dpi) -> Path:
    """Write a _Scene (each frame drawn once, straight into the writer: FuncAnimation.save
    draws every frame twice on a non-interactive canvas) or a FuncAnimation, atomically."""
    writer = check_output(out, fps)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=out.suffix)
    os.close(handle)
    try:
        if isinstance(what, _Scene) and out.suffix.lower() == ".gif":
            _write_gif(what, temporary, fps)
        elif isinstance(what, _Scene):
            with writer.saving(what.figure, temporary, dpi):
                for frame in range(len(what.times)):
                    what.draw(frame)
                    writer.grab_frame()
        else:
            what.save(temporary, writer=writer, dpi=dpi)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(temporary, 0o666 & ~mask)  # mkstemp makes it 0600; give the file the usual mode
        os.replace(temporary, out)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return out


def _write_gif(scene: _Scene, path, fps: int) -> None:
    """The frames of a scene as a looping GIF (what matplotlib's PillowWriter writes, with
    each frame from :meth:`_Scene.image`: the still parts of the frame are drawn once)."""
    from PIL import Image

    frames = []
    for frame in range(len(scene.times)):
        scene.draw(frame)  # the frame's state (a test may interrupt here)
        rgb = Image.fromarray(scene.image(frame)).convert("RGB")
        # max coverage keeps the small saturated areas (the track colours) in the palette,
        # which an adaptive (median cut) palette merges into the curvature map's shades
        frames.append(
            rgb.quantize(256, method=Image.Quantize.MAXCOVERAGE, dither=Image.Dither.NONE)
        )
    frames[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=int(1000 / fps),
        loop=0,
    )


def animate(
    model,
    gait,
    environment,
    t_end: float | None,
    out,
    fps: int = 10,
    frames: int | None = None,
    *,
    compare=None,
    frames_per_cycle: int = FRAMES_PER_CYCLE,
    method: str = DEFAULT_SCHEME,
    dt: float = DEFAULT_DT,
    phi0: float = 0.0,
    L0: float = 0.0,
    dpi: int = DPI,
    curvature: bool = True,
) -> Path:
    """Simulate and animate ``model`` (a Swimmer, NumericModel, ShapeDynamics, Layout or
    layout name/path) driven by ``gait`` in ``environment`` (an Environment, a function
    numeric -> Environment, or None for force-free) from t = 0 to t_end (s; default four
    periods, or all of a Sequence), and write ``out`` (.gif or .mp4).

    compare: other models (one, or a list) shown beside it with the same gait and
    environment, e.g. ``compare="cylinder2022"``.  frames: the number of frames
    (default ``frames_per_cycle`` per period of the gait, at least 2).  Returns the path.
    """
    check_output(out, fps)  # fail before simulating
    t_end = _default_end(gait) if t_end is None else _positive(t_end, "t_end (s)")
    if frames is None:
        frames = _default_frames(t_end, _cycle(gait), frames_per_cycle)
    times = frame_times(t_end, frames)
    others = (
        []
        if compare is None
        else list(compare)
        if isinstance(compare, (list, tuple))
        else [compare]
    )
    swimmers = [
        prepare(entry, gait, environment, t_end, method=method, dt=dt, phi0=phi0, L0=L0)
        for entry in [model, *others]
    ]
    return _write(_scene(swimmers, times, fps, dpi, curvature), out, fps, dpi)


def animate_scenario(
    layout_name,
    scenario=None,
    out="swim.gif",
    cycles: float = DEFAULT_CYCLES,
    fps: int = 10,
    compare_cylinder: bool = False,
    frames: int | None = None,
    *,
    frames_per_cycle: int = FRAMES_PER_CYCLE,
    cylinder: str = "cylinder2022",
    method: str = DEFAULT_SCHEME,
    dt: float = DEFAULT_DT,
    dpi: int = DPI,
    curvature: bool = True,
) -> Path:
    """Animate the run a :class:`~curvedswim.scenario.Scenario` describes on a layout.

    layout_name: a shipped layout name, a path to a layout .toml, a Layout or a Swimmer.
    scenario: the gait (``Scenario.build_gait``), the environment
    (``Scenario.build_environment``) and phi0, L0; default ``Scenario()`` (the paper's gait,
    smoothed Coulomb friction and gravity well).  The scenario's ``method``, ``dt`` and
    ``t_end`` are not used: the run is ``cycles`` periods of the gait, integrated by ``method``
    (RK4) with step dt (s).
    out: the file to write, .gif (Pillow) or .mp4 (needs ffmpeg on PATH).  fps: frames
    per second of the video.  frames: the number of frames (default
    ``frames_per_cycle`` per period, plus one; a test can ask for a few).
    compare_cylinder: put ``cylinder`` (default cylinder2022) beside the layout, with
    the same gait and environment (its own mass in the gravity well), as in the paper's
    Fig. 2d.  Returns the path written.  Raises AnimationError (bad settings, no
    ffmpeg), LayoutError or GaitError (a gait outside a layout's limits).
    """
    from ..scenario import Scenario
    from ..swimmer import Swimmer as Robot

    check_output(out, fps)  # fail before simulating
    cycles = _positive(cycles, "cycles")
    if frames is not None:
        frames = _count(frames, "frames")
        check_size("frames", frames, f"{frames} frames")
    scenario = Scenario() if scenario is None else scenario
    robots = [Robot.from_layout(layout_name)]
    if compare_cylinder:
        if robots[0].layout.surface.kind == "cylinder":
            raise AnimationError(
                f"compare_cylinder puts {cylinder} beside a sphere layout, but "
                f"{robots[0].name} is already on a cylinder"
            )
        robots.append(Robot.from_layout(cylinder))
    gaits = [scenario.build_gait(robot.layout) for robot in robots]
    t_end = cycles * gaits[0].period
    check_size("cycles", cycles, f"an animation of {cycles:g} cycles")
    if frames is None:
        frames = _default_frames(t_end, gaits[0].period, frames_per_cycle)
    runs = [
        prepare(
            robot,
            gait,
            scenario.build_environment,
            t_end,
            method=method,
            dt=dt,
            phi0=scenario.phi0,
            L0=scenario.L0,
        )
        for robot, gait in zip(robots, gaits)
    ]
    return _write(_scene(runs, frame_times(t_end, frames), fps, dpi, curvature), out, fps, dpi)
