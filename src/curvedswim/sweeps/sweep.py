"""Sweeps: one scenario run for many values of one of its parameters.

The swept parameter is an input of one compiled integrator, so every value runs
the same C code; batches of runs go through CasADi ``map`` over threads (all
cores by default).  After each batch the results table is rewritten atomically,
so a sweep stopped with Ctrl-C keeps the runs it finished, and ``resume=True``
runs only the values the table lacks.  The first batch is one run per thread,
so the first rows land soon; later batches are sized to take about
:data:`BATCH_SECONDS`.

The table (CSV) has one row per value, with the columns of :data:`COLUMNS`,
after a first comment line ``# curvedswim sweep {JSON}`` that holds the layout
(its name and ``layout_hash``, the SHA-256 of its file), ``gait_hash`` (the
gait's content hash), the parameter, the fixed settings and the package
``version``, so a resumed sweep can check that it continues the same study:
the same model, not merely the same names.  While a sweep writes a table it
holds an advisory lock on ``.NAME.lock`` beside the real file (symbolic links
resolved), so a second sweep of the same table -- also when named through a link --
is refused instead of overwriting the first one's rows.

``steady=True`` (``sweep --steady``): rows from periodic orbits, any friction law, with
STEADY_COLUMNS (:mod:`curvedswim.sweeps.steady`); steady and transient never resume each other.
"""

from __future__ import annotations

import csv
import errno
import fcntl
import io
import json
import math
import os
import re
import stat
import time
from contextlib import contextmanager
from functools import partial
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..files import make_folder, new_figure, read_regular, save_figure, write_atomic
from ..limits import limit
from ..paper import SWEEPABLE_GAIT
from ..scenario import SWEEPABLE, Scenario
from ..dynamics.schemes import fixed_step_schemes
from ..dynamics.environment import environment_parameters
from ..dynamics.march import uniform_grid
from ..dynamics.simulate import SimulationError, steady_state
from .march import checked_runs, sweep_march
from .table import BATCH_SECONDS, COLUMNS, MAXIMUM_BATCH, STEADY_COLUMNS, SweepError

__all__ = [
    "COLUMNS",
    "STEADY_COLUMNS",
    "SweepError",
    "SweepInterrupted",
    "SweepResult",
    "parse_values",
    "plot_sweep",
    "read_header",
    "read_table",
    "run_sweep",
]

