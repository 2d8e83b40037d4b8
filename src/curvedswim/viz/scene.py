"""The figure of an animation: the surface, its tracks and the moving masses in 3-D, beside
phi(t) with its cycle average and the loop in shape space, drawn frame by frame.

The geometry (where each mass is, the curves its track covers) comes from the derived
model; :mod:`curvedswim.viz.animate` simulates the runs and writes the files.  No pyplot is
used: the figure has its own Agg canvas, so a notebook's backend is left alone.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from .scene_tracks import TRACK_POINTS, draw_surface, position_function, track_curves  # noqa: F401
from .scene_words import TORQUE_UNIT, describe_environment, latex_name, pretty_name, short_number  # noqa: F401
from ..errors import CurvedswimError

__all__ = [
    "AnimatedRun",
    "AnimationError",
    "build_animation",
    "describe_environment",
    "position_function",
    "snapshot",
    "track_curves",
]

DPI = 80
MASS_COLOURS = (
    "tab:red",
    "tab:blue",
    "tab:green",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)
SWIMMER_COLOURS = ("k", "tab:orange", "tab:purple", "tab:green")


class AnimationError(CurvedswimError):
    """An animation that cannot be made (bad output name or settings, no ffmpeg for .mp4)."""


def _turn(phi: float, points: np.ndarray) -> np.ndarray:
    """R_z(phi) applied to points of shape (3, ...)."""
    c, s = math.cos(phi), math.sin(phi)
    x, y, z = points[0], points[1], points[2]
    return np.array([c * x - s * y, s * x + c * y, z])


# -- one simulated swimmer, as the figure draws it ------------------------------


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
    environment: object = None  # the Environment of the run (stated on the frame); None: none

    @property
    def layout(self):
        return self.numeric.layout

    def phi_at(self, t) -> np.ndarray:
        """phi (rad) at times t, interpolated linearly between the run's samples."""
        return np.interp(t, self.run.t, self.run.phi)


def _cycle(gait) -> float:
    """One stroke cycle of the gait (s): its period, or a Sequence's shortest period."""
    return float(getattr(gait, "cycle_period", gait.period))


