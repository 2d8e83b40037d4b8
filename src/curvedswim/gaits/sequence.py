"""Sequence: gaits played one after the other (null -> swim -> null, the paper's Fig. 5a),
with Segment and the C2 Blend between gaits that do not meet.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi
import numpy as np

from .base import Gait, GaitError, _number
from .strokes import _profile

CONTINUITY_TOLERANCE = 1e-9  # rad and rad/s: the jump a Sequence accepts at a switch


@dataclass(frozen=True)
class Segment:
    """One gait in a Sequence, played for ``cycles`` periods or ``duration`` s (give one).

    Parameters
    ----------
    gait : Gait
        The gait played.
    cycles : float, optional
        How many of the gait's periods it plays (positive).
    duration : float, optional
        How long it plays (s, positive), instead of ``cycles``.
    """

    gait: Gait
    cycles: float | None = None
    duration: float | None = None


@dataclass(frozen=True)
class Blend:
    """A C2 transition of ``duration`` s between the gaits before and after it in a Sequence.

    During the blend, with u = (t - t_start) / duration and the weight
    w(u) = u - sin(2 pi u) / (2 pi) (0 -> 1, with w' = w'' = 0 at both ends),
    s = (1 - w) s_before + w s_after, where the gait before runs on past its
    end on its own clock and the gait after runs on its own clock from
    -duration (so its own t = 0 falls at the end of the blend, and its cycles
    are counted from there).  s, s_dot and s_ddot are continuous, and s stays
    in any box (such as the layout limits) that both gaits stay in.

    Parameters
    ----------
    duration : float
        The blend's duration (s, positive).
    """

    duration: float


class Sequence(Gait):
    """Gaits played one after another, such as null -> swim -> null (paper Fig. 5a).

    segments: a list of pieces, each ``(gait, cycles)`` (cycles: a positive
    number of the gait's periods), ``Segment(gait, cycles=...)``,
    ``Segment(gait, duration=...)`` (s), or ``Blend(duration)`` between two gaits.
    Each gait runs on its own clock, which reads 0 when its segment starts (see
    :class:`Blend` for the clocks during a blend).

    At each switch with no Blend, s and s_dot of the gait that ends must equal
    those of the gait that starts (within ``tolerance``, rad and rad/s), else
    GaitError names the switch time and the jumps; s_ddot may jump.  With
    ``blend`` (s) a Blend of that duration is put at every such switch where
    they do not match, instead of raising.  The paper's null gait
    (phase_offset = 0) and swimming gait (pi/2) do not match: at a whole number
    of cycles theta_v is 0.35 rad moving at 0.35 w on the null gait but 0.7 rad
    at rest on the swimming gait, so they need a blend.

    ``period`` is the total duration (s).  Before t = 0 the first gait runs on
    its clock (negative times); after the end the last gait keeps running on
    its clock.  All gaits need the same shape variables in the same order.
    ``timeline`` lists the pieces as ("gait", gait, start, end) and ("blend",
    start, end, gait_before, its_start, gait_after, its_start), times in s.

    Parameters
    ----------
    segments : sequence of (Gait, float), Segment or Blend
        The pieces in the order they play.
    blend : float, optional
        The duration (s) of a Blend put at every switch that is not continuous; None (the
        default) raises GaitError there instead.
    tolerance : float
        How far s (rad) and s_dot (rad/s) may jump at a switch with no Blend.
    """

    def __init__(
        self, segments, *, blend: float | None = None, tolerance: float = CONTINUITY_TOLERANCE
    ):
        if isinstance(segments, (str, Mapping)) or not hasattr(segments, "__iter__"):
            raise GaitError(
                "segments must be a list of (gait, cycles), Segment(...) or Blend(duration)"
            )
        self.tolerance = _number(tolerance, "tolerance", nonnegative=True)
        blend = None if blend is None else _number(blend, "blend (s)", positive=True)
        pieces = self._checked_pieces(segments)
        self.names = pieces[0][0].names
        self.timeline, self.period = self._timeline(pieces, blend)
        self._ends = np.array(
            [entry[-1] if entry[0] == "gait" else entry[2] for entry in self.timeline]
        )

    def _checked_pieces(self, segments) -> list:
        """The segments as Blend or (gait, duration in s), Blends only between two gaits and
        never two in a row, all gaits with the first one's shape variables in its order.
        """
        pieces = [self._piece(entry, index) for index, entry in enumerate(segments)]
        if not pieces:
            raise GaitError("a Sequence needs at least one segment")
        if isinstance(pieces[0], Blend) or isinstance(pieces[-1], Blend):
            raise GaitError(
                "a Blend must sit between two gaits, not at the start or the end of a Sequence"
            )
        for first, second in zip(pieces, pieces[1:]):
            if isinstance(first, Blend) and isinstance(second, Blend):
                raise GaitError("two Blends in a row; a Blend must sit between two gaits")
        names = pieces[0][0].names
        for index, piece in enumerate(pieces):
            if not isinstance(piece, Blend) and piece[0].names != names:
                raise GaitError(
                    f"segment {index} has shape variables ({', '.join(piece[0].names)}), but the "
                    f"first has ({', '.join(names)}); all must match, in order"
                )
        return pieces

    def _timeline(self, pieces: list, blend: float | None) -> tuple[list, float]:
        """(the timeline, the total duration in s) of the checked pieces: ("gait", gait, start,
        end) and ("blend", start, end, gait_before, its_start, gait_after, its_start), times in
        s of sequence time, with a Blend of ``blend`` s at every switch that is not continuous
        (GaitError there when ``blend`` is None).
        """
        timeline, time, previous = [], 0.0, None
        for index, piece in enumerate(pieces):
            if isinstance(piece, Blend):
                timeline.append(["blend", time, time + piece.duration])
                time += piece.duration
                continue
            gait, duration = piece
            if previous is not None and timeline[-1][0] == "gait":
                added = self._switch_blend(previous, gait, time, index, blend)
                if added:
                    timeline.append(["blend", time, time + added])
                    time += added
            timeline.append(["gait", gait, time, time + duration])
            previous = (gait, time, index, duration)
            time += duration
        for position, entry in enumerate(timeline):
            if entry[0] == "blend":  # the gaits either side, with their clock origins
                before, after = timeline[position - 1], timeline[position + 1]
                entry.extend([before[1], before[2], after[1], after[2]])
        return [tuple(entry) for entry in timeline], time

    def _switch_blend(self, previous: tuple, gait, time: float, index: int, blend) -> float:
        """The duration (s) of the Blend needed at the switch at ``time`` from ``previous``
        (gait, start, segment index, duration) to segment ``index``'s ``gait``: 0 when s and
        s_dot match there, ``blend`` when they do not, GaitError when they do not and ``blend``
        is None.
        """
        jump = self._jump(previous, gait, time)
        if not jump:
            return 0.0
        if blend is None:
            raise GaitError(
                f"Sequence: the switch at t = {time:.6g} s from segment {previous[2]} "
                f"({previous[0]._describe()}) to segment {index} ({gait._describe()}) "
                f"is not continuous: {jump}; put a Blend(duration) between them, or "
                "give Sequence(..., blend=duration)"
            )
        return blend

    @staticmethod
    def _piece(entry, index):
        if isinstance(entry, Blend):
            _number(entry.duration, f"segment {index}: Blend duration (s)", positive=True)
            return Blend(float(entry.duration))
        if isinstance(entry, Segment):
            gait, cycles, duration = entry.gait, entry.cycles, entry.duration
        elif isinstance(entry, tuple) and len(entry) == 2:
            (gait, cycles), duration = entry, None
        else:
            raise GaitError(
                f"segment {index} must be (gait, cycles), Segment(gait, cycles=... or "
                f"duration=...) or Blend(duration), not {entry!r}"
            )
        if not isinstance(gait, Gait):
            raise GaitError(f"segment {index}: {gait!r} is not a Gait")
        if (cycles is None) == (duration is None):
            raise GaitError(f"segment {index}: give either cycles or duration")
        if cycles is not None:
            duration = _number(cycles, f"segment {index}: cycles", positive=True) * gait.period
        else:
            duration = _number(duration, f"segment {index}: duration (s)", positive=True)
        return gait, duration

    def _jump(self, previous, gait, time) -> str:
        """'' if the switch is continuous in s and s_dot, else the jumps in words."""
        before_gait, _, _, before_duration = previous  # (gait, start, index, duration)
        s0, v0, _ = before_gait(before_duration)
        s1, v1, _ = gait(0.0)
        words = []
        for j, name in enumerate(self.names):
            if abs(s1[j] - s0[j]) > self.tolerance:
                words.append(
                    f"{name} jumps by {s1[j] - s0[j]:+.6g} rad ({s0[j]:.6g} -> {s1[j]:.6g})"
                )
            if abs(v1[j] - v0[j]) > self.tolerance:
                words.append(
                    f"{name}_dot jumps by {v1[j] - v0[j]:+.6g} rad/s ({v0[j]:.6g} -> {v1[j]:.6g})"
                )
        return "; ".join(words)

    @property
    def cycle_period(self) -> float:
        """The shortest period of the gaits played (s): cycle averages of a sequence average
        over a stroke, not over the whole sequence.
        """
        return min(entry[1].period for entry in self.timeline if entry[0] == "gait")

    @property
    def duration(self) -> float:
        """The total duration (s), the same as ``period``."""
        return self.period

    @property
    def switch_times(self) -> np.ndarray:
        """The times (s) where one timeline entry (gait or blend) gives way to the next."""
        return self._ends[:-1].copy()

    def _describe(self):
        return f"Sequence({len(self.timeline)} pieces, {self.period:.6g} s)"

    def _content(self):
        """Each piece's place in time; for a gait, also its own content hash."""
        content = []
        for entry in self.timeline:
            if entry[0] == "gait":
                _, gait, start, end = entry
                content += [("gait", gait.content_hash), ("from", [start, end])]
            else:
                content.append(("blend", [entry[1], entry[2]]))
        return content

    @staticmethod
    def _blend(before, after, start, duration, t, ops):
        """Mix (s, s_dot, s_ddot) of two gaits with the C2 weight over [start, start + duration]."""
        (sa, va, aa), (sb, vb, ab) = before, after
        weight, weight1, weight2 = _profile("cycloidal", (t - start) / duration, ops)
        rate1, rate2 = weight1 / duration, weight2 / (duration * duration)
        ds, dv, da = sb - sa, vb - va, ab - aa
        return (
            sa + weight * ds,
            va + weight * dv + rate1 * ds,
            aa + weight * da + 2.0 * rate1 * dv + rate2 * ds,
        )

    def _evaluate(self, t):
        which = np.searchsorted(self._ends[:-1], t, side="right")
        s, s_dot, s_ddot = (np.empty((self.n, t.size)) for _ in range(3))
        for position, entry in enumerate(self.timeline):
            mask = which == position
            if not mask.any():
                continue
            times = t[mask]
            if entry[0] == "gait":
                _, gait, start, _ = entry
                result = gait(times - start)
            else:
                _, start, end, before, before_start, after, after_start = entry
                result = self._blend(
                    before(times - before_start),
                    after(times - after_start),
                    start,
                    end - start,
                    times[None, :],
                    np,
                )
            s[:, mask], s_dot[:, mask], s_ddot[:, mask] = result
        return s, s_dot, s_ddot

    def _piece_casadi(self, entry, t):
        if entry[0] == "gait":
            _, gait, start, _ = entry
            return gait.casadi(t - start)
        _, start, end, before, before_start, after, after_start = entry
        return self._blend(
            before.casadi(t - before_start),
            after.casadi(t - after_start),
            start,
            end - start,
            t,
            casadi,
        )

    def _casadi(self, t):
        s, s_dot, s_ddot = self._piece_casadi(self.timeline[-1], t)
        for position in range(len(self.timeline) - 2, -1, -1):
            piece = self._piece_casadi(self.timeline[position], t)
            below = t < self._ends[position]
            s = casadi.if_else(below, piece[0], s)
            s_dot = casadi.if_else(below, piece[1], s_dot)
            s_ddot = casadi.if_else(below, piece[2], s_ddot)
        return s, s_dot, s_ddot

    def _check_times(self, samples):
        times = []
        for entry in self.timeline:
            if entry[0] == "gait":
                _, gait, start, end = entry
                local = gait._check_times(samples)
                local = np.concatenate(
                    [local[local <= end - start], np.linspace(0.0, end - start, samples)]
                )
                times.append(start + local)
            else:
                times.append(np.linspace(entry[1], entry[2], samples))
        return np.concatenate(times)
