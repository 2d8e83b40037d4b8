"""Steady sweeps: the rows of a sweep table from periodic orbits (``run_sweep(steady=True)``).

Instead of a long transient per value, each value's steady state is the periodic orbit of
the period map (:mod:`curvedswim.orbits.steady`), followed from value to value by
:func:`curvedswim.orbits.continuation.steady_curve`: one compiled period map for the smooth
laws, an event-located map per value for a sharp law (one whose class says ``sharp``, such
as coulomb).  The values are solved in the order given, in batches of consecutive values
(the table is rewritten after each); with smooth laws each batch is led in by the last (up
to :data:`LEAD_IN`) orbits of the batch before, re-solved, so that the predictor follows
the branch across batches, and steady_curve cuts a long batch into one segment per thread,
each from its own start.  Sharp Coulomb (about 0.5 s an orbit, 2 s where there is none)
starts each batch from the averaged theory instead.

A steady table has the columns ``sweep.STEADY_COLUMNS``, COLUMNS then

* ``floquet_max``: the largest Floquet modulus of the orbit found (< 1: it attracts; the
  factor by which a transient near it shrinks per cycle), nan where none was found;
* ``drift_per_cycle``: without a well (theta_g = 0), phi(T) - phi(0) on the orbit (rad per
  cycle; phi_ss is then nan: phi does not settle); nan in a well.

and the other columns mean, in a steady row,

* ``phi_end``, ``L_end``: the orbit's state at t = 0, which is its state at every t = k T
  (rad, kg m^2/s), of the orbit found even where it does not attract; nan where none was
  found (without a well any phi is on the orbit and phi_end is where it was taken);
* ``phi_ss``, ``L_ss``: the exact averages over one period on the orbit (rad, kg m^2/s); nan
  where no attracting orbit was found;
* ``steady_converged``: whether an attracting, isolated orbit was found;
* ``t_end``: the period T (s); ``steps``: the fixed steps of one period of the map (for a
  swept period, of the longest period of its batch: the batch shares one map).

Where there is none, :class:`SteadyBatches` keeps the reason in ``notes``, (value, kind,
sentence) with kind ``failed`` (steady_curve's), ``repels`` (the orbit found does not
attract; steady_curve's ``failed`` covers a family of states too, such as sharp Coulomb
beyond the cutoff, where the body stays stuck through the period and every phi of a band
repeats), and steady_curve's ``fold``, ``stability`` and ``jump``.

The header records ``"steady": true`` and ``"steady_settings"`` (the method, rk4 or euler,
dt in s and Newton's tolerance in rad); its ``scenario`` leaves out what no orbit depends on:
t_end, phi0, L0 (only where a transient starts), rtol and atol (method and dt are in
steady_settings).  phi0 and L0 cannot be swept.
"""

from __future__ import annotations

import math
import re
from collections import Counter


from ..orbits.continuation import steady_curve
from ..orbits.period_map import steps_per_period
from ..orbits.steady import TOLERANCE, has_well
from .table import BATCH_SECONDS, MAXIMUM_BATCH, STEADY_COLUMNS, SweepError

__all__ = [
    "STEADY_COLUMNS",
    "SteadyBatches",
    "check_steady_sweep",
    "prepared",
    "reasons",
]

NOT_USED = ("t_end", "phi0", "L0", "rtol", "atol", "method", "dt")  # of the header's scenario
FIRST_BATCH = 4  # values: the first rows land soon, whatever building the map costs
LEAD_IN = 2  # orbits of the batch before that lead a batch in (smooth laws)


def check_steady_sweep(parameter: str):
    """SweepError for a parameter no orbit depends on (phi0, L0)."""
    if parameter in ("phi0", "L0"):
        raise SweepError(
            f"{parameter} cannot be swept with --steady: the periodic orbit does not depend on "
            "the start (phi0 and L0 only set where a transient begins); sweep it without "
            "--steady"
        )


def prepared(header: dict, parameter: str, scenario, layout) -> tuple:
    """(header, steps, t_end) of a steady sweep: the header of a steady table (``header``,
    sweep.table_header's, without the settings no orbit depends on, with ``steady`` and
    ``steady_settings``), and the steps of a period and the period (s) every row must have
    (None for a swept period).  SweepError for phi0 and L0."""
    check_steady_sweep(parameter)
    fixed = {key: value for key, value in header["scenario"].items() if key not in NOT_USED}
    settings = {"method": scenario.method, "dt": scenario.dt, "tolerance": TOLERANCE}
    header = {**header, "scenario": fixed, "steady": True, "steady_settings": settings}
    if parameter == "period":
        return header, None, None
    period = float(scenario.build_gait(layout).period)
    return header, steps_per_period(period, scenario.dt), period


