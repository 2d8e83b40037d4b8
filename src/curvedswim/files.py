"""Writing results: files that appear whole (atomic), figures, CSV lines and generated/.

Every output of the package goes through :func:`write_atomic`, so a reader never
sees a half-written file and an interrupted run leaves the previous file intact.
An output path that cannot be written -- a folder, a device, a pipe, a full disk,
an unwritable folder -- is an :class:`OutputError` naming the path and the problem;
:func:`check_output` and :func:`distinct_outputs` find most of them before a long
computation starts instead of after it.  A temporary file carries the writing process's
pid and host in its name, so the next write to the same path removes the ones a killed
process left (:func:`write_atomic`).  :func:`read_regular` reads a file whole only when it
is a regular file of bounded size (never a FIFO or a device, optionally never a link).
"""

from __future__ import annotations

import errno
import os
import re
import stat
import tempfile
import time
from pathlib import Path
from .errors import CurvedswimError

__all__ = [
    "NotRegularFile",
    "OutputError",
    "check_output",
    "columns_csv_text",
    "csv_lines",
    "csv_table",
    "distinct_outputs",
    "figure_formats",
    "new_figure",
    "process_gone",
    "read_regular",
    "read_text",
    "remove_stale_temporaries",
    "safe_file_name",
    "save_figure",
    "stale_generated",
    "write_atomic",
    "write_columns_csv",
    "write_generated",
    "write_npz",
]


class OutputError(CurvedswimError):
    """An output path that cannot be written; the message, one line, names the path (and the
    command-line flag that gave it, when known) and the problem."""


class NotRegularFile(OSError):
    """A file :func:`read_regular` will not read: not a regular file (a FIFO, a device, a
    folder, a symbolic link when links are not followed), larger than allowed, or refused by
    the caller's ``check`` (a cache file not the user's own).  The message, one line, says
    which."""


# A temporary file of write_atomic (or a compile cache build folder) left this long untouched
# is stale whoever made it: its writer is gone or its pid was reused (a write of even a
# GB-sized table takes seconds, a compile minutes).
STALE_SECONDS = 3600.0

_FILE_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    """What a non-regular file is, in words, from its ``st_mode``."""
    return next((kind for is_kind, kind in _FILE_KINDS if is_kind(mode)), "not a regular file")


def _label(path, flag=None) -> str:
    """How a message names an output: ``--csv out/x.csv`` or just ``out/x.csv``."""
    return f"{flag} {path}" if flag else str(path)


def _write_target(path: Path, label: str) -> tuple[Path, os.stat_result | None]:
    """(the file a write to ``path`` replaces, its stat or None when absent).

    A symbolic link is followed to its target, so that writing replaces the target and keeps
    the link; the target must be a regular file or absent (in an existing folder).  Anything
    else that exists -- folder, device, FIFO, socket -- is refused: replacing it by a regular
    file would destroy it, and writing into it is not what an output file means.
    """
    through_link = path.is_symlink()
    target = Path(os.path.realpath(path)) if through_link else path
    if target.is_symlink():
        raise OutputError(f"{label}: is a symbolic link that does not resolve (a loop)")
    try:
        status = target.stat()
    except (FileNotFoundError, NotADirectoryError):
        if through_link and not target.parent.is_dir():
            raise OutputError(
                f"{label}: is a symbolic link to {target}, whose folder does not exist"
            ) from None
        return target, None
    except OSError as error:
        raise OutputError(f"{label}: cannot be examined ({error.strerror})") from None
    if not stat.S_ISREG(status.st_mode):
        link = f" (through the symbolic link to {target})" if through_link else ""
        raise OutputError(
            f"{label}: is {_kind(status.st_mode)}{link}, not a regular file; name a file to write"
        )
    return target, status


def _existing_ancestor(folder: Path, label: str) -> Path:
    """The nearest folder at or above ``folder`` that exists; something else there (a regular
    file, say) is an OutputError since no folder can be made below it."""
    while not os.path.lexists(folder):
        folder = folder.parent
    if not folder.is_dir():
        raise OutputError(f"{label}: {folder} is not a folder, so nothing can be written below it")
    return folder


def _host_tag() -> str:
    """This machine's name as it goes into a temporary file's name: letters, digits and -."""
    return re.sub(r"[^A-Za-z0-9-]", "-", os.uname().nodename)[:40]