FLOAT_COLUMNS = ("value", "phi_end", "L_end", "phi_ss", "L_ss", "t_end")
FINITE_COLUMNS = (
    "value",
    "t_end",
)  # the others are nan (too short a run) or inf (a run that blew up) at worst
# A float as repr writes it (and as other CSV writers do): no '1_0', no spaces, no 'Infinity'.
FLOAT_CELL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|nan|-?inf")
HEADER_TAG = "# curvedswim sweep "
SAMPLES_PER_PERIOD = (
    16  # enough for the cycle averages (Hermite error ~1e-6 of phi_ss), a quarter of simulate's
)
MAXIMUM_VALUES = (
    100_000  # per sweep: a bigger one is a typing mistake (a 3e8-value range took 8.9 GB)
)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep, saying what was kept.

    path: the table holding the finished runs (None: no table was written);
    kept: the rows in it; ran: how many of them this call finished, of ``todo``.
    """

    def __init__(self, path: Path | None, kept: int, ran: int, todo: int):
        self.path, self.kept, self.ran, self.todo = path, kept, ran, todo
        if path is None:
            summary = "interrupted before any run finished; no table was written"
        else:
            summary = (
                f"interrupted; {path} keeps {kept} finished run(s), {ran} of them from this call "
                f"(of {todo} to do)"
            )
        super().__init__(summary)


@dataclass
class SweepResult:
    """The rows of a sweep, in the order of its values, and what was run now."""

    parameter: str
    rows: list  # dicts with the keys of COLUMNS
    ran: int  # runs done by this call (the others came from the table being resumed)
    path: Path | None
    steady: bool = False  # rows from periodic orbits (sweep_steady), with STEADY_COLUMNS
    notes: list = field(default_factory=list)  # steady: (value, kind, sentence) of this call

    def column(self, name) -> np.ndarray:
        return np.array([float(row[name]) for row in self.rows])


def parse_values(text: str) -> list[float]:
    """``"a,b,c"``, ``"start:stop:count"`` (evenly spaced) or ``"log:start:stop:count"``.

    At most :data:`MAXIMUM_VALUES` values; the count is checked before anything is allocated.
    """
    try:
        if text.count(":") >= 2:
            parts = text.split(":")
            spacing = parts.pop(0) if parts[0] in ("lin", "log") else "lin"
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise SweepError(f"a range needs at least one value, not {count} ({text!r})")
            _check_count(count, text)
            if spacing == "log":
                if start <= 0 or stop <= 0:
                    raise SweepError(f"a log range needs positive ends, not {text!r}")
                values = np.geomspace(start, stop, count)
            else:
                values = np.linspace(start, stop, count)
        else:
            parts = [part for part in text.split(",") if part.strip()]
            _check_count(len(parts), text)
            values = [float(part) for part in parts]
    except SweepError:
        raise
    except ValueError:
        raise SweepError(
            f"values must be 'a,b,c', 'start:stop:count' or 'log:start:stop:count', not {text!r}"
        ) from None
    values = [float(value) for value in values]
    if not values:
        raise SweepError("no values to sweep")
    bad = [value for value in values if not math.isfinite(value)]
    if bad:
        raise SweepError(f"sweep values must be finite, not {bad[0]}")
    return values


def _check_count(count: int, text: str):
    if count > MAXIMUM_VALUES:
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise SweepError(
            f"{count} values ({shown!r}); a sweep takes at most {MAXIMUM_VALUES}: "
            "split it into several tables"
        )


def table_header(layout, parameter: str, scenario: Scenario) -> dict:
    """What a table records of its sweep: the keys ``layout``, ``parameter`` and ``scenario``
    (the settings but the swept one) that scripts read, and the contents that decide
    whether a resumed sweep continues the same study: ``layout_hash``, ``gait_hash``
    (None when the gait's own parameter is swept: then the gait is the sinusoid that
    the settings and the layout define) and the package ``version``."""
    fixed = {key: value for key, value in scenario.as_dict().items() if key != parameter}
    gait_hash = None if parameter in SWEEPABLE_GAIT else scenario.build_gait(layout).content_hash
    return {
        "layout": layout.name,
        "layout_hash": layout.content_hash,
        "gait_hash": gait_hash,
        "parameter": parameter,
        "scenario": fixed,
        "version": __version__,
    }


def header_differences(table: dict, now: dict) -> list[str]:
    """What differs between a table's header and this sweep's, in words; [] when it is the same
    study.  The gait's spec string (such as file:g.csv) is not compared when both record the
    gait's content hash: the content decides."""
    steady = table.get("steady") is True
    if steady != (now.get("steady") is True):
        kinds = ("a transient sweep (long runs)", "a steady sweep (periodic orbits, --steady)")
        return [f"the table is {kinds[steady]}, this one is {kinds[not steady]}"]
    differences = []
    for key, what in (("layout_hash", "layout"), ("gait_hash", "gait")):
        if key not in table:
            differences.append(
                f"the table records no {key} (it was written by an older curvedswim), so its "
                f"{what} cannot be checked"
            )
        elif table[key] != now[key]:
            differences.append(
                f"the {what}'s content differs (the table was made from a {what} with hash "
                f"{_short_hash(table[key])}, this one is {_short_hash(now[key])})"
            )
    for key in ("layout", "parameter", "version", "grid", "values"):  # the last two: grids'
        if table.get(key) != now.get(key):
            differences.append(
                f"{key}: {_shown(table.get(key))} in the table, {_shown(now.get(key))} now"
            )
    content_decides = table.get("gait_hash") is not None and now["gait_hash"] is not None
    for section in ("scenario", "steady_settings") if steady else ("scenario",):
        table_settings = table.get(section) if isinstance(table.get(section), dict) else {}
        for key in sorted(set(table_settings) | set(now[section])):
            if key == "gait" and content_decides:
                continue
            if table_settings.get(key) != now[section].get(key):
                differences.append(
                    f"{section}.{key}: {_shown(table_settings.get(key))} in the table, "
                    f"{_shown(now[section].get(key))} now"
                )
    return differences


