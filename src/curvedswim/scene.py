"""The figure of an animation: the surface, its tracks and the moving masses in 3-D, beside
phi(t) with its cycle average and the loop in shape space, drawn frame by frame.

The geometry (where each mass is, the curves its track covers) comes from the derived
model; :mod:`curvedswim.animate` simulates the runs and writes the files.  No pyplot is
used: the figure has its own Agg canvas, so a notebook's backend is left alone.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from itertools import product

import numpy as np

__all__ = [
    "AnimatedRun",
    "AnimationError",
    "build_animation",
    "position_function",
    "snapshot",
    "track_curves",
]

DPI = 80
TRACK_POINTS = 48  # samples along each track edge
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


class AnimationError(ValueError):
    """An animation that cannot be made (bad output name or settings, no ffmpeg for .mp4)."""


# -- geometry ------------------------------------------------------------------------------------


def position_function(model):
    """r(s) of every mass of a ShapeDynamics model, parameters substituted, as a NumPy
    function: s of shape (n,) or (n, N) -> array (masses, 3) or (masses, 3, N), in m."""
    import sympy as sp

    symbols = model.shape
    components = [
        [sp.lambdify(symbols, model.evaluate(entry), "numpy") for entry in position]
        for position in model.positions.values()
    ]

    def positions(s):
        s = np.asarray(s, dtype=float)
        shape = s.shape[1:]
        return np.array(
            [
                [np.broadcast_to(np.asarray(function(*s), dtype=float), shape) for function in mass]
                for mass in components
            ]
        )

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
        free = [
            j
            for j, symbol in enumerate(model.shape)
            if symbol in model.evaluate(position).free_symbols
        ]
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


def _surface(axis, layout, tracks):
    """A wireframe of the layout's surface; returns the z range drawn (m)."""
    R = layout.surface.radius
    if layout.surface.kind == "sphere":
        longitude, latitude = np.meshgrid(
            np.linspace(0, 2 * np.pi, 25), np.linspace(-np.pi / 2, np.pi / 2, 13)
        )
        x, y, z = (
            R * np.cos(latitude) * np.cos(longitude),
            R * np.cos(latitude) * np.sin(longitude),
            R * np.sin(latitude),
        )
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
    greek = {"theta": r"\theta", "phi": r"\phi", "alpha": r"\alpha", "beta": r"\beta"}.get(
        head, head
    )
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
        grid = GridSpec(
            2,
            count + 1,
            figure=self.figure,
            width_ratios=[1.0] * count + [1.0],
            left=0.01,
            right=0.97,
            bottom=0.13,
            top=0.9,
            wspace=0.28,
            hspace=0.55,
        )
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
        axis.set_box_aspect(
            (2 * R, 2 * R, high - low), zoom=1.45 if layout.surface.kind == "sphere" else 1.2
        )
        axis.view_init(elev=elevation, azim=azimuth)
        axis.set_axis_off()
        axis.set_title(f"{swimmer.label} ({layout.surface.kind})", fontsize=9, pad=0)
        (boom,) = axis.plot([], [], [], color="0.3", lw=1.2)
        tracks, masses = [], []
        for index, (name, curves) in enumerate(swimmer.tracks.items()):
            colour = MASS_COLOURS[index % len(MASS_COLOURS)]
            tracks.append(
                [axis.plot([], [], [], color=colour, lw=1.8, alpha=0.8)[0] for _ in curves]
            )
            masses.append(axis.plot([], [], [], "o", color=colour, ms=6, mec="k", mew=0.5)[0])
        return {"boom": boom, "tracks": tracks, "masses": masses, "radius": R}

    def _phi_panel(self, axis):
        from .simulate import cycle_average

        t_end = max(float(self.times[-1]), *(float(swimmer.run.t[-1]) for swimmer in self.swimmers))
        self.phi_lines = []
        values = []
        for index, swimmer in enumerate(self.swimmers):
            colour = SWIMMER_COLOURS[index % len(SWIMMER_COLOURS)]
            (raw,) = axis.plot([], [], color=colour, lw=0.7, alpha=0.45)
            (average,) = axis.plot(
                [], [], color=colour, lw=1.8, label=rf"$\bar\phi$ {swimmer.label}"
            )
            (now,) = axis.plot([], [], "o", color=colour, ms=3)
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
            (self.shape_point,) = axis.plot([], [], "o", color="tab:red", ms=5)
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
        title = "shape-space loop" + (
            " on the curvature F" if curvature and len(names) == 2 else ""
        )
        if len(names) > 2:
            title += f" (projection on {names[0]}, {names[1]})"
        axis.set_title(title, fontsize=8)
        (self.shape_point,) = axis.plot([], [], "o", color="tab:red", ms=5, mec="k", mew=0.5)

    @staticmethod
    def _curvature(axis, numeric):
        from .geometry import curvature_map

        try:
            s1, s2, F = curvature_map(numeric, 60)
        except Exception:  # noqa: BLE001 - the background is decoration; the loop is drawn anyway
            return
        limit = float(np.max(np.abs(F)))
        if limit > 0:
            axis.pcolormesh(
                s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", alpha=0.6
            )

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
