"""Writing results: files that appear whole (atomic), figures, CSV lines and generated/.

Every output of the package goes through :func:`write_atomic`, so a reader never
sees a half-written file and an interrupted run leaves the previous file intact.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["csv_lines", "new_figure", "save_figure", "stale_generated", "write_atomic", "write_generated"]


def write_atomic(path: Path, content):
    """Write ``content`` (str, or bytes) to ``path`` so a reader never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if isinstance(content, bytes):
            with os.fdopen(handle, "wb") as stream:
                stream.write(content)
        else:
            with os.fdopen(handle, "w", encoding="utf-8") as stream:
                stream.write(content)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # as open() would make it; mkstemp's is 0600
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def csv_lines(path, fail, comments: bool = False) -> list:
    """[(line number, stripped cells)] of the non-blank lines of a CSV file; with ``comments``
    lines starting with # are skipped too.  ``fail(problem)`` raises the caller's error."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8") as handle:
            lines = list(enumerate(csv.reader(handle), start=1))
    except FileNotFoundError:
        fail("no such file")
    except (OSError, UnicodeDecodeError, csv.Error) as problem:
        fail(f"cannot be read as CSV ({problem})")
    return [(number, [cell.strip() for cell in row]) for number, row in lines
            if any(cell.strip() for cell in row) and not (comments and row[0].lstrip().startswith("#"))]


def write_generated(derive, names, out) -> list:
    """Write the files ``derive(name)`` gives (file name -> text) for each layout into
    ``out``; returns the paths.  The derivation scripts' writer."""
    written = []
    for name in names:
        for file_name, text in derive(name).items():
            write_atomic(Path(out) / file_name, text)
            written.append(Path(out) / file_name)
    return written


def stale_generated(derive, names, folder) -> list:
    """The file names of ``derive(name)`` that are missing from ``folder`` or differ from it."""
    folder = Path(folder)
    return [file_name for name in names for file_name, text in derive(name).items()
            if not (folder / file_name).is_file() or (folder / file_name).read_text(encoding="utf-8") != text]


def new_figure(rows: int = 1, columns: int = 1, *, figsize=(7, 4.5), **subplots):
    """(figure, axes): a Matplotlib Figure of its own, outside pyplot, so that drawing it
    neither opens a window nor changes the backend of a notebook that calls us."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize)
    return figure, figure.subplots(rows, columns, **subplots)


def save_figure(figure, path, dpi: int = 120):
    """Save a Matplotlib figure to ``path`` (its format from the suffix) atomically."""
    import io

    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    write_atomic(path, buffer.getvalue())