def _short_hash(digest) -> str:
    return "none" if digest is None else f"{digest[:12]}..."


def _shown(value) -> str:
    """A header value as a person writes it: 1500 for 1500.0, none for a missing one."""
    if value is None:
        return "none"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def read_table(path, *, steps: int | None = None, t_end: float | None = None) -> tuple[dict, list]:
    """(header, rows) of a sweep table, every cell checked.

    A cell that the writer cannot have written (a float column that is not a number,
    steady_converged not True or False, steps not a whole number), a value given
    twice, or, with ``steps`` and ``t_end``, a row run on another time grid is a
    SweepError naming the file, the line and the column: a resumed sweep must not
    carry on a row that a plot would trip over after the whole run.  A steady table has
    STEADY_COLUMNS and cells that agree (sweep_steady); t_end is the period there.
    """
    path = Path(path)
    lines = _table_text(path).splitlines()
    header = _parse_header(path, lines[0] if lines else "")
    columns = STEADY_COLUMNS if header.get("steady") is True else COLUMNS
    reader = csv.DictReader(lines[1:])
    try:
        return header, _checked_rows(path, reader, columns, steps, t_end)
    except csv.Error as problem:  # a field over csv.field_size_limit, a NUL byte, ...
        raise SweepError(
            f"{path}: line {reader.line_num + 1} is not CSV a sweep writes ({problem})"
        ) from None


def _checked_rows(path: Path, reader: csv.DictReader, columns, steps, t_end) -> list:
    """The rows of ``reader`` (the table after its header line), every cell checked."""
    if reader.fieldnames is None or tuple(reader.fieldnames) != columns:
        raise SweepError(f"{path}: line 2: the columns must be {','.join(columns)}")
    rows, lines_of_values = [], {}
    for row in reader:
        number = reader.line_num + 1  # the reader starts at line 2 (and skips blank lines)
        if None in row or any(value is None for value in row.values()):
            raise SweepError(
                f"{path}: line {number} is not a complete row of {len(columns)} columns"
            )
        check_cells(f"{path}: line {number}", row, steps, t_end, columns is STEADY_COLUMNS)
        value = float(row["value"])
        if value in lines_of_values:
            raise SweepError(
                f"{path}: line {number}: the value {row['value']} is already on line "
                f"{lines_of_values[value]}"
            )
        lines_of_values[value] = number
        rows.append(row)
    return rows


def read_header(path) -> dict:
    """The header of a sweep table (its first line), without reading the rows."""
    path = Path(path)
    return _parse_header(path, _table_text(path).partition("\n")[0].rstrip("\r"))


def _table_text(path: Path) -> str:
    """The text of a sweep table: a regular file (a FIFO or a device is refused, not read) of
    at most the limit table_bytes, in UTF-8."""
    try:
        return _decoded(path, read_regular(path, int(limit("table_bytes"))))
    except OSError as problem:
        raise SweepError(f"cannot read the sweep table {path}: {_reason(problem)}") from None


def _decoded(path: Path, content: bytes) -> str:
    try:
        return content.decode("utf-8")
    except UnicodeDecodeError as problem:
        raise SweepError(
            f"{path}: byte {problem.start + 1} is not UTF-8 text, so not a table a sweep wrote"
        ) from None


def _reason(problem: OSError) -> str:
    return problem.strerror or str(problem)


def _parse_header(path: Path, line: str) -> dict:
    if not line.startswith(HEADER_TAG):
        raise SweepError(
            f"{path}: line 1 is not a curvedswim sweep header ({HEADER_TAG.strip()} ...)"
        )
    try:
        header = json.loads(line[len(HEADER_TAG) :])
    except json.JSONDecodeError as problem:
        raise SweepError(
            f"{path}: line 1: the sweep header is not valid JSON ({problem.msg})"
        ) from None
    if not isinstance(header, dict):
        raise SweepError(f"{path}: line 1: the sweep header must be a JSON object {{...}}")
    return header


