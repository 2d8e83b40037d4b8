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

__all__ = [
    "AnimatedRun",
    "AnimationError",
    "FORMATS",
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
    (the model of that object), or a Layout, a layout name or path (``Swimmer.from_layout``).
    """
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

    Parameters
    ----------
    model : Swimmer, NumericModel, ShapeDynamics, Layout, str or os.PathLike
        The robot: a Swimmer, its model, a Layout, or a shipped layout name or a path to a
        layout .toml.  It must turn about +z (a planar layout; a free one raises
        AnimationError).
    gait : Gait
        The shape variables s(t) (rad or m, as the layout declares them) of the model.
    environment : Environment, callable or None
        The friction and gravity; a function ``NumericModel -> Environment`` (so one recipe
        fits models of different mass); None: force-free.
    t_end : float, optional
        The end of the run (s), from t = 0; default DEFAULT_CYCLES (4) periods of the gait
        (a Sequence: all of it).
    method : str, optional
        The integration scheme's registered name (default RK4).
    dt : float, optional
        The integration step (s), default 0.01.
    phi0 : float, optional
        The body's heading at t = 0 (rad).
    L0 : float, optional
        The angular momentum about z at t = 0 (kg m^2 / s).
    label : str, optional
        The name shown on the frame; default the layout's name.
    output_dt : float, optional
        The spacing (s) of the samples kept for the phi(t) panel; default the smaller of
        a period / 64 and t_end / 32.

    Returns
    -------
    AnimatedRun
        The models, gait, run (its samples every ``output_dt``), mass positions (m) and
        tracks ((3, M) polylines, m, body frame) the figure draws.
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
    """DEFAULT_CYCLES periods of a periodic gait; the whole of a Sequence (s)."""
    from ..gaits import Sequence

    return float(gait.period) if isinstance(gait, Sequence) else DEFAULT_CYCLES * float(gait.period)


def _default_frames(t_end: float, cycle: float, frames_per_cycle) -> int:
    frames = round(_count(frames_per_cycle, "frames_per_cycle") * t_end / cycle) + 1
    return int(min(max(2, frames), MAX_DEFAULT_FRAMES))


def frame_times(t_end: float, frames: int) -> np.ndarray:
    """The times of the frames of an animation, from 0 to t_end, both ends included.

    Parameters
    ----------
    t_end : float
        The time of the last frame (s).
    frames : int
        The number of frames, at least 1 (one frame: t = 0 only).

    Returns
    -------
    numpy.ndarray
        Shape (frames,): the times (s), evenly spaced.
    """
    frames = _count(frames, "frames")
    return np.linspace(0.0, t_end, frames) if frames > 1 else np.array([0.0])


# -- files ---------------------------------------------------------------------------------------


def check_output(out, fps: int = 10):
    """The matplotlib writer for an animation file, checked before any work is done.

    Parameters
    ----------
    out : str or os.PathLike
        The file to write; its suffix picks the writer (.gif: Pillow; .mp4: ffmpeg, which
        must be on PATH).
    fps : int, optional
        Frames per second of the video (a positive integer).

    Returns
    -------
    matplotlib.animation.AbstractMovieWriter
        A PillowWriter (.gif) or an FFMpegWriter (.mp4, H.264, yuv420p).

    Raises
    ------
    AnimationError
        Another suffix, an .mp4 without ffmpeg on PATH, or a bad ``fps``.
    """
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
    """Write an animation from :func:`build_animation` (or any FuncAnimation) atomically.

    Parameters
    ----------
    animation : matplotlib.animation.FuncAnimation
        What :func:`build_animation` returns (its frames drawn once each), or any
        FuncAnimation.
    out : str or os.PathLike
        The file to write, .gif (Pillow) or .mp4 (needs ffmpeg on PATH).
    fps : int, optional
        Frames per second of the video.
    dpi : int, optional
        Dots per inch of the saved frames (the figure's size is fixed in pixels).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return _write(getattr(animation, "scene", None) or animation, out, fps, dpi)


def _write(what, out, fps, dpi) -> Path:
    """Write a _Scene (each frame drawn once, straight into the writer: FuncAnimation.save
    draws every frame twice on a non-interactive canvas) or a FuncAnimation, atomically.
    """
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
    each frame from :meth:`_Scene.image`: the still parts of the frame are drawn once).
    """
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
    """Simulate a swimmer driven by a gait and write its animation.

    Parameters
    ----------
    model : Swimmer, NumericModel, ShapeDynamics, Layout, str or os.PathLike
        The robot, or a shipped layout name or a path to a layout .toml (planar: it turns
        about +z).
    gait : Gait
        The shape variables s(t) (rad or m, as the layout declares them).
    environment : Environment, callable or None
        The friction and gravity; a function ``NumericModel -> Environment``; None:
        force-free.
    t_end : float or None
        The end of the run (s), from t = 0; None: four periods of the gait (a Sequence: all
        of it).
    out : str or os.PathLike
        The file to write, .gif (Pillow) or .mp4 (needs ffmpeg on PATH).
    fps : int, optional
        Frames per second of the video.
    frames : int, optional
        The number of frames; default ``frames_per_cycle`` per period of the gait, plus
        one (at least 2, at most 400).
    compare : model or list of models, optional
        Other robots shown beside it with the same gait and environment, e.g.
        ``compare="cylinder2022"``.
    frames_per_cycle : int, optional
        Frames per period of the gait when ``frames`` is not given.
    method : str, optional
        The integration scheme's registered name (default RK4).
    dt : float, optional
        The integration step (s).
    phi0 : float, optional
        The body's heading at t = 0 (rad).
    L0 : float, optional
        The angular momentum about z at t = 0 (kg m^2 / s).
    dpi : int, optional
        Dots per inch of the frames (the frame's size is fixed in pixels).
    curvature : bool, optional
        Shade the shape-space panel with the curvature map F (rad per unit of s1 s2).

    Returns
    -------
    pathlib.Path
        The path written.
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

    The scenario's ``method``, ``dt`` and ``t_end`` are not used: the run is ``cycles``
    periods of the gait, integrated by the ``method`` and ``dt`` given here.

    Parameters
    ----------
    layout_name : str, os.PathLike, Layout or Swimmer
        A shipped layout name, a path to a layout .toml, a Layout or a Swimmer.
    scenario : Scenario, optional
        The gait (``Scenario.build_gait``), the environment
        (``Scenario.build_environment``) and phi0 (rad), L0 (kg m^2 / s); default
        ``Scenario()`` (the paper's gait, smoothed Coulomb friction and gravity well).
    out : str or os.PathLike, optional
        The file to write, .gif (Pillow) or .mp4 (needs ffmpeg on PATH).
    cycles : float, optional
        The length of the run, in periods of the gait (default 4).
    fps : int, optional
        Frames per second of the video.
    compare_cylinder : bool, optional
        Put ``cylinder`` beside the layout, with the same gait and environment (its own
        mass in the gravity well), as in the paper's Fig. 2d.
    frames : int, optional
        The number of frames; default ``frames_per_cycle`` per period, plus one (a test
        can ask for a few).
    frames_per_cycle : int, optional
        Frames per period of the gait when ``frames`` is not given.
    cylinder : str, optional
        The layout put beside it by ``compare_cylinder`` (default cylinder2022).
    method : str, optional
        The integration scheme's registered name (default RK4).
    dt : float, optional
        The integration step (s), default 0.01.
    dpi : int, optional
        Dots per inch of the frames (the frame's size is fixed in pixels).
    curvature : bool, optional
        Shade the shape-space panel with the curvature map F (rad per unit of s1 s2).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    AnimationError
        Bad settings, no ffmpeg for an .mp4, or ``compare_cylinder`` on a cylinder layout.
    LayoutError, GaitError
        A bad layout, or a gait outside a layout's limits.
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