def _positive(value, what: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise AnimationError(f"{what} must be a positive number, not {value!r}")
    return float(value)


def _count(value, what: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise AnimationError(f"{what} must be an integer of at least {minimum}, not {value!r}")
    return int(value)


# -- the figure ----------------------------------------------------------------------------------


# The frame, in pixels (the figure is WIDTH x HEIGHT px at any dpi; text sizes are in pixels too)
BODY_WIDTH = 340  # px, one 3-D panel
RIGHT_WIDTH = 620  # px, the phi panels and the shape loop
HEIGHT = 520  # px
TEXT = {"header": 14, "title": 13, "label": 13, "tick": 11.5, "legend": 11.5, "footer": 14}
CURRENT = {"marker": "o", "mfc": "gold", "mec": "k", "mew": 2.0}  # the current shape / time
LOOP_ARROWS = 6  # arrows along one period of the loop


class _Scene:
    """The artists of one animation and how to move them to time t.

    The frame: a header stating the environment; one 3-D panel per swimmer with a legend of
    its tracks; phi(t) (thin) under its cycle average phi-bar (bold), then phi-bar alone on
    its own scale; the loop in shape space with arrows along its direction of travel and the
    current shape; a footer with the time and the net rotation phi(t) - phi(0) in degrees.
    """

    def __init__(self, swimmers, times, dpi, curvature, elevation, azimuth):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        import mpl_toolkits.mplot3d  # noqa: F401 - registers the 3d projection

        self.swimmers, self.times = swimmers, times
        self._still = None  # the still parts of the frame, drawn once by image()
        count = len(swimmers)
        self.width, self.height = BODY_WIDTH * count + RIGHT_WIDTH, HEIGHT  # even (yuv420p)
        self.figure = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi)
        FigureCanvasAgg(self.figure)
        self.points = 72.0 / dpi  # points per pixel: sizes below are given in pixels
        self.t_end = max(float(times[-1]), *(float(swimmer.run.t[-1]) for swimmer in swimmers))
        self.header = self.figure.text(
            8 / self.width,
            1 - 8 / self.height,
            "Environment: " + self._environment(),
            fontsize=self._size("header"),
            va="top",
            ha="left",
        )
        self.bodies = []
        self.legends = []
        for index, swimmer in enumerate(swimmers):
            axis = self.figure.add_axes(
                self._rect(BODY_WIDTH * index, 130, BODY_WIDTH, 320), projection="3d"
            )
            self.bodies.append(self._body(axis, swimmer, index, elevation, azimuth))
        left = BODY_WIDTH * count
        self.phi_axis = self.figure.add_axes(self._rect(left + 72, 300, 240, 124))
        self.phi_bar_axis = self.figure.add_axes(
            self._rect(left + 72, 118, 240, 130), sharex=self.phi_axis
        )
        self._phi_panels()
        self.shape_axis = self.figure.add_axes(self._rect(left + 398, 232, 200, 200))
        self._shape_panel(self.shape_axis, curvature)
        self.clock = self.figure.text(
            8 / self.width, 10 / self.height, "", fontsize=self._size("footer"), va="bottom"
        )
        self.readout = self.figure.text(
            (left + 8) / self.width,
            10 / self.height,
            "",
            fontsize=self._size("footer"),
            va="bottom",
            weight="bold",
        )

    # -- layout helpers

    def _size(self, what) -> float:
        return TEXT[what] * self.points

    def _rect(self, x, y, width, height):
        """[left, bottom, width, height] in figure fractions of a rectangle in pixels."""
        return [x / self.width, y / self.height, width / self.width, height / self.height]

    def _environment(self) -> str:
        words = [describe_environment(swimmer.environment) for swimmer in self.swimmers]
        if len(set(words)) == 1:
            return words[0]
        return ";  ".join(f"{s.label}: {w}" for s, w in zip(self.swimmers, words))

    def _style(self, axis):
        axis.tick_params(labelsize=self._size("tick"), length=3, pad=2)

    # -- the 3-D bodies

    def _body(self, axis, swimmer, index, elevation, azimuth):
        from matplotlib.lines import Line2D

        layout = swimmer.layout
        R = layout.surface.radius
        low, high = draw_surface(axis, layout, swimmer.tracks)
        axis.set_xlim(-R, R), axis.set_ylim(-R, R), axis.set_zlim(low, high)
        axis.set_box_aspect(
            (2 * R, 2 * R, high - low), zoom=1.3 if layout.surface.kind == "sphere" else 1.1
        )
        axis.view_init(elev=elevation, azim=azimuth)
        axis.set_axis_off()
        self.figure.text(
            (BODY_WIDTH * (index + 0.5)) / self.width,
            1 - 34 / self.height,
            f"{swimmer.label} on a {layout.surface.noun} (R = {short_number(R)} m)",
            fontsize=self._size("title"),
            ha="center",
            va="top",
            weight="bold",
        )
        (boom,) = axis.plot([], [], [], color="0.25", lw=1.6)
        tracks, masses, handles = [], [], []
        for number, (name, curves) in enumerate(swimmer.tracks.items()):
            colour = MASS_COLOURS[number % len(MASS_COLOURS)]
            tracks.append(
                [axis.plot([], [], [], color=colour, lw=2.2, alpha=0.85)[0] for _ in curves]
            )
            masses.append(axis.plot([], [], [], "o", color=colour, ms=9, mec="k", mew=0.8)[0])
            handles.append(
                Line2D(
                    [],
                    [],
                    color=colour,
                    lw=2.2,
                    marker="o",
                    ms=7,
                    mec="k",
                    mew=0.8,
                    label=pretty_name(name),
                )
            )
        handles.append(Line2D([], [], color="0.25", lw=1.6, label=r"body mark (turns by $\phi$)"))
        handles.append(
            Line2D([], [], color="0.45", ls="", marker="x", ms=6, label=r"lab $\phi = 0$")
        )
        legend = self.figure.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=((BODY_WIDTH * (index + 0.5)) / self.width, 128 / self.height),
            ncol=2,
            fontsize=self._size("legend"),
            title="tracks and motors (masses)",
            title_fontsize=self._size("legend"),
            frameon=False,
            handlelength=1.6,
            columnspacing=1.0,
            borderaxespad=0.0,
        )
        self.legends.append(legend)
        return {"boom": boom, "tracks": tracks, "masses": masses, "radius": R}

    # -- phi(t), phi-bar(t)

    def _phi_panels(self):
        from matplotlib.lines import Line2D

        from ..dynamics.simulate import cycle_average

        self.phi_lines = []
        raw_values, bar_values = [], []
        handles = []
        for index, swimmer in enumerate(self.swimmers):
            colour = SWIMMER_COLOURS[index % len(SWIMMER_COLOURS)]
            run = swimmer.run
            phi = np.degrees(run.phi)
            phi_bar = np.degrees(
                cycle_average(run.t, run.phi, run.phi_integral, _cycle(swimmer.gait))
            )
            (raw,) = self.phi_axis.plot([], [], color=colour, lw=0.9, alpha=0.55)
            (average,) = self.phi_axis.plot([], [], color=colour, lw=3.0)
            (now,) = self.phi_axis.plot([], [], ms=7, clip_on=False, **{**CURRENT, "mew": 1.2})
            (alone,) = self.phi_bar_axis.plot([], [], color=colour, lw=3.0)
            (alone_now,) = self.phi_bar_axis.plot(
                [], [], ms=7, clip_on=False, **{**CURRENT, "mew": 1.2}
            )
            self.phi_lines.append((raw, average, now, run.t, phi, phi_bar, alone, alone_now))
            raw_values.append(phi)
            bar_values.append(phi_bar[np.isfinite(phi_bar)])
            if len(self.swimmers) > 1:
                handles.append(Line2D([], [], color=colour, lw=3.0, label=swimmer.label))
        handles = [
            Line2D([], [], color="0.3", lw=0.9, label=r"$\phi(t)$ (thin)"),
            Line2D(
                [], [], color="0.1", lw=3.0, label=r"$\bar\phi(t)$: mean over the last cycle (bold)"
            ),
            Line2D([], [], ls="", ms=7, label="now", **{**CURRENT, "mew": 1.2}),
            *handles,
        ]
        self.phi_axis.set_xlim(0, self.t_end)
        self.phi_axis.set_ylim(*_padded(np.concatenate(raw_values), 0.5))
        self.phi_axis.set_ylabel(r"$\phi$ (deg)", fontsize=self._size("label"), labelpad=2)
        self.phi_axis.axhline(0.0, color="0.75", lw=0.7)
        self.phi_axis.tick_params(labelbottom=False)
        self._style(self.phi_axis)
        legend = self.phi_axis.legend(
            handles=handles,
            loc="lower left",
            bbox_to_anchor=(-0.3, 1.02),
            ncol=1 if len(handles) <= 3 else 2,
            fontsize=self._size("legend"),
            frameon=False,
            borderaxespad=0.0,
            handlelength=1.8,
        )
        self.legends.append(legend)
        bars = np.concatenate(bar_values)
        self.phi_bar_axis.set_ylim(*_padded(bars if len(bars) else np.zeros(1), 0.05))
        self.phi_bar_axis.axhline(0.0, color="0.75", lw=0.7)
        self.phi_bar_axis.set_ylabel(r"$\bar\phi$ (deg)", fontsize=self._size("label"), labelpad=2)
        self.phi_bar_axis.set_xlabel("$t$ (s)", fontsize=self._size("label"), labelpad=1)
        self.phi_bar_axis.set_title(
            r"$\bar\phi$ alone, on its own scale: the net swimming",
            fontsize=self._size("title"),
            pad=4,
        )
        self._style(self.phi_bar_axis)
        cycle = _cycle(self.swimmers[0].gait)
        self.phi_bar_wait = self.phi_bar_axis.text(
            0.5,
            0.5,
            rf"$\bar\phi$ starts after one cycle (T = {cycle:.3g} s)",
            transform=self.phi_bar_axis.transAxes,
            ha="center",
            va="center",
            fontsize=self._size("legend"),
            color="0.35",
        )
        self.phi_bar_start = self.swimmers[0].run.t[0] + cycle

    # -- the loop in shape space

    def _shape_panel(self, axis, curvature):
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch, Rectangle

        swimmer = self.swimmers[0]
        layout, gait = swimmer.layout, swimmer.gait
        names = [variable.name for variable in layout.shape]
        self._style(axis)
        label = self._size("label")
        self.loop_arrows = []
        if len(names) == 1:  # s against t
            times = np.linspace(0.0, self.t_end, 600)
            axis.plot(times, gait(times)[0][0], color="k", lw=1.6)
            axis.set_xlabel("$t$ (s)", fontsize=label, labelpad=1)
            axis.set_ylabel(latex_name(names[0]) + " (rad)", fontsize=label, labelpad=1)
            axis.set_title("the gait", fontsize=self._size("title"), pad=4)
            (self.shape_point,) = axis.plot([], [], ms=11, **CURRENT)
            self.shape_axes = None
            handles = [
                Line2D([], [], color="k", lw=1.6, label="shape $s(t)$"),
                Line2D([], [], ls="", ms=10, label="current shape", **CURRENT),
            ]
        else:
            self.shape_axes = (0, 1)
            lower, upper = layout.lower[:2], layout.upper[:2]
            span = upper - lower
            signs = self._curvature(axis, swimmer.numeric) if curvature and len(names) == 2 else ()
            shaded = bool(signs)
            axis.add_patch(
                Rectangle(lower, *span, fill=False, ls="--", lw=1.0, ec="0.45", zorder=1)
            )
            periodic = not _is_sequence(gait)
            drawn = _cycle(gait) if periodic else self.t_end
            times = np.linspace(0.0, min(drawn, self.t_end) if periodic else drawn, 600)
            path = gait(times)[0]
            axis.plot(path[0], path[1], color="k", lw=1.8, zorder=3)
            self._arrows(axis, gait, drawn if periodic else self.t_end, span)
            axis.set_xlim(lower[0] - 0.06 * span[0], upper[0] + 0.06 * span[0])
            axis.set_ylim(lower[1] - 0.06 * span[1], upper[1] + 0.06 * span[1])
            axis.set_xlabel(latex_name(names[0]) + " (rad)", fontsize=label, labelpad=1)
            axis.set_ylabel(latex_name(names[1]) + " (rad)", fontsize=label, labelpad=1)
            title = "shape loop" + (" on the curvature $F$" if shaded else "")
            if len(names) > 2:
                title += f"\n(projection on {latex_name(names[0])}, {latex_name(names[1])})"
            axis.set_title(title, fontsize=self._size("title"), pad=4)
            (self.shape_point,) = axis.plot([], [], ms=13, zorder=5, **CURRENT)
            handles = [
                Line2D(
                    [],
                    [],
                    color="k",
                    lw=1.8,
                    marker=">",
                    ms=8,
                    label="gait loop, arrows: direction",
                ),
                Line2D([], [], ls="", ms=11, label="current shape", **CURRENT),
                Line2D([], [], color="0.45", ls="--", lw=1.0, label="motor limits"),
            ]
            whose = f" ({swimmer.label})" if len(self.swimmers) > 1 else ""
            if 1 in signs:
                handles.append(Patch(color=(0.84, 0.38, 0.30), alpha=0.7, label=f"$F > 0${whose}"))
            if -1 in signs:
                handles.append(Patch(color=(0.26, 0.52, 0.75), alpha=0.7, label=f"$F < 0${whose}"))
        legend = axis.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.4, -0.2),
            ncol=1,
            fontsize=self._size("legend"),
            frameon=False,
            borderaxespad=0.0,
            handlelength=1.8,
        )
        self.legends.append(legend)

    def _arrows(self, axis, gait, span_t, span):
        """Arrow heads along the loop at LOOP_ARROWS times of one period, each pointing along
        ds/dt there (the direction the gait travels)."""
        count = LOOP_ARROWS if not _is_sequence(gait) else 2 * LOOP_ARROWS
        for k in range(count):
            t = (k + 0.25) / count * span_t
            s, s_dot, _ = gait(t)
            direction = s_dot[:2] / span
            norm = float(np.hypot(*direction))
            if not norm > 0:  # the gait stands still here
                continue
            step = 0.045 * span * direction / norm  # along ds/dt, a fixed length on screen
            tail, head = s[:2] - step, s[:2] + step
            arrow = axis.annotate(
                "",
                xy=tuple(head),
                xytext=tuple(tail),
                arrowprops=dict(
                    arrowstyle="-|>", color="k", lw=1.8, mutation_scale=20 * self.points
                ),
                zorder=4,
                annotation_clip=False,
            )
            arrow.set_gid("loop direction")
            self.loop_arrows.append(arrow)

    @staticmethod
    def _curvature(axis, numeric) -> set:
        """The curvature F behind the loop; returns the signs it takes (empty: not drawn)."""
        from ..model.geometry import curvature_map

        try:
            s1, s2, F = curvature_map(numeric, 60)
        except Exception:  # noqa: BLE001 - the background is decoration; the loop is drawn anyway
            return set()
        limit = float(np.max(np.abs(F)))
        if not limit > 0:
            return set()
        axis.pcolormesh(
            s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", alpha=0.6, zorder=0
        )
        return {sign for sign in (1, -1) if np.any(sign * F > 0.02 * limit)}

    # -- one frame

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
                body["masses"][index].set_data_3d(
                    where[0, index : index + 1],
                    where[1, index : index + 1],
                    where[2, index : index + 1],
                )
            tip = _turn(phi, np.array([body["radius"], 0.0, 0.0]))
            body["boom"].set_data_3d([0.0, tip[0]], [0.0, tip[1]], [0.0, tip[2]])
        for raw, average, now, times, phi, phi_bar, alone, alone_now in self.phi_lines:
            shown = times <= t + 1e-9
            raw.set_data(times[shown], phi[shown])
            average.set_data(times[shown], phi_bar[shown])
            alone.set_data(times[shown], phi_bar[shown])
            now.set_data([t], [np.interp(t, times, phi)])
            bar_now = np.interp(t, times, phi_bar) if t >= self.phi_bar_start - 1e-9 else np.nan
            alone_now.set_data([t], [bar_now])
        self.phi_bar_wait.set_visible(t < self.phi_bar_start - 1e-9)
        shape = self.swimmers[0].gait(t)[0]
        if self.shape_axes is None:
            self.shape_point.set_data([t], [shape[0]])
        else:
            self.shape_point.set_data([shape[0]], [shape[1]])
        cycle = _cycle(self.swimmers[0].gait)
        self.clock.set_text(f"t = {t:6.2f} s   (cycle {t / cycle:4.2f} of {self.t_end / cycle:g})")
        turns = ",   ".join(f"{s.label} {self.net_rotation(s, t):+.2f}°" for s in self.swimmers)
        self.readout.set_text(f"net rotation φ(t) − φ(0):  {turns}")
        return []

    def moving(self) -> list:
        """The artists :meth:`draw` moves (the rest of the frame stays as it is)."""
        artists = [self.clock, self.readout, self.phi_bar_wait, self.shape_point]
        for body in self.bodies:
            artists += [line for lines in body["tracks"] for line in lines]
            artists += [body["boom"], *body["masses"]]
        for raw, average, now, _, _, _, alone, alone_now in self.phi_lines:
            artists += [raw, average, now, alone, alone_now]
        return artists

    def image(self, frame: int) -> np.ndarray:
        """Frame ``frame`` as an RGBA array (height, width, 4) of uint8.  The still parts (the
        surfaces, legends, axes and their text, most of the cost of a draw) are drawn once and
        kept; each frame puts the moving artists over a copy of them."""
        canvas = self.figure.canvas
        moving = self.moving()
        self.draw(frame)
        if self._still is None:
            for artist in moving:
                artist.set_animated(True)  # left out of the full draw
            try:
                canvas.draw()
                self._still = canvas.copy_from_bbox(self.figure.bbox)
            finally:
                for artist in moving:
                    artist.set_animated(False)  # a savefig of the figure draws everything
        else:
            canvas.restore_region(self._still)
        for artist in moving:
            self.figure.draw_artist(artist)
        return np.array(canvas.buffer_rgba())

    @staticmethod
    def net_rotation(swimmer, t) -> float:
        """phi(t) - phi(0) of a swimmer's run, in degrees (the footer's readout)."""
        return math.degrees(float(swimmer.phi_at(t)) - float(swimmer.run.phi[0]))