def process_gone(pid: int) -> bool:
    """Whether no process ``pid`` runs on this machine (one of another user's still runs)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:  # PermissionError: it exists, and is not ours
        return False
    return False


def remove_stale_temporaries(target: Path) -> list:
    """Remove the temporary files that writes to ``target`` left behind: those named
    ``.NAME.PID@HOST.XXXXXXXX.tmp`` whose process (on this host) is gone, and any of
    ``.NAME.[PID@HOST.]XXXXXXXX.tmp`` untouched for :data:`STALE_SECONDS` (a pid may be
    reused; older versions put no pid in the name).  Returns the paths removed; a file that
    cannot be examined or removed is left alone (cleaning is a courtesy, not the write)."""
    pattern = re.compile(
        rf"\.{re.escape(target.name)}\.(?:(?P<pid>[0-9]+)@(?P<host>[A-Za-z0-9-]*)\.)?"
        r"[a-z0-9_]{8}\.tmp"
    )
    host, removed = _host_tag(), []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return removed
    for entry in entries:
        found = pattern.fullmatch(entry.name)
        if found is None:
            continue
        try:
            status = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(status.st_mode):
                continue
            pid = int(found["pid"]) if found["pid"] else None
            gone = (
                pid is not None
                and pid != os.getpid()
                and found["host"] == host
                and process_gone(pid)
            )
            if gone or time.time() - status.st_mtime > STALE_SECONDS:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def make_folder(folder: Path, label: str, error=OutputError) -> None:
    """Create ``folder`` and its missing parents; where that fails, ``error`` (an
    :class:`OutputError` unless the caller names its own class) saying ``label``: the
    folder and why."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as failure:
        raise error(f"{label}: cannot create the folder {folder} ({failure.strerror})") from None


def write_atomic(path: Path, content):
    """Write ``content`` (str, or bytes) to ``path`` so a reader never sees a half-written file.

    The content goes to a temporary file ``.NAME.PID@HOST.XXXXXXXX.tmp`` in the same
    folder, which then replaces ``path`` in one rename; the temporary files of earlier
    writes to ``path`` whose process was killed are removed first
    (:func:`remove_stale_temporaries`).  A symbolic link at ``path`` stays a link: its
    target is replaced.  An existing file keeps its permission bits; a new one gets 0666
    less the umask, as open() would.  A missing parent folder is created.  Anything that is
    not a regular file at ``path`` is refused, and every failure (a full disk, a read-only
    or unwritable folder, ...) is an :class:`OutputError` naming ``path``, with the
    temporary file removed.
    """
    path = Path(path)
    target, existing = _write_target(path, str(path))
    _existing_ancestor(target.parent, str(path))
    make_folder(target.parent, str(path))
    if existing is not None:
        mode = (
            existing.st_mode & 0o777
        )  # not set-user-id & co: the new file is ours, not its owner's
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    remove_stale_temporaries(target)
    temporary = None
    try:
        handle, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.{os.getpid()}@{_host_tag()}.", suffix=".tmp"
        )
        stream = (
            os.fdopen(handle, "wb")
            if isinstance(content, bytes)
            else os.fdopen(handle, "w", encoding="utf-8")
        )
        with stream:
            stream.write(content)
            stream.flush()
            os.fsync(
                stream.fileno()
            )  # a full disk shows here at the latest, before the old file is gone
        os.chmod(temporary, mode)  # mkstemp makes 0600
        os.replace(temporary, target)
    except BaseException as error:
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise OutputError(f"{path}: cannot be written ({error.strerror or error})") from None
        raise


def read_regular(path, most: int | None, *, follow_links: bool = True, check=None) -> bytes:
    """The bytes of the file ``path``, read only if it is a regular file of at most ``most``
    bytes (None: any size); else :class:`NotRegularFile` (a FIFO would block the read, a device
    such as /dev/zero would fill the memory).  With ``follow_links`` False a symbolic link is
    refused too, not followed.  ``check(status)``, given the open descriptor's ``os.stat_result``,
    returns what is wrong with the file (refused) or None.  Other failures are the OSError of
    the system call."""
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | (0 if follow_links else os.O_NOFOLLOW)
    try:
        descriptor = os.open(path, flags)  # O_NONBLOCK: opening a FIFO does not wait
    except OSError as error:
        if error.errno == errno.ELOOP and not follow_links:
            raise NotRegularFile("is a symbolic link, which is not followed") from None
        raise
    status = os.fstat(descriptor)  # before fdopen, which refuses a folder with its own error
    if not stat.S_ISREG(status.st_mode):
        problem = f"is {_kind(status.st_mode)}, not a regular file"
    else:
        problem = None if check is None else check(status)
    if problem is not None:
        os.close(descriptor)
        raise NotRegularFile(problem)
    with os.fdopen(descriptor, "rb") as stream:
        # st_size may lie (a file that grows, /proc)
        content = stream.read() if most is None else stream.read(most + 1)
    size = max(status.st_size, len(content))
    if most is not None and size > most:
        raise NotRegularFile(f"is {size} bytes or more, larger than the {most} bytes allowed")
    return content


