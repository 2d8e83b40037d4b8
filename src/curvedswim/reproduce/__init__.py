"""Reproduce the paper's simulations and analyses: figures and a table of theory against simulation.

The paper's experimental data are not public: every figure here is made from
this package's simulations and theory, with the paper's parameters (see
docs/conventions.md; its gait period and amplitudes are assumptions).  Each
figure is written as PNG and PDF; the summary table as Markdown and CSV, each
number with its source ("formula", "simulation", "averaged law").

    curvedswim reproduce [--out DIR] [--only NAME ...]

Figures (:data:`FIGURES`): fig1b, fig2c, fig3b, fig4a, fig4b, fig5a, fig5b, s5, s6, s7;
``map`` (beyond the paper: phi_ss over tau_C and phi_d, with the orbits' stability) and
``table``.  Simulations use the paper's smoothed Coulomb law (SI S6) with RK4 unless a
figure says otherwise; fig4b, fig5b, s7 and map are drawn from exact periodic orbits
(:mod:`curvedswim.reproduce.steady_figures`).  Every figure NAME.png comes with NAME.csv,
the numbers it draws (:meth:`Reproduction.write_data`).

One module a topic: :mod:`.core` (what figures share), :mod:`.geometric` (Fig. 1b, 2c, 3b),
:mod:`.plateau` (Fig. 4a, 5a), :mod:`.steady_figures` (Fig. 4b, 5b, S7, the map),
:mod:`.supplement` (S5, S6) and :mod:`.summary` (the table).
"""

from __future__ import annotations

from pathlib import Path

from .core import Reproduction
from .geometric import fig1b, fig2c, fig3b
from .plateau import fig4a, fig5a
from .steady_figures import fig4b, fig5b, plateau_map, s7
from .summary import table, write_table
from .supplement import s5, s6

__all__ = ["FIGURES", "Reproduction", "reproduce"]

FIGURES = {
    "fig1b": fig1b,
    "fig2c": fig2c,
    "fig3b": fig3b,
    "fig4a": fig4a,
    "fig4b": fig4b,
    "fig5a": fig5a,
    "fig5b": fig5b,
    "s5": s5,
    "s6": s6,
    "s7": s7,
    "map": plateau_map,
    "table": table,
}


def reproduce(out="reproduction", only=None, progress=True) -> Reproduction:
    """Make the figures named in ``only`` (default: all, in FIGURES' order) and the summary
    table of their rows in ``out``; returns the :class:`Reproduction` (``written``,
    ``rows``, ``clipped``)."""
    from tqdm import tqdm

    out = Path(out)
    names = list(FIGURES) if not only else list(dict.fromkeys(only))
    unknown = [name for name in names if name not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}: choose from {', '.join(FIGURES)}")
    out.mkdir(parents=True, exist_ok=True)
    r = Reproduction(out)
    bar = tqdm(total=len(names), desc="reproduce", unit="figure", disable=not progress)
    for name in names:
        FIGURES[name](r)
        bar.update(1)
    bar.close()
    write_table(r)
    return r