class SteadyBatches:
    """The rows of consecutive batches of values, each batch one :func:`steady_curve`.

    ``gaits``: value -> numeric gait (checked); ``compile``: the period map to C; ``threads``:
    steady_curve's (smooth laws: a batch's segments side by side); ``notes`` gathers (value,
    kind, sentence) of the values solved (see the module docstring).
    """

    def __init__(self, numeric, scenario, parameter, gaits: dict, compile: bool, threads: int):
        self.numeric, self.scenario, self.parameter = numeric, scenario, parameter
        self.gaits, self.compile, self.threads = gaits, compile, threads
        self.sharp = scenario.sharp_friction  # the law's own word: an event-located map each
        self.lead: list = []  # the last values whose orbits were found, for the next batch
        self._wells: dict = {}  # value -> whether its orbit is in a well
        self.notes: list = []

    def run(self, chunk: list) -> dict:
        """value -> table row of each value of ``chunk``, solved in its order.  A value whose
        orbit enters or leaves a well (a swept theta_g through 0, say) cuts the chunk there: an
        orbit without a well (phi's direction neutral) is no start for one in a well."""
        pieces = []
        for value in chunk:
            if pieces and self._well(value) == self._well(pieces[-1][-1]):
                pieces[-1].append(value)
            else:
                pieces.append([value])
        rows = {}
        for piece in pieces:
            rows.update(self._solve(piece))
        return rows

    def _well(self, value: float) -> bool:
        """Whether the orbit at ``value`` is closed in phi: the well's own stiffness along the
        value's gait (:func:`curvedswim.orbits.steady.has_well`), not the sign of theta_g."""
        if value not in self._wells:
            run = self.scenario.replace(**{self.parameter: value})
            environment = run.build_environment(self.numeric)
            self._wells[value] = has_well(environment, self.numeric, self.gaits[value])
        return self._wells[value]

    def _solve(self, chunk: list) -> dict:
        """The rows of ``chunk``, values of one kind (in a well or not), one steady_curve."""
        lead = [] if self.sharp else self.lead[-LEAD_IN:]
        lead = [value for value in lead if self._well(value) == self._well(chunk[0])]
        solved = lead + list(chunk)
        curve = steady_curve(
            self.numeric,
            self.scenario,
            self.parameter,
            solved,
            compile=self.compile,
            threads=self.threads,
        )
        found = [orbit is not None for orbit in curve.orbits]
        tail = found[::-1].index(False) if False in found else len(found)
        self.lead = solved[len(solved) - tail :]  # the branch still followed at the end
        chunk_values = set(chunk)
        self.notes += [note for note in curve.notes if note[0] in chunk_values]
        longest = max(self.gaits[value].period for value in solved)
        rows = {}
        for value, orbit in zip(chunk, curve.orbits[len(lead) :]):
            period = float(self.gaits[value].period)
            steps = steps_per_period(period if self.sharp else longest, self.scenario.dt)
            if orbit is not None:
                steps = round(orbit.period / orbit.dt)
            rows[value] = self._row(value, orbit, period, steps)
        return rows

    def _row(self, value: float, orbit, period: float, steps: int) -> dict:
        attracting = orbit is not None and orbit.stable
        if orbit is not None and not attracting:
            self.notes.append(
                (
                    value,
                    "repels",
                    f"the orbit found does not attract (largest Floquet modulus "
                    f"{orbit.floquet_max:.6g} >= 1)",
                )
            )
        nan = math.nan

        def cell(number):
            return repr(float(number))

        drift = nan if orbit is None or orbit.drift_per_cycle is None else orbit.drift_per_cycle
        return {
            "value": repr(value),
            "phi_end": cell(orbit.phi0 if orbit else nan),
            "L_end": cell(orbit.L0 if orbit else nan),
            "phi_ss": cell(orbit.phi_ss if attracting else nan),
            "L_ss": cell(orbit.L_ss if attracting else nan),
            "steady_converged": str(attracting),
            "t_end": cell(period),
            "steps": str(steps),
            "floquet_max": cell(orbit.floquet_max if orbit else nan),
            "drift_per_cycle": cell(drift),
        }

    def next_size(self, seconds: float, count: int) -> int:
        """Values for the next batch: as many as fill about BATCH_SECONDS at the pace of the
        last batch (``count`` values in ``seconds``), 1 to MAXIMUM_BATCH."""
        pace = seconds / max(count, 1)
        return max(1, min(int(BATCH_SECONDS / max(pace, 1e-6)), MAXIMUM_BATCH))


def reasons(notes: list) -> list:
    """(count, reason) of the values without an attracting orbit, most frequent first: the
    sentences of ``notes`` of kind failed or repels, cut before their numbers."""
    kinds = ("failed", "repels")
    counted = Counter(
        re.split(r"[:;(]", sentence, maxsplit=1)[0].strip()
        for _, kind, sentence in notes
        if kind in kinds
    )
    return [(count, reason) for reason, count in counted.most_common()]