def figure_formats() -> dict:
    """The file formats Matplotlib can write, suffix (without the dot) -> description."""
    from matplotlib.figure import Figure

    return Figure().canvas.get_supported_filetypes()


def _figure_format(path: Path, label: str) -> str:
    """The Matplotlib format of a figure file from its suffix (no suffix: png)."""
    suffix = path.suffix.lstrip(".").lower() or "png"
    formats = figure_formats()
    if suffix not in formats:
        raise OutputError(
            f"{label}: Matplotlib cannot write .{suffix} figures; use one of the suffixes "
            + ", ".join(f".{name}" for name in sorted(formats))
        )
    return suffix


def check_output(path, flag: str | None = None, *, figure: bool = False) -> None:
    """Raise :class:`OutputError` now if :func:`write_atomic` (or, with ``figure``,
    :func:`save_figure`) would certainly fail on ``path`` later, so that a bad output path
    stops a command before its computation rather than after it.

    ``-`` (standard output to Unix tools) is refused rather than taken for a file named
    ``-``; a verb that can print an output handles ``-`` before calling this.  The path
    must be absent or a regular file (or a symbolic link to one), its nearest
    existing ancestor a folder this process may write in, and a figure's suffix a format
    Matplotlib writes.  ``flag`` (e.g. ``"--csv"``) is named in the message.

    >>> check_output("results/run.csv", "--csv")
    >>> try:  # doctest: +ELLIPSIS
    ...     check_output("run.xyz", "--plot", figure=True)
    ... except OutputError as error:
    ...     print(error)
    --plot run.xyz: Matplotlib cannot write .xyz figures; use one of the suffixes ...
    """
    path = Path(path)
    label = _label(path, flag)
    if str(path) == "-":
        raise OutputError(f"{label}: this output cannot go to standard output ('-'); name a file")
    target, _ = _write_target(path, label)
    folder = _existing_ancestor(target.parent, label)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: the folder {folder} is not writable")
    if figure:
        _figure_format(path, label)


def distinct_outputs(named_paths: dict) -> None:
    """Raise :class:`OutputError` if two outputs, flag -> path (None: not asked for), name the
    same file -- also through a symbolic link or as ``./x`` and ``x`` -- since the second
    write would silently replace the first.

    >>> distinct_outputs({"--csv": "x", "--npz": "./x", "--plot": None})
    Traceback (most recent call last):
      ...
    curvedswim.files.OutputError: --csv and --npz both name x; give each output its own file
    """
    seen = {}
    for flag, path in named_paths.items():
        if path is None:
            continue
        resolved = os.path.realpath(path)
        if resolved in seen:
            first_flag, first_path = seen[resolved]
            raise OutputError(
                f"{first_flag} and {flag} both name {first_path}; give each output its own file"
            )
        seen[resolved] = (flag, path)


def columns_csv_text(columns: dict) -> str:
    """Named columns (name -> array (N,)) as CSV text with a header line, every number to
    full precision (17 significant digits)."""
    import numpy as np

    rows = np.column_stack([np.asarray(values, dtype=float) for values in columns.values()])
    lines = [",".join(columns)] + [",".join(f"{value:.17g}" for value in row) for row in rows]
    return "\n".join(lines) + "\n"


def write_columns_csv(path, columns: dict):
    """Write named columns (name -> array (N,)) as a CSV with a header line
    (:func:`columns_csv_text`), atomically."""
    write_atomic(path, columns_csv_text(columns))


def write_npz(path, arrays: dict, settings: dict):
    """Write arrays (name -> array) and the settings (a dict, stored as its repr) as NPZ,
    atomically."""
    import io

    import numpy as np

    buffer = io.BytesIO()
    np.savez(buffer, **arrays, settings=np.array(repr(settings)))
    write_atomic(path, buffer.getvalue())


def read_text(path, size_limit: str, fail) -> str:
    """The UTF-8 text of the untrusted file ``path`` (a layout, a gait, a recording), a leading
    byte-order mark dropped.

    It is read only if it is a regular file of at most ``limit(size_limit)`` bytes
    (:func:`read_regular`: a FIFO would block, /dev/zero fill the memory); otherwise
    ``fail(problem)`` raises the caller's error, with a one-line problem that never quotes the
    file's content (the limit's variable named when the size is the problem)."""
    from .limits import limit

    try:
        return read_regular(path, int(limit(size_limit))).decode("utf-8-sig")
    except FileNotFoundError:
        fail("no such file")
    except NotRegularFile as problem:
        lift = f" (set CURVEDSWIM_MAX_{size_limit.upper()} to allow more)"
        fail(f"{problem}{lift if 'larger' in str(problem) else ''}")
    except UnicodeDecodeError as problem:
        fail(f"is not UTF-8 text (byte {problem.start} cannot be decoded)")
    except ValueError:  # a NUL in the path
        fail("is not a file name (it holds a NUL character)")
    except OSError as problem:
        fail(f"cannot be read ({problem.strerror or problem})")