def check_cells(where: str, row: dict, steps, t_end, steady: bool = False):
    """SweepError naming ``where`` and the column of the first cell of ``row`` that is wrong."""

    def refuse(column, problem):
        raise SweepError(f"{where}, column {column}: {row[column]!r} {problem}")

    for column in FLOAT_COLUMNS + (STEADY_COLUMNS[len(COLUMNS) :] if steady else ()):
        if not FLOAT_CELL.fullmatch(row[column]):
            refuse(column, "is not a number")
    for column in FINITE_COLUMNS:
        if not math.isfinite(float(row[column])):
            refuse(column, "is not a finite number")
    if row["steady_converged"] not in ("True", "False"):
        refuse("steady_converged", "is not True or False")
    if not re.fullmatch(r"[0-9]+", row["steps"]):
        refuse("steps", "is not a whole number of steps")
    grid, end = ("period / dt", "'s period is") if steady else ("t_end / dt", " ends at t_end =")
    if steps is not None and int(row["steps"]) != steps:
        refuse(
            "steps",
            f"steps, but this sweep takes {steps} ({grid}): the row was run on another grid",
        )
    if t_end is not None and float(row["t_end"]) != t_end:
        refuse("t_end", f"s, but this sweep{end} {t_end!r} s")
    if steady:
        check_steady_row(row, refuse)


def check_steady_row(row: dict, refuse):
    """``refuse(column, problem)`` (it raises) where the cells of a steady row, numbers already
    checked, contradict each other: an attracting orbit has floquet_max < 1 and a finite L_ss;
    without one phi_ss and L_ss are nan."""
    if row["steady_converged"] == "True":
        if not float(row["floquet_max"]) < 1:
            refuse("floquet_max", "is not below 1, but steady_converged says the orbit attracts")
        if not math.isfinite(float(row["L_ss"])):
            refuse("L_ss", "is not finite, but steady_converged says an orbit attracts")
        return
    for column in ("phi_ss", "L_ss"):
        if not math.isnan(float(row[column])):
            refuse(column, "is a number, but steady_converged says no orbit attracts (nan)")


def write_table(path: Path, header: dict, rows: list, columns: tuple | None = None):
    """The table (header line, column names, rows of strings) at ``path``, atomically: by
    default the one-parameter sweep's columns, rows sorted by value; a grid's ``columns``
    (one per parameter, then the results) keep the rows in the order given."""
    if columns is None:
        columns = STEADY_COLUMNS if header.get("steady") else COLUMNS
        rows = sorted(rows, key=lambda row: float(row["value"]))
    buffer = io.StringIO()
    buffer.write(HEADER_TAG + json.dumps(header, sort_keys=True) + "\n")
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(path, buffer.getvalue())


