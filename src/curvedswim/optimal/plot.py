"""The optimum's loop drawn on the curvature map of the shape box (two shape variables), or its
projections onto the coordinate planes on their curvature F_ij (more)."""

from __future__ import annotations

import math

import numpy as np

from ..model.geometry import curvature_functions, curvature_map, pair_name
from .problem import OptimalGait

__all__ = ["plot_on_curvature_map", "plot_projections"]


def plot_on_curvature_map(numeric, result: OptimalGait, path, compare=()):
    """The optimum's loop on the curvature (height function) map of the shape box, with the
    Stokes bound, next to other gaits ``compare`` = [(label, gait)], written atomically; with
    more than two shape variables, :func:`plot_projections` (``compare`` is not drawn)."""
    from ..files import new_figure, save_figure

    if len(numeric.names) > 2:
        return plot_projections(numeric, result, path)

    s1, s2, F = curvature_map(numeric, 300)
    figure, axis = new_figure(figsize=(6.5, 5.5))
    limit = float(np.max(np.abs(F))) or 1.0
    mesh = axis.pcolormesh(
        s1, s2, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", rasterized=True
    )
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


def plot_projections(numeric, result: OptimalGait, path, resolution: int = 120):
    """The loop's projection onto each coordinate plane (s_i, s_j), on F_ij with the other
    variables at the loop's mean, each panel titled with the plane's part of the displacement
    and its bound (:func:`curvedswim.optimal.loops.projection_report`); written atomically."""
    from ..files import new_figure, save_figure

    names, layout = numeric.names, numeric.layout
    n = len(names)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    columns = math.ceil(math.sqrt(len(pairs)))
    rows = math.ceil(len(pairs) / columns)
    figure, axes = new_figure(rows, columns, figsize=(3.6 * columns, 3.2 * rows))
    axes = np.atleast_1d(axes).ravel()
    _, shape = result.samples()
    closed = np.concatenate([shape, shape[:, :1]], axis=1)
    mean = shape.mean(axis=1)
    functions = curvature_functions(numeric)
    planes = (result.projection_bounds or {}).get("planes", {})
    for axis, (i, j) in zip(axes, pairs):
        low, high = layout.lower, layout.upper
        si = np.linspace(low[i], high[i], resolution)
        sj = np.linspace(low[j], high[j], resolution)
        grid_i, grid_j = np.meshgrid(si, sj)
        arguments = [np.full(grid_i.shape, value) for value in mean]
        arguments[i], arguments[j] = grid_i, grid_j
        F = (
            np.broadcast_to(functions[(i, j)](*arguments), grid_i.shape)
            if (i, j) in functions
            else np.zeros(grid_i.shape)
        )
        limit = float(np.max(np.abs(F))) or 1.0
        axis.pcolormesh(
            si, sj, F, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", rasterized=True
        )
        axis.plot(closed[i], closed[j], "k-", lw=1.6)
        axis.set_xlabel(f"${_latex_name(names[i])}$ (rad)")
        axis.set_ylabel(f"${_latex_name(names[j])}$ (rad)")
        plane = planes.get(pair_name(names, i, j))
        if plane is not None:
            bound = max(plane["positive"], -plane["negative"])
            axis.set_title(f"part {plane['loop']:.3g} rad, bound {bound:.3g} rad", fontsize=8)
    for axis in axes[len(pairs) :]:
        axis.set_visible(False)
    problem = result.problem
    total = (result.projection_bounds or {}).get("bound")
    figure.suptitle(
        f"{layout.name}: {problem.objective}, T = {result.period:.4g} s, Δφ = "
        f"{result.displacement:.4g} rad per cycle"
        + (f" (planes' bound {total:.4g} rad)" if total else "")
        + "; F_ij at the loop's mean",
        fontsize=9,
    )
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
