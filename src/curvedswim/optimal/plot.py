"""The optimum's loop drawn on the curvature map of the shape box."""

from __future__ import annotations

import numpy as np

from ..geometry import curvature_map
from .problem import OptimalGait

__all__ = ["plot_on_curvature_map"]


def plot_on_curvature_map(numeric, result: OptimalGait, path, compare=()):
    """The optimum's loop on the curvature (height function) map of the shape box, with the
    Stokes bound, next to other gaits ``compare`` = [(label, gait)], written atomically."""
    from ..files import new_figure, save_figure

    s1, s2, F = curvature_map(numeric, 300)
    figure, axis = new_figure(figsize=(6.5, 5.5))
    limit = float(np.max(np.abs(F))) or 1.0
    mesh = axis.pcolormesh(s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto")
    figure.colorbar(mesh, ax=axis, label="curvature $F$ (rad per rad$^2$)")
    _, path_s = result.samples()
    closed = np.concatenate([path_s, path_s[:, :1]], axis=1)
    label = f"optimum: |Δφ| = {abs(result.displacement):.4g} rad per cycle"
    if result.stokes_bound:
        label += f" ({abs(result.displacement) / result.stokes_bound:.1%} of the Stokes bound)"
    axis.plot(closed[0], closed[1], "k-", lw=2, label=label)
    for (name, gait), style in zip(compare, ("--", ":", "-.")):
        t = np.linspace(0, gait.period, 400)
        shape = gait(t)[0]
        axis.plot(shape[0], shape[1], style, color="tab:green", lw=1.6, label=name)
    names = numeric.names
    axis.set_xlabel(f"${_latex_name(names[0])}$ (rad)")
    axis.set_ylabel(f"${_latex_name(names[1])}$ (rad)")
    problem = result.problem
    title = f"{numeric.layout.name}: {problem.objective}, T = {result.period:.4g} s"
    if result.stokes_bound:
        title += f", Stokes bound {result.stokes_bound:.4g} rad"
    axis.set_title(title, fontsize=10)
    axis.legend(loc="lower center", fontsize=7, framealpha=0.9)
    figure.tight_layout()
    save_figure(figure, path)


def _latex_name(name: str) -> str:
    r"""A shape variable's name as LaTeX: ``theta_h`` -> ``\theta_{h}``.

    >>> _latex_name("theta_h")
    '\\theta_{h}'
    """
    head, _, tail = name.partition("_")
    greek = {"theta": r"\theta", "phi": r"\phi", "alpha": r"\alpha"}.get(head, head)
    return f"{greek}_{{{tail}}}" if tail else greek