def run_sweep(
    numeric,
    scenario: Scenario,
    parameter: str,
    values,
    *,
    out=None,
    resume: bool = False,
    workers: int | None = None,
    batch: int | None = None,
    progress: bool = True,
    compile: bool = True,
    steady: bool = False,
) -> SweepResult:
    """Run ``scenario`` for each value of ``parameter`` on the model ``numeric``, with its
    fixed-step method (euler or rk4), every value through one compiled integrator; or,
    with ``steady``, solve each value's periodic orbit (sweep_steady).

    Parameters
    ----------
    numeric : NumericModel
        The body (``Swimmer.numeric`` of a rotation_z layout).
    scenario : Scenario
        The fixed settings; ``parameter`` takes each of ``values`` in turn.
    parameter : str
        One of SWEEPABLE (an environment number, phi0, L0 or a sinusoid's number).
    values : sequence of float
        Distinct values (``parse_values`` reads the CLI's forms).
    out : str or Path, optional
        The CSV table, rewritten atomically after each batch and locked against a second
        sweep while this one runs.
    resume : bool
        Keep the rows the table already has (SweepError naming what differs if it holds
        another study, by content) and run the other values.
    workers : int, optional
        Threads (default: all cores; ``steady``: 1, or segments of a batch side by side).
    batch : int, optional
        Runs per batch (default: one per thread, or 4 orbits, then about BATCH_SECONDS).
    progress : bool
        A bar of the runs done.
    compile : bool
        Compile the integrator to C.
    steady : bool
        Fill phi_ss and L_ss from periodic orbits, followed from value to value (any
        friction law; not phi0 or L0; t_end is not used), with the columns STEADY_COLUMNS.

    Returns
    -------
    SweepResult
        The rows of all values, in order; Ctrl-C raises :class:`SweepInterrupted` (a
        KeyboardInterrupt) saying what ``out`` keeps.
    """
    values = _checked_sweep(scenario, parameter, values, steady)
    layout = numeric.layout
    path = None if out is None else Path(out)
    header = table_header(layout, parameter, scenario)
    if steady:
        from . import steady as sweep_steady

        header, steps, t_end = sweep_steady.prepared(header, parameter, scenario, layout)
    else:
        t_end = scenario.t_end
        steps = uniform_grid(t_end, scenario.dt, error=SimulationError).steps
    with table_lock(path):
        kept, ran, todo, notes = 0, 0, [], []
        try:
            rows = _rows_to_keep(path, header, resume, steps, t_end)
            kept = len(rows)
            todo = [value for value in values if value not in rows]
            gaits = dict(zip(todo, checked_runs(scenario, parameter, todo, layout, numeric)))
            run, next_size, size, notes = _runner(
                numeric, scenario, parameter, gaits, compile, steady, workers, batch
            )
            bar = progress_bar(len(todo), parameter, progress, "orbit" if steady else "run")
            try:
                while ran < len(todo):
                    chunk = todo[ran : ran + size]
                    started = time.perf_counter()
                    rows.update(run(chunk))
                    if path is not None:
                        write_table(path, header, list(rows.values()))
                        kept = len(rows)
                    ran += len(chunk)
                    if bar:
                        bar.update(len(chunk))
                    if batch is None:
                        size = next_size(time.perf_counter() - started, len(chunk))
            finally:
                if bar:
                    bar.close()
        except KeyboardInterrupt:
            table = path if path is not None and path.exists() else None
            raise SweepInterrupted(table, kept if table else 0, ran, len(todo)) from None
    return SweepResult(parameter, [rows[v] for v in values], len(todo), path, steady, notes)


def _checked_sweep(scenario: Scenario, parameter: str, values, steady: bool) -> list:
    """The values as floats; SweepError for a parameter that cannot be swept, a method that
    is not fixed-step, a sharp law without ``steady``, or values that repeat."""
    if parameter not in SWEEPABLE:
        raise SweepError(
            f"cannot sweep {parameter!r}: the sweepable parameters are {', '.join(SWEEPABLE)}"
        )
    scenario.check_gait_parameters((parameter,), SweepError)
    if scenario.method not in fixed_step_schemes():
        raise SweepError(
            f"a sweep runs a fixed-step method ({', '.join(fixed_step_schemes())}), "
            f"not {scenario.method!r}"
        )
    if scenario.sharp_friction and not steady:  # the law's own word: stick-slip events
        raise SweepError(
            f"a transient sweep runs smooth laws ({scenario.friction} is sharp); for sharp "
            "Coulomb give --steady"
        )
    values = [float(value) for value in values]
    if len(set(values)) != len(values):
        raise SweepError("the sweep values repeat")
    return values