def csv_lines(path, fail, comments: bool = False):
    """(line number, stripped cells) of each non-blank line of a CSV file, in order (an
    iterator: a caller can check the header before the rows are split); with ``comments``
    lines starting with # are skipped too.  ``fail(problem)`` raises the caller's error.

    The file is read by :func:`read_text` (a regular file of at most ``limit("csv_bytes")``
    bytes, a byte-order mark dropped).  A message never quotes the file's content."""
    import csv
    import io

    text = read_text(path, "csv_bytes", fail)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for number, row in enumerate(reader, start=1):
            if any(cell.strip() for cell in row) and not (
                comments and row[0].lstrip().startswith("#")
            ):
                yield number, [cell.strip() for cell in row]
    except csv.Error as problem:
        fail(f"line {reader.line_num}: cannot be read as CSV ({str(problem)[:80]})")


def safe_file_name(text: str) -> str:
    """``text`` (a layout's free-text name) as a plain file name: letters, digits, ``_``, ``-``
    and ``.`` only, never starting with a dot, so ``../../x`` cannot leave the output folder.

    >>> safe_file_name("paper2022"), safe_file_name("../../x"), safe_file_name("my robot")
    ('paper2022', '_._.._x', 'my_robot')
    """
    cleaned = re.sub(r"[^A-Za-z0-9_.-]", "_", text)
    return "_" + cleaned[1:] if cleaned.startswith(".") else cleaned or "_"


def write_generated(derive, names, out) -> list:
    """Write the files ``derive(name)`` gives (file name -> text) for each layout into
    ``out``; returns the paths.  The derivation scripts' writer.  A file name that is not
    a plain name inside ``out`` is refused (OutputError)."""
    written = []
    for name in names:
        for file_name, text in derive(name).items():
            if file_name != safe_file_name(file_name):
                raise OutputError(
                    f"{out}: the generated file name {file_name!r} is not a plain file name"
                )
            write_atomic(Path(out) / file_name, text)
            written.append(Path(out) / file_name)
    return written


def stale_generated(derive, names, folder) -> list:
    """The file names of ``derive(name)`` that are missing from ``folder`` or differ from it."""
    folder = Path(folder)
    return [
        file_name
        for name in names
        for file_name, text in derive(name).items()
        if not (folder / file_name).is_file()
        or (folder / file_name).read_text(encoding="utf-8") != text
    ]


def csv_table(path, fail, example_header: str, required=()) -> tuple:
    """(header line number, header cells, [(line number, cells)] of the rows) of a CSV file with
    a header line, # comments allowed: the header must name every column once, and every name
    of ``required``, which is checked before the rows are read.  ``fail(problem)`` raises the
    caller's error; ``example_header`` shows what an empty file should have held."""
    lines = csv_lines(path, fail, comments=True)
    first = next(lines, None)
    if first is None:
        fail(
            f"the file is empty; expected a header line such as '{example_header}' and one row per "
            "sample"
        )
    header_line, header = first
    from collections import Counter

    counts = Counter(header)  # once: header.count per column was quadratic in the columns
    for position, column in enumerate(header):
        if not column:
            fail(f"line {header_line}: column {position + 1} of the header has no name")
        if counts[column] > 1:
            named = f"'{column}'" if column in required else f"{position + 1} (by position)"
            fail(f"line {header_line}: column {named} appears more than once in the header")
    missing = [name for name in required if name not in header]
    if missing:  # the header is not quoted: the file may be anything (/etc/passwd)
        fail(
            f"line {header_line}: missing column(s) {', '.join(repr(name) for name in missing)} "
            f"among the header's {len(header)}; expected a header such as '{example_header}'"
        )
    return header_line, header, list(lines)


def new_figure(rows: int = 1, columns: int = 1, *, figsize=(7, 4.5), **subplots):
    """(figure, axes): a Matplotlib Figure of its own, outside pyplot, so that drawing it
    neither opens a window nor changes the backend of a notebook that calls us."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize)
    return figure, figure.subplots(rows, columns, **subplots)


def save_figure(figure, path, dpi: int = 120):
    """Save a Matplotlib figure to ``path`` (its format from the suffix; none: png) atomically,
    with :func:`write_atomic`'s checks; a suffix Matplotlib cannot write is an
    :class:`OutputError` raised before the figure is drawn."""
    import io

    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=_figure_format(path, str(path)), dpi=dpi)
    write_atomic(path, buffer.getvalue())
