"""Animations of a swimmer: the surface, its tracks and its moving masses in 3-D,
beside phi(t) with its cycle average and the loop in shape space (paper Fig. 1a;
Fig. 2d for a sphere and a cylinder side by side).

    from curvedswim.animate import animate_scenario
    from curvedswim.scenario import Scenario

    animate_scenario("paper2022", Scenario(), "swim.gif")                  # 2 cycles, 10 fps
    animate_scenario("paper2022", Scenario(), "fig2d.gif", compare_cylinder=True)  # | cylinder2022
    animate_scenario("paper2022", Scenario(), "tiny.gif", frames=4)       # a test: 4 frames

The body is simulated by :func:`curvedswim.simulate.simulate` (RK4, dt = 0.01 s by
default) from t = 0 to ``cycles`` periods of the gait; every frame draws the masses
at their body-frame positions r_i(s(t)) (from ``ShapeDynamics.positions``) turned by
phi(t) about +z, and the tracks (the curves each mass can reach over the layout's
shape box) turned with them.  Time runs ``frames_per_cycle`` frames per period of the
gait (the video plays faster than real time: one 10.73 s period in 2.4 s at 10 fps).

A ``.gif`` is written with Pillow; a ``.mp4`` needs ``ffmpeg`` on PATH (else an
:class:`AnimationError` suggests a ``.gif``).  The file appears atomically (a
temporary file in the same folder, then ``os.replace``).  No pyplot is used: the
figure has its own Agg canvas, so a notebook's backend is left alone, and
:func:`build_animation` gives the figure and the ``FuncAnimation`` for
``animation.to_jshtml()``.
"""

from __future__ import annotations

import math
import numbers
import os
import shutil
import tempfile
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np

from .limits import check_size

__all__ = ["AnimatedRun", "AnimationError", "FORMATS", "Swimmer", "animate", "animate_scenario", "build_animation",
           "check_output", "frame_times", "position_function", "prepare", "save_animation", "snapshot",
           "track_curves"]

FORMATS = (".gif", ".mp4")
DPI = 80
FRAMES_PER_CYCLE = 24
MAX_DEFAULT_FRAMES = 400  # a long run (a Sequence) is shown coarser rather than as a huge file
TRACK_POINTS = 48  # samples along each track edge
MASS_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink",
                "tab:olive", "tab:cyan", "tab:gray")
SWIMMER_COLOURS = ("k", "tab:orange", "tab:purple", "tab:green")


class AnimationError(ValueError):
    """An animation that cannot be made (bad output name or settings, no ffmpeg for .mp4)."""


# -- geometry ------------------------------------------------------------------------------------


def position_function(model):
    """r(s) of every mass of a ShapeDynamics model, parameters substituted, as a NumPy
    function: s of shape (n,) or (n, N) -> array (masses, 3) or (masses, 3, N), in m."""
    import sympy as sp

    symbols = model.shape
    components = [[sp.lambdify(symbols, model.evaluate(entry), "numpy") for entry in position]
                  for position in model.positions.values()]

    def positions(s):
        s = np.asarray(s, dtype=float)
        shape = s.shape[1:]
        return np.array([[np.broadcast_to(np.asarray(function(*s), dtype=float), shape) for function in mass]
                         for mass in components])

    return positions


def track_curves(model, points: int = TRACK_POINTS) -> dict:
    """The tracks: for each mass (by name) a list of polylines, arrays (3, M) in the body
    frame (m), tracing where the mass can go over the layout's shape box.

    A mass that depends on one shape variable gets one curve (that variable from its
    min to its max); one that depends on k >= 2 variables gets the images of the k-box's
    edges; one that depends on none is a single point.  The other variables sit at the
    centre of their range (the mass does not depend on them).
    """
    layout = model.layout
    lower, upper = layout.lower, layout.upper
    centre = (lower + upper) / 2
    positions = position_function(model)
    curves = {}
    for index, (name, position) in enumerate(model.positions.items()):
        free = [j for j, symbol in enumerate(model.shape) if symbol in model.evaluate(position).free_symbols]
        if not free:
            curves[name] = [positions(centre)[index][:, None]]
            continue
        edges = []
        for j in free:
            others = [k for k in free if k != j]
            for corner in product(*[(lower[k], upper[k]) for k in others]):
                s = np.repeat(centre[:, None], points, axis=1)
                s[j] = np.linspace(lower[j], upper[j], points)
                for k, value in zip(others, corner):
                    s[k] = value
                edges.append(positions(s)[index])
        curves[name] = edges
    return curves