def _padded(values, least) -> tuple:
    """Axis limits around finite values with 8 % margins, at least ``least`` wide."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    low, high = (float(values.min()), float(values.max())) if len(values) else (0.0, 0.0)
    if high - low < least:
        middle = (high + low) / 2
        low, high = middle - least / 2, middle + least / 2
    pad = 0.08 * (high - low)
    return low - pad, high + pad


def _is_sequence(gait) -> bool:
    from ..gaits import Sequence

    return isinstance(gait, Sequence)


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


def snapshot(
    swimmers,
    t: float,
    *,
    dpi: int = DPI,
    curvature: bool = True,
    elevation: float = 22.0,
    azimuth: float = -35.0,
):
    """One frame at time t (s) as a matplotlib Figure (its own Agg canvas; a notebook
    shows it with ``display(figure)``; ``figure.savefig(path)`` writes it)."""
    times = np.array([_finite_time(t)])
    return _scene(swimmers, times, 10, dpi, curvature, elevation, azimuth).figure


def _finite_time(t) -> float:
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t):
        raise AnimationError(f"the time must be a finite number (s), not {t!r}")
    return float(t)


def build_animation(
    swimmers,
    times,
    *,
    fps: int = 10,
    dpi: int = DPI,
    curvature: bool = True,
    elevation: float = 22.0,
    azimuth: float = -35.0,
):
    """(Figure, FuncAnimation) of one or more prepared swimmers at the given frame times (s),
    for a notebook (``animation.to_jshtml()``) or :func:`save_animation`.

    The first swimmer's gait is drawn in shape space (with the height function F
    behind it when it has two shape variables and ``curvature``); phi(t) of all of
    them shares one panel.  The figure has its own Agg canvas (no pyplot).
    """
    from matplotlib.animation import FuncAnimation

    scene = _scene(swimmers, times, fps, dpi, curvature, elevation, azimuth)
    animation = FuncAnimation(
        scene.figure,
        scene.draw,
        frames=len(scene.times),
        interval=1000 / fps,
        blit=False,
        repeat=False,
        cache_frame_data=False,
    )
    animation.scene = scene
    return scene.figure, animation