def _runner(numeric, scenario, parameter, gaits, compile, steady, workers, batch) -> tuple:
    """(run, next_size, size, notes) of a sweep: run(chunk) -> {value: row}, next_size(seconds,
    count) -> the next batch's size, the first batch's size and the list the notes gather
    in (steady sweeps; [] for transients)."""
    requested, workers = workers, max(1, workers or os.cpu_count() or 1)
    if steady:
        from . import steady as sweep_steady

        batches = sweep_steady.SteadyBatches(  # one thread unless asked: see steady_curve
            numeric, scenario, parameter, gaits, compile, requested or 1
        )
        return batches.run, batches.next_size, batch or sweep_steady.FIRST_BATCH, batches.notes
    periods = [gait.period for gait in gaits.values()] or [scenario.period]
    integrator = sweep_march(  # one compiled march, the value its input
        numeric, scenario, parameter, gaits, min(periods) / SAMPLES_PER_PERIOD, compile
    )
    run = partial(_run_batch, integrator, scenario, parameter, gaits=gaits, workers=workers)
    next_size = partial(_next_batch_size, workers * integrator.lanes)
    return run, next_size, batch or workers, []  # the first rows soon: one run per thread


def _rows_to_keep(path: Path | None, header: dict, resume: bool, steps, t_end) -> dict:
    """value -> row of the table being resumed ({} for a new one); SweepError if the table
    exists without ``resume``, or holds another study, or has a row this sweep cannot keep."""
    if path is None or not path.exists():
        return {}
    if not resume:
        raise SweepError(f"{path} exists: give --resume to continue it, or another --out")
    differences = header_differences(read_header(path), header)
    if differences:
        raise SweepError(
            f"{path} holds another sweep: {'; '.join(differences)}; "
            "choose another --out or drop --resume"
        )
    _, rows = read_table(path, steps=steps, t_end=t_end)
    return {float(row["value"]): row for row in rows}


def _run_batch(
    integrator, scenario: Scenario, parameter: str, chunk: list, gaits: dict, workers: int
) -> dict:
    """value -> table row of each value of ``chunk``, run side by side on ``workers`` threads."""
    states = np.zeros((5, len(chunk)))
    for name, row in {"phi0": 1, "L0": 2}.items():
        states[row] = [value if parameter == name else getattr(scenario, name) for value in chunk]
    samples = integrator.run(states, np.array([chunk]), workers)
    t = samples[:, 0, 0] / integrator.steps * scenario.t_end  # the same grid for every run
    rows = {}
    for column, value in enumerate(chunk):
        phi, L, phi_integral, L_integral = samples[:, 1:, column].T
        steady = steady_state(t, phi, phi_integral, L, L_integral, gaits[value].period)
        rows[value] = {
            "value": repr(value),
            "phi_end": repr(float(phi[-1])),
            "L_end": repr(float(L[-1])),
            "phi_ss": repr(steady.phi_ss),
            "L_ss": repr(steady.L_ss),
            "steady_converged": str(steady.converged),
            "t_end": repr(float(t[-1])),
            "steps": str(integrator.steps),
        }
    return rows


def _next_batch_size(workers: int, seconds: float, runs: int) -> int:
    """Runs for the next batch: whole rounds of one run per thread (``workers``: runs in a
    round, the threads times the runs a thread steps side by side), as many as fill about
    BATCH_SECONDS at the pace of the last batch (``runs`` runs in ``seconds``), at least
    one round and at most MAXIMUM_BATCH runs."""
    seconds_per_round = seconds / math.ceil(runs / workers)
    rounds = max(1, int(BATCH_SECONDS / max(seconds_per_round, 1e-6)))
    return max(workers, min(rounds * workers, MAXIMUM_BATCH))