def _turn(phi: float, points: np.ndarray) -> np.ndarray:
    """R_z(phi) applied to points of shape (3, ...)."""
    c, s = math.cos(phi), math.sin(phi)
    x, y, z = points[0], points[1], points[2]
    return np.array([c * x - s * y, s * x + c * y, z])


# -- one simulated swimmer ----------------------------------------------------------------------


@dataclass
class AnimatedRun:
    """What an animation needs of one robot: its models, gait, run and geometry
    (:func:`prepare` makes it; the robot itself is a :class:`curvedswim.Swimmer`)."""

    label: str
    numeric: object  # NumericModel
    gait: object  # Gait
    run: object  # Trajectory
    positions: object  # s -> (masses, 3[, N]) body frame, m
    tracks: dict  # mass name -> list of (3, M) body-frame polylines, m

    @property
    def layout(self):
        return self.numeric.layout

    def phi_at(self, t) -> np.ndarray:
        """phi (rad) at times t, interpolated linearly between the run's samples."""
        return np.interp(t, self.run.t, self.run.phi)


Swimmer = AnimatedRun
"""Deprecated: the old name of :class:`AnimatedRun`, kept so that old imports work; it is not
:class:`curvedswim.Swimmer` (the robot), whose name it shares."""


def _numeric(model):
    """The NumericModel of a Swimmer (its ``numeric``), a NumericModel (itself), a ShapeDynamics
    (the model of that object), or a Layout, a layout name or path (``Swimmer.from_layout``)."""
    from .layout import Layout
    from .numeric import NumericModel
    from .swimmer import Swimmer as Robot
    from .swimmer import SwimmerError
    from .symbolic import ShapeDynamics

    if isinstance(model, NumericModel):
        return model
    if isinstance(model, ShapeDynamics):
        return NumericModel(model)
    if not isinstance(model, (Robot, Layout, str, os.PathLike)):
        raise AnimationError(f"expected a Swimmer, a NumericModel, a ShapeDynamics, a Layout or a layout name "
                             f"or path, not {model!r}")
    try:
        return Robot.from_layout(model).turning_model("animate")
    except SwimmerError as error:  # a free (so3) layout: no body turning about z to draw
        raise AnimationError(str(error)) from error


def prepare(model, gait, environment=None, t_end: float | None = None, *, method: str = "rk4", dt: float = 0.01,
            phi0: float = 0.0, L0: float = 0.0, label: str | None = None,
            output_dt: float | None = None) -> AnimatedRun:
    """Simulate one swimmer for an animation.

    model: a Swimmer, NumericModel, ShapeDynamics, Layout or layout name/path.  gait: a Gait of
    its shape variables.  environment: an Environment, a function numeric ->
    Environment (so one recipe fits models of different mass), or None (force-free).
    t_end (s): default two periods of the gait (a Sequence: all of it).  The run keeps samples every
    ``output_dt`` (default period / 64) for the phi(t) panel.
    """
    from .simulate import simulate

    numeric = _numeric(model)
    gait.check_limits(numeric.layout)  # GaitError: other shape variables, or outside the box
    if callable(environment) and not hasattr(environment, "torque"):
        environment = environment(numeric)
    if environment is None:
        from .environment import Environment

        environment = Environment()
    t_end = _default_end(gait) if t_end is None else _positive(t_end, "t_end (s)")
    output_dt = min(_cycle(gait) / 64, t_end / 32) if output_dt is None else output_dt
    run = simulate(numeric, gait, environment, t_end, dt, method=method, phi0=phi0, L0=L0, output_dt=output_dt)
    return AnimatedRun(label or numeric.layout.name, numeric, gait, run, position_function(numeric.model),
                       track_curves(numeric.model))


def _cycle(gait) -> float:
    """One stroke cycle of the gait (s): its period, or a Sequence's shortest period."""
    return float(getattr(gait, "cycle_period", gait.period))


