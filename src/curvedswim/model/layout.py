"""Reading and validating layout files (the TOML schema of docs/layouts.md).

A layout says where the point masses sit on the surface as SymPy expressions
in the shape variables, which rigid parts move with the body, and the numbers
(SI units) of every parameter.  Loading parses every expression once, checks
it, and returns a frozen :class:`Layout`; nothing downstream re-reads the file.
The parser is :mod:`curvedswim.model.layout_parser`.

A text that passed every check once is recorded in the model cache under its SHA-256
(:func:`curvedswim.store.model_cache.store_checks`); loading it again skips SymPy: its name,
motion, surface and shape are read at once and its expressions parsed when first used
(``Layout.deferred``).  A text without a record is checked in full.

Every problem is raised as one :class:`LayoutError` naming the file, the key
and what is wrong.

>>> layout = load_layout("paper2022")
>>> [variable.name for variable in layout.shape]
['theta_h', 'theta_v']
>>> layout.values[layout.radius]
0.46
"""

from __future__ import annotations

import dataclasses
import hashlib
import tomllib
from importlib import resources
from pathlib import Path


from ..files import read_text
from .layout_box import check_on_surface
from .layout_parser import Parser
from .layout_schema import SHIPPED, Layout, LayoutError
from .shipped import shipped_layouts
from .source import source_digest

__all__ = ["load_layout", "read_layout_text"]

def load_layout(name_or_path: str | Path) -> Layout:
    """Load a shipped layout by NAME, or any layout file by path.

    A str that is exactly a shipped layout's name (``shipped_layouts()``) is that layout, even
    where a file of that name exists; anything else, and every Path, is a file's path
    (:func:`read_layout_text`).

    A text never loaded before is parsed and checked in full (every key, every expression, and
    :func:`~curvedswim.model.layout_box.check_on_surface` over the shape box); when all of that
    passes, the checks' results are kept in the model cache under the text's SHA-256
    (:func:`curvedswim.store.model_cache.store_checks`).  A text whose record is there was checked
    already: it is read without SymPy, and its expressions are parsed when first used.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A shipped layout's name, or the path of a layout .toml file.

    Returns
    -------
    Layout
        The frozen, checked layout (its parameters' values in SI units: m, kg, kg m^2).

    Raises
    ------
    LayoutError
        One line naming the file, the key and what is wrong.
    """
    from ..store import model_cache

    text, source = read_layout_text(name_or_path)
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as problem:
        # tomllib's message is the problem and where; it can quote a key or a character, so it
        # is cut short, never the file's text
        what, at, where = str(problem).rpartition(" (at ")
        what, where = (what, f" at {where[:-1]}") if at else (where, "")
        what = what if len(what) <= 80 else what[:77] + "..."
        raise LayoutError(source, "", f"not a valid TOML file ({what}{where})") from None
    except RecursionError:
        raise LayoutError(source, "", "not a valid TOML file (nested too deeply)") from None
    content_hash = hashlib.sha256(text.encode("utf-8")).hexdigest()
    parser = Parser(table, source)
    code = source_digest()
    if model_cache.checks(content_hash, code=code) is not None:
        return parser.outline(content_hash)
    layout = dataclasses.replace(parser.parsed(), content_hash=content_hash)
    model_cache.store_checks(content_hash, check_on_surface(layout), code=code)
    return layout


def read_layout_text(name_or_path) -> tuple[str, str]:
    """The text of a layout and the name of where it came from, unparsed.

    Only a regular file is read (not a FIFO, a device or a folder), and at most
    ``limit("layout_bytes")`` of it; it must be UTF-8 (a byte-order mark is dropped).  A
    message names the path and the problem, never the file's contents.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A str that is exactly a shipped layout's name is that layout; anything else is the
        path of a file.

    Returns
    -------
    text : str
        The layout's TOML text.
    source : str
        ``NAME (shipped layout)`` for a shipped one, else the path as given (``./`` in front
        when it would end like a shipped layout's source, so that no file passes for one).

    Raises
    ------
    LayoutError
        No such layout or file, not a regular file, too large, or not UTF-8.
    """
    if isinstance(name_or_path, str) and name_or_path in shipped_layouts():
        shipped = resources.files("curvedswim") / "layouts" / f"{name_or_path}.toml"
        return shipped.read_text(encoding="utf-8"), f"{name_or_path}{SHIPPED}"
    path = Path(name_or_path)
    source = str(path)
    if source.endswith(SHIPPED) and "/" not in source:
        source = f"./{source}"
    if isinstance(name_or_path, str) and path.suffix != ".toml" and "/" not in name_or_path:
        if not path.exists():
            raise LayoutError(
                source,
                "",
                f"no such layout; shipped layouts are {', '.join(shipped_layouts())}, "
                "or give a path to a .toml file",
            )

    def refuse(problem):
        raise LayoutError(source, "", problem) from None

    return read_text(path, "layout_bytes", refuse), source
