"""The summary table: one row per claim of the paper, the paper's number where it gives one,
ours, the source and the difference in percent, as Markdown and CSV."""

from __future__ import annotations

import csv
import io

from ..files import write_atomic
from ..theory.averaged import Theory
from .claims import REPORTED
from .core import Reproduction

__all__ = ["table", "write_table"]


def table(r: Reproduction):
    """The averaged theory's numbers for the paper's gait (phi_d = 90 deg) at the paper's
    friction and tilt, beside the figures' rows: the closed forms, and the two the paper
    states a number for (the tilt's torque tau_g; the cutoff)."""
    theory = Theory(r.sphere, r.gait(), r.environment(sharp=True))
    smooth = Theory(r.sphere, r.gait(), r.environment())
    paper_gait = "the paper's gait (sinusoid, phi_d = 90 deg)"
    r.add(
        "omega_g: the geometric phase rate",
        theory.omega_g,
        "rad/s",
        "formula",
        f"-(1/T) int A.s_dot / I dt over {paper_gait}",
    )
    r.add("<I0>: the averaged moment of inertia", theory.I0, "kg m^2", "formula", paper_gait)
    r.add(
        "|alpha_ddot| = tau_C0: the cutoff friction",
        theory.alpha_ddot,
        "kg m^2/s^2",
        "formula",
        "the rate of the internal momentum where it vanishes, " + paper_gait,
    )
    r.add(
        "tau_g = m_s g R sin(theta_g): the tilt's torque constant",
        theory.tau_g,
        "kg m^2/s^2",
        "formula",
        "the paper states it for its own robot (SI S6 caption), with its measured theta_g",
        paper=REPORTED["s6_tau_g"],
    )
    r.add(
        "phi_ss by the paper's first-order formula (Eq. 4), sharp Coulomb",
        theory.phi_ss,
        "rad",
        "formula",
        "tau_C = the paper's Fig. 4a friction",
    )
    r.add(
        "phi_ss by the averaged smoothed law",
        smooth.phi_ss_general,
        "rad",
        "averaged law",
        "tau_C = the paper's Fig. 4a friction",
    )
    r.add("L_ss = -<I0> omega_g", theory.L_ss, "kg m^2/s", "formula", paper_gait)
    r.add(
        "-phi_ss/L_ss = 4 tau_C/(T |alpha_ddot| tau_g)",
        theory.ratio,
        "rad s/(kg m^2)",
        "formula",
        "tau_C = the paper's Fig. 4a friction",
    )
    r.add(
        "envelope period 2 pi sqrt(<I0>/tau_g) of the paper's gait",
        theory.envelope_period,
        "s",
        "formula",
        "the swimming gait's well; SI S5's null gait has its own (fig. s5)",
    )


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
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in cells]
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