def _default_end(gait) -> float:
    """Two periods of a periodic gait; the whole of a Sequence."""
    from .gaits import Sequence

    return float(gait.period) if isinstance(gait, Sequence) else 2.0 * float(gait.period)


def _default_frames(t_end: float, cycle: float, frames_per_cycle) -> int:
    frames = round(_count(frames_per_cycle, "frames_per_cycle") * t_end / cycle) + 1
    return int(min(max(2, frames), MAX_DEFAULT_FRAMES))


def _positive(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise AnimationError(f"{what} must be a positive number, not {value!r}")
    return float(value)


def _count(value, what: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise AnimationError(f"{what} must be an integer of at least {minimum}, not {value!r}")
    return int(value)


def frame_times(t_end: float, frames: int) -> np.ndarray:
    """The times (s) of ``frames`` frames from 0 to t_end, both ends included."""
    frames = _count(frames, "frames")
    return np.linspace(0.0, t_end, frames) if frames > 1 else np.array([0.0])


# -- the figure ----------------------------------------------------------------------------------


def _surface(axis, layout, tracks):
    """A wireframe of the layout's surface; returns the z range drawn (m)."""
    R = layout.surface.radius
    if layout.surface.kind == "sphere":
        longitude, latitude = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(-np.pi / 2, np.pi / 2, 13))
        x, y, z = R * np.cos(latitude) * np.cos(longitude), R * np.cos(latitude) * np.sin(longitude), R * np.sin(latitude)
        low, high = -R, R
    else:
        heights = np.concatenate([curve[2] for curves in tracks.values() for curve in curves])
        low, high = float(heights.min()), float(heights.max())
        pad = max(0.25 * (high - low), 0.25 * R)
        low, high = low - pad, high + pad
        angle, z = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(low, high, 7))
        x, y = R * np.cos(angle), R * np.sin(angle)
    axis.plot_wireframe(x, y, z, color="0.78", linewidth=0.4)
    axis.plot([0, 0], [0, 0], [low, high], color="0.55", lw=0.8, ls=":")  # the symmetry axis +z
    axis.plot([R * 1.12], [0], [0], marker="x", color="0.45", ms=5)  # phi = 0 in the lab
    return low, high


def _latex(name: str) -> str:
    head, _, tail = name.partition("_")
    greek = {"theta": r"\theta", "phi": r"\phi", "alpha": r"\alpha", "beta": r"\beta"}.get(head, head)
    return f"${greek}_{{{tail}}}$" if tail else f"${greek}$"


