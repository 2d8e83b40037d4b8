"""The sweep table's shape: its columns, its error and the batch sizes every sweep shares
(:mod:`curvedswim.sweeps.sweep` runs transient sweeps, :mod:`curvedswim.sweeps.steady` steady
ones, into the same kind of table)."""

from __future__ import annotations

from ..errors import CurvedswimError

__all__ = ["BATCH_SECONDS", "COLUMNS", "MAXIMUM_BATCH", "STEADY_COLUMNS", "SweepError"]

COLUMNS = ("value", "phi_end", "L_end", "phi_ss", "L_ss", "steady_converged", "t_end", "steps")
STEADY_COLUMNS = COLUMNS + ("floquet_max", "drift_per_cycle")  # steady=True: see sweep_steady
BATCH_SECONDS = 5.0  # aim of one batch: what Ctrl-C may lose, and how often the table is rewritten
MAXIMUM_BATCH = 1000  # runs: bounds the samples held in memory (~60 kB a run at t_end = 1000 s)


class SweepError(CurvedswimError):
    """A sweep that cannot run: a parameter that cannot be swept, bad values, a table
    that belongs to another sweep or that another sweep is writing."""
