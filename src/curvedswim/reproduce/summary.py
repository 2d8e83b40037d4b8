"""The summary table: one row per claim of the paper, the paper's number where it gives one,
ours, the source and the difference in percent, as Markdown and CSV."""

from __future__ import annotations

import csv
import io

from ..files import write_atomic
from ..theory import Theory
from .core import Reproduction

__all__ = ["table", "write_table"]


def table(r: Reproduction):
    """The theory's numbers (formula) next to the figures' simulation rows."""
    theory = Theory(r.sphere, r.gait(), r.environment(sharp=True))
    smooth = Theory(r.sphere, r.gait(), r.environment())
    r.add(
        "omega_g, phi_d = 90 deg", theory.omega_g, "rad/s", "formula", "-(1/T) int A.s_dot / I dt"
    )
    r.add("<I0>", theory.I0, "kg m^2", "formula")
    r.add(
        "|alpha_ddot| = tau_C0 (cutoff)",
        theory.alpha_ddot,
        "kg m^2/s^2",
        "formula",
        "2 m_h R^2 |theta_h_ddot|",
    )
    r.add(
        "phi_ss at tau_C = 3.4e-3, paper's first-order formula",
        theory.phi_ss,
        "rad",
        "formula",
        "Eq. 4",
    )
    r.add(
        "phi_ss at tau_C = 3.4e-3, averaged smoothed law",
        smooth.phi_ss_general,
        "rad",
        "averaged law",
    )
    r.add("L_ss = -<I0> omega_g", theory.L_ss, "kg m^2/s", "formula")
    r.add("-phi_ss/L_ss at tau_C = 3.4e-3", theory.ratio, "rad s/(kg m^2)", "formula")
    r.add("envelope period 2 pi sqrt(<I0>/tau_g)", theory.envelope_period, "s", "formula")


HEADER = ("quantity", "paper", "value", "unit", "source", "difference_percent", "note")


def write_table(r: Reproduction):
    """summary.md and summary.csv: one row per claim, ``value`` ours, ``paper`` the paper's
    number (empty where it gives none), ``difference_percent`` 100 (ours - paper) / |paper|."""
    cells = [
        (
            row.claim,
            "" if row.paper is None else f"{row.paper:.6g}",
            f"{row.ours:.6g}",
            row.unit,
            row.source,
            "" if row.difference_percent is None else f"{row.difference_percent:+.2g}",
            row.note,
        )
        for row in r.rows
    ]
    lines = [
        "# The paper's claims against this reproduction",
        "",
        "With the paper's parameters (its data are not public). 'paper' is the number its text",
        "or figures state, where it states one; 'value' is ours; 'difference_percent' is",
        "100 (value - paper) / |paper|.",
        "",
        "| " + " | ".join(HEADER) + " |",
        "|---" * len(HEADER) + "|",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    write_atomic(r.out / "summary.md", "\n".join(lines) + "\n")
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER)
    for row in r.rows:
        paper = "" if row.paper is None else repr(row.paper)
        difference = "" if row.difference_percent is None else repr(row.difference_percent)
        writer.writerow(
            (row.claim, paper, repr(row.ours), row.unit, row.source, difference, row.note)
        )
    write_atomic(r.out / "summary.csv", buffer.getvalue())
    r.written += [r.out / "summary.md", r.out / "summary.csv"]