class _Scene:
    """The artists of one animation and how to move them to time t."""

    def __init__(self, swimmers, times, dpi, curvature, elevation, azimuth):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.gridspec import GridSpec

        import mpl_toolkits.mplot3d  # noqa: F401 - registers the 3d projection

        self.swimmers, self.times = swimmers, times
        count = len(swimmers)
        width, height = 320 * count + 320, 304  # pixels, even (yuv420p video needs that)
        self.figure = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        FigureCanvasAgg(self.figure)
        grid = GridSpec(2, count + 1, figure=self.figure, width_ratios=[1.0] * count + [1.0],
                        left=0.01, right=0.97, bottom=0.13, top=0.9, wspace=0.28, hspace=0.55)
        self.bodies = []
        for index, swimmer in enumerate(swimmers):
            axis = self.figure.add_subplot(grid[:, index], projection="3d")
            self.bodies.append(self._body(axis, swimmer, elevation, azimuth))
        self._phi_panel(self.figure.add_subplot(grid[0, count]))
        self._shape_panel(self.figure.add_subplot(grid[1, count]), curvature)
        self.clock = self.figure.text(0.01, 0.015, "", fontsize=8, va="bottom", family="monospace")

    def _body(self, axis, swimmer, elevation, azimuth):
        layout = swimmer.layout
        R = layout.surface.radius
        low, high = _surface(axis, layout, swimmer.tracks)
        axis.set_xlim(-R, R), axis.set_ylim(-R, R), axis.set_zlim(low, high)
        axis.set_box_aspect((2 * R, 2 * R, high - low), zoom=1.45 if layout.surface.kind == "sphere" else 1.2)
        axis.view_init(elev=elevation, azim=azimuth)
        axis.set_axis_off()
        axis.set_title(f"{swimmer.label} ({layout.surface.kind})", fontsize=9, pad=0)
        boom, = axis.plot([], [], [], color="0.3", lw=1.2)
        tracks, masses = [], []
        for index, (name, curves) in enumerate(swimmer.tracks.items()):
            colour = MASS_COLOURS[index % len(MASS_COLOURS)]
            tracks.append([axis.plot([], [], [], color=colour, lw=1.8, alpha=0.8)[0] for _ in curves])
            masses.append(axis.plot([], [], [], "o", color=colour, ms=6, mec="k", mew=0.5)[0])
        return {"boom": boom, "tracks": tracks, "masses": masses, "radius": R}

    def _phi_panel(self, axis):
        from .simulate import cycle_average

        t_end = max(float(self.times[-1]), *(float(swimmer.run.t[-1]) for swimmer in self.swimmers))
        self.phi_lines = []
        values = []
        for index, swimmer in enumerate(self.swimmers):
            colour = SWIMMER_COLOURS[index % len(SWIMMER_COLOURS)]
            raw, = axis.plot([], [], color=colour, lw=0.7, alpha=0.45)
            average, = axis.plot([], [], color=colour, lw=1.8, label=rf"$\bar\phi$ {swimmer.label}")
            now, = axis.plot([], [], "o", color=colour, ms=3)
            run = swimmer.run
            phi_bar = cycle_average(run.t, run.phi, run.phi_integral, _cycle(swimmer.gait))
            self.phi_lines.append((raw, average, now, run.t, run.phi, phi_bar))
            values.append(run.phi)
        values = np.concatenate(values)
        low, high = float(values.min()), float(values.max())
        pad = 0.08 * max(high - low, 1e-3)
        axis.set_xlim(0, t_end)
        axis.set_ylim(low - pad, high + pad)
        axis.set_xlabel("$t$ (s)", fontsize=8, labelpad=1)
        axis.set_ylabel(r"$\phi$ (rad)", fontsize=8, labelpad=1)
        axis.tick_params(labelsize=7)
        axis.axhline(0.0, color="0.7", lw=0.6)
        axis.legend(fontsize=6, loc="best", framealpha=0.8)
        axis.set_title(r"$\phi(t)$ (thin) and its cycle average $\bar\phi$", fontsize=8)

    def _shape_panel(self, axis, curvature):
        swimmer = self.swimmers[0]
        layout, gait = swimmer.layout, swimmer.gait
        names = [variable.name for variable in layout.shape]
        t_end = max(self.times[-1], swimmer.run.t[-1])
        path = gait(np.linspace(0.0, t_end, 600))[0]
        axis.tick_params(labelsize=7)
        if len(names) == 1:  # s against t
            axis.plot(np.linspace(0.0, t_end, 600), path[0], color="0.4", lw=1)
            axis.set_xlabel("$t$ (s)", fontsize=8, labelpad=1)
            axis.set_ylabel(_latex(names[0]), fontsize=8, labelpad=1)
            self.shape_point, = axis.plot([], [], "o", color="tab:red", ms=5)
            self.shape_axes = None
            return
        self.shape_axes = (0, 1)
        if curvature and len(names) == 2:
            self._curvature(axis, swimmer.numeric)
        axis.plot(path[0], path[1], color="k", lw=1.2)
        axis.set_xlim(layout.lower[0], layout.upper[0])
        axis.set_ylim(layout.lower[1], layout.upper[1])
        axis.set_xlabel(_latex(names[0]) + " (rad)", fontsize=8, labelpad=1)
        axis.set_ylabel(_latex(names[1]) + " (rad)", fontsize=8, labelpad=1)
        title = "shape-space loop" + (" on the curvature F" if curvature and len(names) == 2 else "")
        if len(names) > 2:
            title += f" (projection on {names[0]}, {names[1]})"
        axis.set_title(title, fontsize=8)
        self.shape_point, = axis.plot([], [], "o", color="tab:red", ms=5, mec="k", mew=0.5)

    @staticmethod
    def _curvature(axis, numeric):
        from .geometry import curvature_map

        try:
            s1, s2, F = curvature_map(numeric, 60)
        except Exception:  # noqa: BLE001 - the background is decoration; the loop is drawn anyway
            return
        limit = float(np.max(np.abs(F)))
        if limit > 0:
            axis.pcolormesh(s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", alpha=0.6)

    def draw(self, frame: int):
        t = float(self.times[frame])
        for swimmer, body in zip(self.swimmers, self.bodies):
            phi = float(swimmer.phi_at(t))
            shape = swimmer.gait(t)[0]
            where = _turn(phi, swimmer.positions(shape).T)  # (3, masses)
            for index, (lines, curves) in enumerate(zip(body["tracks"], swimmer.tracks.values())):
                for line, curve in zip(lines, curves):
                    x, y, z = _turn(phi, curve)
                    line.set_data_3d(x, y, z)
                body["masses"][index].set_data_3d(where[0, index:index + 1], where[1, index:index + 1],
                                                  where[2, index:index + 1])
            tip = _turn(phi, np.array([body["radius"], 0.0, 0.0]))
            body["boom"].set_data_3d([0.0, tip[0]], [0.0, tip[1]], [0.0, tip[2]])
        for raw, average, now, times, phi, phi_bar in self.phi_lines:
            shown = times <= t + 1e-9
            raw.set_data(times[shown], phi[shown])
            average.set_data(times[shown], phi_bar[shown])
            now.set_data([t], [np.interp(t, times, phi)])
        shape = self.swimmers[0].gait(t)[0]
        if self.shape_axes is None:
            self.shape_point.set_data([t], [shape[0]])
        else:
            self.shape_point.set_data([shape[0]], [shape[1]])
        phis = ", ".join(f"{s.label}: {float(s.phi_at(t)):+.4f}" for s in self.swimmers)
        self.clock.set_text(f"t = {t:6.2f} s    phi (rad) {phis}")
        return []


def _scene(swimmers, times, fps, dpi, curvature, elevation=22.0, azimuth=-35.0) -> _Scene:
    if isinstance(swimmers, AnimatedRun):
        swimmers = [swimmers]
    swimmers = list(swimmers)
    if not swimmers:
        raise AnimationError("nothing to animate: no swimmer")
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or not len(times) or not np.all(np.isfinite(times)):
        raise AnimationError("the frame times must be a non-empty 1-D array of finite times (s)")
    _count(fps, "fps")
    scene = _Scene(swimmers, times, _count(dpi, "dpi"), curvature, elevation, azimuth)
    scene.draw(0)
    return scene


def snapshot(swimmers, t: float, *, dpi: int = DPI, curvature: bool = True, elevation: float = 22.0,
             azimuth: float = -35.0):
    """One frame at time t (s) as a matplotlib Figure (its own Agg canvas; a notebook
    shows it with ``display(figure)``; ``figure.savefig(path)`` writes it)."""
    times = np.array([_finite_time(t)])
    return _scene(swimmers, times, 10, dpi, curvature, elevation, azimuth).figure


def _finite_time(t) -> float:
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t):
        raise AnimationError(f"the time must be a finite number (s), not {t!r}")
    return float(t)


