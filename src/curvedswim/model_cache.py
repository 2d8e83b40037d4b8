"""A cache of derived models, keyed by the layout's content, so a second command skips SymPy.

Deriving a layout's equations with SymPy costs a second or more; the results the commands
print (``Swimmer.summary()``, ``describe()``, ``latex()``) and the numeric model's CasADi
functions depend only on the layout's text, where it was read from (the LaTeX header and
the summary name it), the swimmer's kind and the versions of curvedswim, SymPy and CasADi.
:func:`key` hashes exactly those; an entry is one JSON file in
``curvedswim.codegen.cache_folder() / "models"`` named ``<key>_<SHA-256 of the file>.json``.

What is stored is data, never code: JSON text and numbers, and each CasADi function as
``casadi.Function.serialize()`` gives it.  Deserialising an SXFunction rebuilds its
expression graph (operation codes and constants, run by CasADi's virtual machine); CasADi's
format can also describe an ``External`` function, which names a shared library that would
be loaded, so :func:`functions` refuses any stream that is not a plain SXFunction before
CasADi reads it.  An entry whose name does not match its SHA-256, that does not parse or
that lacks a key is ignored with a RuntimeWarning (and removed); the caller derives again.
A cache folder that cannot be written is not an error: nothing is stored.
``$CURVEDSWIM_NO_MODEL_CACHE=1`` turns the cache off.

>>> import os, tempfile
>>> from curvedswim.layout import load_layout
>>> os.environ["CURVEDSWIM_CACHE"] = tempfile.mkdtemp()
>>> layout = load_layout("paper2022")
>>> load(layout, "rotation_z") is None
True
>>> entry = {"summary": {"a": 1.5}, "describe": "d", "latex": "l", "numeric": None}
>>> path = store(layout, "rotation_z", entry)
>>> load(layout, "rotation_z")["summary"]
{'a': 1.5}
>>> del os.environ["CURVEDSWIM_CACHE"]
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import warnings
from pathlib import Path

__all__ = ["ENTRY_KEYS", "enabled", "folder", "functions", "key", "load", "serialized", "store"]

FORMAT = 1  # the layout of an entry; a change of it changes every key
ENTRY_KEYS = ("format", "key", "summary", "describe", "latex", "numeric")
NUMERIC_KEYS = ("functions", "names", "total_mass", "radius")
_CLASS = b"SXFunction"  # the only kind of function an entry may hold


def enabled() -> bool:
    """False when ``$CURVEDSWIM_NO_MODEL_CACHE`` is set (to anything but "" or "0")."""
    return os.environ.get("CURVEDSWIM_NO_MODEL_CACHE", "") in ("", "0")


def folder() -> Path:
    """Where the entries live: ``cache_folder() / "models"``."""
    from .codegen import cache_folder

    return cache_folder() / "models"


def key(layout, kind: str) -> str:
    """The SHA-256 (hex) naming everything an entry depends on.

    Parameters
    ----------
    layout : Layout
        Its ``content_hash`` (the file's text) and ``source`` (printed in the results).
    kind : str
        The swimmer's kind (its motion: "rotation_z" or "so3").
    """
    import casadi
    import sympy

    from . import __version__

    parts = [
        f"format {FORMAT}",
        layout.content_hash,
        layout.source,
        kind,
        __version__,
        sympy.__version__,
        casadi.__version__,
    ]
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


def _refuse(path: Path, problem: str) -> None:
    warnings.warn(
        f"the cached model {path} {problem}: ignored and derived again",
        RuntimeWarning,
        stacklevel=3,
    )
    with contextlib.suppress(OSError):
        path.unlink()


def _valid(entry, name: str) -> bool:
    if not isinstance(entry, dict) or any(k not in entry for k in ENTRY_KEYS):
        return False
    numeric, texts = entry["numeric"], (entry["describe"], entry["latex"])
    return (
        entry["format"] == FORMAT
        and entry["key"] == name
        and isinstance(entry["summary"], dict)
        and all(isinstance(text, str) for text in texts)
        and (
            numeric is None or isinstance(numeric, dict) and all(k in numeric for k in NUMERIC_KEYS)
        )
    )


def load(layout, kind: str) -> dict | None:
    """The entry of ``layout`` for ``kind`` (a dict with ENTRY_KEYS), or None: none stored, the
    cache turned off, or every stored file refused (see the module docstring)."""
    if not layout.content_hash or not enabled():
        return None
    name = key(layout, kind)
    try:
        candidates = sorted(folder().glob(f"{name}_*.json"))
    except OSError:
        return None
    for path in candidates:
        try:
            data = path.read_bytes()
        except OSError:
            continue
        if hashlib.sha256(data).hexdigest() != path.stem[len(name) + 1 :]:
            _refuse(path, "does not match its SHA-256 checksum (truncated or changed)")
            continue
        try:
            entry = json.loads(data.decode("utf-8"))
        except ValueError:
            _refuse(path, "is not valid JSON")
            continue
        if not _valid(entry, name):
            _refuse(
                path, f"lacks one of the keys {', '.join(ENTRY_KEYS)} (or is of another format)"
            )
            continue
        return entry
    return None


def store(layout, kind: str, entry: dict) -> Path | None:
    """Write ``entry`` (summary, describe, latex and numeric: JSON-able) for ``layout``; returns
    the file, or None when the cache is off or its folder cannot be written."""
    from .files import OutputError, write_atomic

    if not layout.content_hash or not enabled():
        return None
    name = key(layout, kind)
    text = json.dumps(
        {"format": FORMAT, "key": name, **entry}, allow_nan=True
    )  # order kept: printed as it is
    path = folder() / f"{name}_{hashlib.sha256(text.encode('utf-8')).hexdigest()}.json"
    try:
        write_atomic(path, text)
    except (OutputError, OSError):
        return None
    return path


def serialized(functions) -> dict:
    """name -> ``casadi.Function.serialize()`` of each function (SXFunctions only)."""
    texts = {}
    for function in functions:
        if function.class_name() != _CLASS.decode():
            raise TypeError(
                f"only SXFunctions are cached, not {function.class_name()} {function.name()}"
            )
        texts[function.name()] = function.serialize()
    return texts


def _plain_sx(text: str) -> bool:
    """Whether a serialised stream is one SXFunction that names no other kind of function.
    CasADi writes each byte as two letters a-p (low nibble first); its header is 18 bytes,
    then the class name, length first (4 bytes, little-endian)."""
    if not isinstance(text, str) or len(text) % 2 or any(c < "a" or c > "p" for c in set(text)):
        return False
    data = bytes((ord(text[i]) - 97) | (ord(text[i + 1]) - 97) << 4 for i in range(0, len(text), 2))
    named = (
        data[18:22] == len(_CLASS).to_bytes(4, "little") and data[22 : 22 + len(_CLASS)] == _CLASS
    )
    return named and b"External" not in data and b"Importer" not in data


def functions(texts: dict) -> dict:
    """The CasADi functions of :func:`serialized`'s dict, name -> Function; ValueError when a
    stream is not a plain SXFunction (checked before CasADi reads it)."""
    import casadi as ca

    loaded = {}
    for name, text in texts.items():
        if not _plain_sx(text):
            raise ValueError(f"the cached function {name} is not a plain SXFunction")
        loaded[name] = ca.Function.deserialize(text)
        if loaded[name].class_name() != _CLASS.decode() or loaded[name].name() != name:
            raise ValueError(
                f"the cached function {name} did not read back as the SXFunction {name}"
            )
    return loaded
