"""Reproduce the paper's simulations and analyses: figures and a table of theory against simulation.

The paper's experimental data are not public: every figure here is made from
this package's simulations and theory, with the paper's parameters (see
docs/conventions.md; its gait period and amplitudes are assumptions).  Each
figure is written as PNG and PDF; the summary table as Markdown and CSV, each
number with its source ("formula", "simulation", "averaged law").

    curvedswim reproduce [--out DIR] [--only NAME ...]

Figures (:data:`FIGURES`): fig1b, fig2c, fig3b, fig4a, fig4b, fig5a, fig5b, s5, s6, s7;
``map`` (beyond the paper: phi_ss over tau_C and phi_d, with the orbits' stability),
``surfaces`` (beyond the paper: the same robot's geometric phase on seven surfaces of
revolution against their Gaussian curvature and against what predicts it) and ``table``.
Simulations use the paper's smoothed Coulomb law (SI S6) with RK4 unless a
figure says otherwise; fig4b, fig5b, s7 and map are drawn from exact periodic orbits
(:mod:`curvedswim.reproduce.steady_figures`).  Every figure NAME.png comes with NAME.csv,
the numbers it draws (:meth:`Reproduction.write_data`).

One module a topic: :mod:`.core` (what figures share), :mod:`.geometric` (Fig. 1b, 2c, 3b),
:mod:`.plateau` (Fig. 4a, 5a), :mod:`.steady_figures` (Fig. 4b, 5b, S7, the map),
:mod:`.supplement` (S5, S6), :mod:`.surfaces` and :mod:`.summary` (the table).
"""

from __future__ import annotations

from pathlib import Path

from .core import Reproduction
from .geometric import fig1b, fig2c, fig3b
from .plateau import fig4a, fig5a
from .steady_figures import fig4b, fig5b, plateau_map, s7
from .summary import table, write_table
from .supplement import s5, s6
from .surfaces import surfaces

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
    "surfaces": surfaces,
    "table": table,
}


# Figures drawn from one study are made by one worker, in this order.
TOGETHER = (("fig4b", "fig5b", "s7"),)
# Warm seconds of each figure on one core (a scheduling hint: the longest start first).
COST = {
    "surfaces": 5.0,
    "fig4b": 4.1,
    "map": 3.2,
    "fig2c": 2.6,
    "s6": 2.4,
    "fig5a": 1.7,
    "fig3b": 1.7,
}


def _tasks(names) -> list:
    """``names`` grouped into what one worker makes (TOGETHER kept together), longest first."""
    tasks, placed = [], set()
    for name in names:
        if name in placed:
            continue
        group = next((g for g in TOGETHER if name in g), (name,))
        task = tuple(member for member in group if member in names)
        placed.update(task)
        tasks.append(task)
    return sorted(tasks, key=lambda task: -sum(COST.get(name, 1.0) for name in task))


def _make(out, names) -> Reproduction:
    """A worker's part: the figures ``names`` made in ``out``, returned with their rows."""
    r = Reproduction(Path(out))
    for name in names:
        FIGURES[name](r)
    return r.finished()


def reproduce(out="reproduction", only=None, progress=True, jobs: int = 1) -> Reproduction:
    """Make the figures named in ``only`` (default: all, in FIGURES' order) in ``out``, and,
    when ``table`` is among them, the summary table of their rows; returns the
    :class:`Reproduction` (``written``, ``rows``, ``clipped``).  ``jobs`` > 1 makes them in
    that many processes at once (each builds its own models from the compiled cache); the
    rows keep FIGURES' order."""
    from tqdm import tqdm

    out = Path(out)
    names = [name for name in FIGURES if name in (only or FIGURES)]
    unknown = [name for name in (only or ()) if name not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}: choose from {', '.join(FIGURES)}")
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a whole number of at least 1, not {jobs!r}")
    out.mkdir(parents=True, exist_ok=True)
    tasks = _tasks(names)
    bar = tqdm(total=len(names), desc="reproduce", unit="figure", disable=not progress)
    if jobs == 1 or len(tasks) == 1:
        r = Reproduction(out)
        for name in names:
            FIGURES[name](r)
            bar.update(1)
    else:
        r = Reproduction(out)
        parts = {}
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from multiprocessing import get_context

        # spawn: a fresh interpreter per worker, nothing of CasADi's or tqdm's state forked
        with ProcessPoolExecutor(min(jobs, len(tasks)), mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(_make, out, task): task for task in tasks}
            for future in as_completed(futures):
                parts[futures[future]] = future.result()
                bar.update(len(futures[future]))
        for task in sorted(parts, key=lambda task: names.index(task[0])):
            r.merge(parts[task])
    bar.close()
    if "table" in names:  # a partial run leaves a summary of the whole one alone
        write_table(r)
    return r