def build_animation(swimmers, times, *, fps: int = 10, dpi: int = DPI, curvature: bool = True,
                    elevation: float = 22.0, azimuth: float = -35.0):
    """(Figure, FuncAnimation) of one or more prepared swimmers at the given frame times (s),
    for a notebook (``animation.to_jshtml()``) or :func:`save_animation`.

    The first swimmer's gait is drawn in shape space (with the height function F
    behind it when it has two shape variables and ``curvature``); phi(t) of all of
    them shares one panel.  The figure has its own Agg canvas (no pyplot).
    """
    from matplotlib.animation import FuncAnimation

    scene = _scene(swimmers, times, fps, dpi, curvature, elevation, azimuth)
    animation = FuncAnimation(scene.figure, scene.draw, frames=len(scene.times), interval=1000 / fps, blit=False,
                              repeat=False, cache_frame_data=False)
    animation.scene = scene
    return scene.figure, animation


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
            raise AnimationError(f"cannot write {out}: an .mp4 needs the ffmpeg program on PATH, and it was not "
                                 "found; write a .gif instead (for example --out swim.gif), which needs only Pillow")
        return FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    raise AnimationError(f"cannot write {out}: the animation file must end in "
                         f"{' or '.join(FORMATS)}, not {suffix or 'nothing'!r}")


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
        if isinstance(what, _Scene):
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