@contextmanager
def table_lock(path: Path | None):
    """Hold an exclusive advisory lock (flock) on ``.NAME.lock`` beside the table ``path``
    while the block runs; SweepError naming the holder's pid if another sweep has it.

    The lock belongs to the real file (``os.path.realpath``): a table named through a
    symbolic link, or in a folder reached through one, takes the same lock as the table
    named directly.  The table is replaced by rename at every write, so it cannot carry
    the lock itself.  The lock file is removed on release, while still locked; a sweep
    that locked a file just removed notices (its device and inode are no longer the
    path's) and locks the new one, so two sweeps never both hold a lock.  A lock file
    left by a killed sweep holds no lock (the kernel drops it with the process): the
    next sweep takes it and removes it on release.  A lock path that is a symbolic link
    or not a regular file is refused rather than followed.
    """
    if path is None:
        yield
        return
    real = Path(os.path.realpath(path))
    lock_path = real.parent / f".{real.name}.lock"
    make_folder(lock_path.parent, str(path), SweepError)
    while True:
        try:
            descriptor = os.open(
                lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644
            )
        except OSError as error:
            if error.errno == errno.ELOOP:
                raise SweepError(
                    f"{path}: its lock file {lock_path} is a symbolic link, which is not "
                    "followed; remove it"
                ) from None
            raise SweepError(
                f"{path}: cannot open its lock file {lock_path} ({error.strerror})"
            ) from None
        locked = os.fstat(descriptor)
        if not stat.S_ISREG(locked.st_mode):
            os.close(descriptor)
            raise SweepError(f"{path}: its lock file {lock_path} is not a regular file; remove it")
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(descriptor, 32).decode("ascii", "replace").strip()
            os.close(descriptor)
            holder = holder if holder.isdigit() else "unknown"
            raise SweepError(
                f"{path} is being written by another sweep (pid {holder}); wait for it or "
                "choose another --out"
            ) from None
        try:
            now = os.stat(lock_path, follow_symlinks=False)
            current = (now.st_dev, now.st_ino) == (locked.st_dev, locked.st_ino)
        except FileNotFoundError:
            current = False
        if current:
            break
        os.close(descriptor)  # the file was removed (and maybe made anew) meanwhile
    try:
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"{os.getpid()}\n".encode("ascii"))
        yield
    finally:
        lock_path.unlink(missing_ok=True)  # before unlocking: a waiter then sees a new inode
        os.close(descriptor)


def progress_bar(total: int, parameter: str, enabled: bool, unit: str = "run"):
    """A bar of the runs (or orbits) done, with their rate and the time left; None when off or
    nothing to run."""
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"sweep {parameter}", unit=unit, leave=False)


# The units of the swept numbers that are not a law's (those come from the law registries).
OTHER_UNITS = {"phase_offset_deg": "deg", "period": "s", "phi0": "rad", "L0": "kg m$^2$/s"}


def parameter_unit(name: str) -> str:
    """The unit of a swept parameter for a figure's axis, in mathtext: an environment
    number's from its law's registry (``Parameter.unit_mathtext``), else OTHER_UNITS (rad
    for the amplitudes and the centre)."""
    parameter = environment_parameters().get(name)
    return parameter.unit_mathtext if parameter else OTHER_UNITS.get(name, "rad")


def plot_sweep(result: SweepResult, path, scenario: Scenario | None = None):
    """phi_ss and L_ss against the swept parameter, written atomically."""
    values = result.column("value")
    figure, (upper, lower) = new_figure(2, 1, sharex=True, figsize=(7, 6))
    converged = np.array([row["steady_converged"] == "True" for row in result.rows])
    for axis, column, label in (
        (upper, "phi_ss", r"$\phi_{ss}$ (rad)"),
        (lower, "L_ss", r"$L_{ss}$ (kg m$^2$/s)"),
    ):
        data = result.column(column)
        axis.plot(values, data, "-", color="0.7", lw=1)
        axis.plot(values[converged], data[converged], "o", color="k", ms=4, label="converged")
        if (~converged).any():
            axis.plot(
                values[~converged], data[~converged], "x", color="tab:red", label="not converged"
            )
        axis.set_ylabel(label)
        axis.axhline(0, color="0.85", lw=0.8)
        axis.legend(loc="best")
    lower.set_xlabel(f"{result.parameter} ({parameter_unit(result.parameter)})")
    if len(values) > 2 and values.min() > 0 and values.max() / values.min() > 50:
        lower.set_xscale("log")
    if scenario is not None:
        how = "periodic orbits" if result.steady else f"steady state after {scenario.t_end:g} s"
        upper.set_title(f"{how}, {scenario.method} h = {scenario.dt:g} s", fontsize=10)
    figure.tight_layout()
    save_figure(figure, path)
