"""What every figure of the reproduction shares: the robots, the scenario, the writers.

:class:`Reproduction` holds the sphere and the cylinder, the paper's scenario, the rows of the
summary table as the figures add them, and the files written.  A figure maker draws one figure
and hands it to :meth:`Reproduction.save` (PNG and PDF, with every text checked to lie inside
the figure) and its numbers to :meth:`Reproduction.write_data` (``NAME.csv`` beside
``NAME.png``: a header line naming the figure and its settings, then one row per point, the
columns named with their units).  Studies that several figures draw from (the steady-state
curves behind Fig. 4b, 5b and S7) are computed once through :meth:`Reproduction.study`.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..dynamics.environment import Environment
from ..dynamics.schemes import DEFAULT_DT
from ..files import write_atomic
from ..scenario import Scenario
from ..swimmer import Swimmer

__all__ = ["DPI", "DT", "PHASES_DEG", "Reproduction", "clipped_texts"]

DPI = 130  # the PNGs' resolution; figures are laid out and checked at it
DT = DEFAULT_DT  # s, RK4's default step
PHASES_DEG = (-150, -120, -90, -60, -30, 30, 60, 90, 120, 150)
SOURCES = ("formula", "simulation", "orbit", "fit", "averaged law", "timing")


@dataclass
class Row:
    """One claim of the summary table: ``ours`` against the paper's number (None where the
    paper gives none), in ``unit``, from ``source`` (one of SOURCES)."""

    claim: str
    ours: float
    unit: str
    source: str
    paper: float | None = None
    note: str = ""

    @property
    def difference_percent(self) -> float | None:
        """100 (ours - paper) / |paper|, or None without a paper number."""
        if self.paper is None or self.paper == 0:
            return None
        return 100.0 * (self.ours - self.paper) / abs(self.paper)


@dataclass
class Reproduction:
    """The two robots, the paper's scenario and the rows of the summary table as figures add them.

    ``swimmers`` holds the sphere (paper2022) and the cylinder (cylinder2022); ``sphere`` and
    ``cylinder`` are their numeric models.  ``scenario`` is the paper's (:class:`Scenario`'s
    defaults): its sinusoid of period PAPER_PERIOD (an assumption: the paper does not publish
    it), smoothed Coulomb friction of PAPER_TAU_C and the gravity well of PAPER_THETA_G.
    ``clipped`` maps each saved figure's name to the texts that reach outside it (none, when
    the figure is right).
    """

    out: Path
    rows: list = field(default_factory=list)  # Row
    written: list = field(default_factory=list)
    scenario: Scenario = field(default_factory=Scenario)
    clipped: dict = field(default_factory=dict)
    studies: dict = field(default_factory=dict)

    @cached_property
    def swimmers(self) -> dict:
        return {
            "sphere": Swimmer.from_layout("paper2022"),
            "cylinder": Swimmer.from_layout("cylinder2022"),
        }

    @property
    def sphere(self):
        return self.swimmers["sphere"].numeric

    @property
    def cylinder(self):
        return self.swimmers["cylinder"].numeric

    def finished(self) -> "Reproduction":
        """What a worker sends back: the rows, files and clipped texts, without the models
        and studies (which do not cross processes)."""
        return Reproduction(self.out, self.rows, self.written, self.scenario, self.clipped)

    def merge(self, other: "Reproduction"):
        """Take ``other``'s rows, files and clipped texts after this one's."""
        self.rows += other.rows
        self.written += other.written
        self.clipped.update(other.clipped)

    def gait(self, degrees: float | None = None, robot: str = "sphere"):
        """The scenario's sinusoid with phase offset phi_d = ``degrees`` (default the
        scenario's) on the sphere or the cylinder."""
        if degrees is None:
            degrees = self.scenario.phase_offset_deg
        return self.scenario.replace(phase_offset_deg=degrees).build_gait(
            self.swimmers[robot].layout
        )

    def environment(self, tau_c: float | None = None, sharp=False):
        """The sphere's gravity well with the smoothed (or, ``sharp``, the sharp) Coulomb law of
        tau_c (kg m^2/s^2; default the scenario's)."""
        if tau_c is None:
            tau_c = self.scenario.tau_c
        friction = "coulomb" if sharp else "smooth"
        return self.scenario.replace(friction=friction, tau_c=tau_c).build_environment(self.sphere)

    @staticmethod
    def free() -> Environment:
        """No friction and no well."""
        return Environment()

    def add(self, claim, ours, unit, source, note="", paper=None):
        """A row of the summary table (see :class:`Row`)."""
        if source not in SOURCES:
            raise ValueError(f"source {source!r}: one of {', '.join(SOURCES)}")
        self.rows.append(Row(claim, float(ours), unit, source, paper, note))

    def study(self, name: str, compute):
        """``compute(self)``, once per reproduction: the data several figures draw from."""
        if name not in self.studies:
            self.studies[name] = compute(self)
        return self.studies[name]

    def save(self, figure, name):
        """Write ``figure`` as NAME.png and NAME.pdf, atomically, and record the texts that
        reach outside it in ``clipped[name]``.  One raster drawing serves the check and the
        PNG; the PDF is drawn again as vectors."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.image import imsave

        figure.set_dpi(DPI)
        canvas = FigureCanvasAgg(figure)
        canvas.draw()
        self.clipped[name] = clipped_texts(figure, canvas.get_renderer())
        png, pdf = io.BytesIO(), io.BytesIO()
        imsave(png, np.asarray(canvas.buffer_rgba()), format="png", dpi=DPI)  # that drawing
        figure.savefig(pdf, format="pdf", dpi=DPI)
        for suffix, buffer in (("png", png), ("pdf", pdf)):
            path = self.out / f"{name}.{suffix}"
            write_atomic(path, buffer.getvalue())
            self.written.append(path)

    def write_data(self, name: str, title: str, settings: dict, columns: dict):
        """The numbers behind figure ``name`` as NAME.csv, atomically.

        The first line is ``# NAME: title; settings: key=value, ...``; then a header of the
        column names (with units in brackets, e.g. ``t [s]``); then one row per point.
        ``columns`` maps a name to a sequence of numbers or of labels (all the same length);
        numbers are written to full precision, NaN where there is no value.
        """
        lengths = {key: len(values) for key, values in columns.items()}
        if len(set(lengths.values())) != 1:
            raise ValueError(f"{name}: columns of different lengths {lengths}")
        described = ", ".join(f"{key}={_cell(value)}" for key, value in settings.items())
        buffer = io.StringIO()
        buffer.write(f"# {name}: {title}; settings: {described}\n")
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(list(columns))
        for row in zip(*columns.values()):
            writer.writerow([_cell(value) for value in row])
        path = self.out / f"{name}.csv"
        write_atomic(path, buffer.getvalue())
        self.written.append(path)


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return "nan" if math.isnan(value) else f"{float(value):.17g}"
    return str(value)


def clipped_texts(figure, renderer=None, tolerance: float = 1.0) -> list:
    """The parts of ``figure`` (each axes with its title, labels, ticks and legend; the
    figure's own legends and texts) whose tight bounding box reaches outside the figure by
    more than ``tolerance`` pixels, each named by its title or text.  ``renderer``: that of
    a drawing just made (default: draw the figure on an Agg canvas now)."""
    if renderer is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = FigureCanvasAgg(figure)  # a figure made outside pyplot has no renderer
        canvas.draw()
        renderer = canvas.get_renderer()
    width, height = figure.bbox.width, figure.bbox.height
    found = []
    for part in [*figure.axes, *figure.legends, *figure.texts]:
        box = part.get_tightbbox(renderer)
        if box is None:
            continue
        if (
            box.x0 < -tolerance
            or box.y0 < -tolerance
            or box.x1 > width + tolerance
            or box.y1 > height + tolerance
        ):
            title = part.get_title() if hasattr(part, "get_title") else ""
            name = title if isinstance(title, str) else title.get_text()  # a legend's is a Text
            name = name or (part.get_text() if hasattr(part, "get_text") else type(part).__name__)
            extent = [round(value) for value in box.extents]
            found.append(f"{name!r} reaches {extent} of {width:.0f} x {height:.0f} px")
    return found