def animate(model, gait, environment, t_end: float | None, out, fps: int = 10, frames: int | None = None, *,
            compare=None, frames_per_cycle: int = FRAMES_PER_CYCLE, method: str = "rk4", dt: float = 0.01,
            phi0: float = 0.0, L0: float = 0.0, dpi: int = DPI, curvature: bool = True) -> Path:
    """Simulate and animate ``model`` (a Swimmer, NumericModel, ShapeDynamics, Layout or
    layout name/path) driven by ``gait`` in ``environment`` (an Environment, a function
    numeric -> Environment, or None for force-free) from t = 0 to t_end (s; default two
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
    others = [] if compare is None else list(compare) if isinstance(compare, (list, tuple)) else [compare]
    swimmers = [prepare(entry, gait, environment, t_end, method=method, dt=dt, phi0=phi0, L0=L0)
                for entry in [model, *others]]
    return _write(_scene(swimmers, times, fps, dpi, curvature), out, fps, dpi)


def animate_scenario(layout_name, scenario=None, out="swim.gif", cycles: float = 2, fps: int = 10,
                     compare_cylinder: bool = False, frames: int | None = None, *,
                     frames_per_cycle: int = FRAMES_PER_CYCLE, cylinder: str = "cylinder2022",
                     method: str = "rk4", dt: float = 0.01, dpi: int = DPI, curvature: bool = True) -> Path:
    """Animate the run a :class:`~curvedswim.scenario.Scenario` describes on a layout.

    layout_name: a shipped layout name, a path to a layout .toml, a Layout or a Swimmer.
    scenario: the gait (``Scenario.build_gait``), the environment
    (``Scenario.build_environment``) and phi0, L0; default ``Scenario()`` (the paper's gait, smoothed Coulomb friction and
    gravity well).  The scenario's ``method``, ``dt`` and ``t_end`` are not used: the
    run is ``cycles`` periods of the gait, integrated by ``method`` (RK4) with step dt (s).
    out: the file to write, .gif (Pillow) or .mp4 (needs ffmpeg on PATH).  fps: frames
    per second of the video.  frames: the number of frames (default
    ``frames_per_cycle`` per period, plus one; a test can ask for a few).
    compare_cylinder: put ``cylinder`` (default cylinder2022) beside the layout, with
    the same gait and environment (its own mass in the gravity well), as in the paper's
    Fig. 2d.  Returns the path written.  Raises AnimationError (bad settings, no
    ffmpeg), LayoutError or GaitError (a gait outside a layout's limits).
    """
    from .scenario import Scenario
    from .swimmer import Swimmer as Robot

    check_output(out, fps)  # fail before simulating
    cycles = _positive(cycles, "cycles")
    if frames is not None:
        frames = _count(frames, "frames")
        check_size("frames", frames, f"{frames} frames")
    scenario = Scenario() if scenario is None else scenario
    robots = [Robot.from_layout(layout_name)]
    if compare_cylinder:
        if robots[0].layout.surface.kind == "cylinder":
            raise AnimationError(f"compare_cylinder puts {cylinder} beside a sphere layout, but "
                                 f"{robots[0].name} is already on a cylinder")
        robots.append(Robot.from_layout(cylinder))
    gaits = [scenario.build_gait(robot.layout) for robot in robots]
    t_end = cycles * gaits[0].period
    check_size("cycles", cycles, f"an animation of {cycles:g} cycles")
    if frames is None:
        frames = _default_frames(t_end, gaits[0].period, frames_per_cycle)
    runs = [prepare(robot, gait, scenario.build_environment, t_end, method=method, dt=dt, phi0=scenario.phi0,
                    L0=scenario.L0) for robot, gait in zip(robots, gaits)]
    return _write(_scene(runs, frame_times(t_end, frames), fps, dpi, curvature), out, fps, dpi)
