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

Beside the models it keeps one record per layout text that passed every check of
:func:`curvedswim.layout.load_layout` (the parse of every key and expression, and
:func:`~curvedswim.layout_box.check_on_surface` over the shape box),
``checks/<key>_<SHA-256>.json``, keyed by the text's SHA-256 and the versions of curvedswim,
SymPy and NumPy (:func:`checks_key`), holding what the box check found.  A text with a record
is read without SymPy; a text without one (never loaded, changed by a byte, or failing a check,
which stores nothing) is checked in full.  Reading a key costs no SymPy import: its version is
read from the installed package.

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

__all__ = [
    "ENTRY_KEYS",
    "checks",
    "checks_key",
    "enabled",
    "folder",
    "functions",
    "key",
    "load",
    "serialized",
    "store",
    "store_checks",
]

FORMAT = 2  # the layout of an entry; a change of it changes every key (2: mass_moment)
ENTRY_KEYS = ("format", "key", "summary", "describe", "latex", "numeric")
NUMERIC_KEYS = ("functions", "names", "total_mass", "radius")
_CLASS = b"SXFunction"  # the only kind of function an entry may hold
# the modules whose code decides whether a layout text passes (their source is in checks_key)
CHECKING_CODE = ("layout.py", "layout_parser.py", "layout_box.py", "expressions.py")


def enabled() -> bool:
    """False when ``$CURVEDSWIM_NO_MODEL_CACHE`` is set (to anything but "" or "0")."""
    return os.environ.get("CURVEDSWIM_NO_MODEL_CACHE", "") in ("", "0")


def folder() -> Path:
    """Where the entries live: ``cache_folder() / "models"``."""
    from .compile_cache import cache_folder

    return cache_folder() / "models"


def _version(package: str) -> str:
    """The version of ``package`` (sympy, numpy), without importing it when it is not imported
    yet: read from its ``release.py`` or ``version.py`` as installed, else imported."""
    import re
    import sys
    from importlib.util import find_spec

    if package in sys.modules:
        return sys.modules[package].__version__
    spec = find_spec(package)
    if spec is not None and spec.origin:
        for name in ("release.py", "version.py"):
            try:
                text = (Path(spec.origin).parent / name).read_text(encoding="utf-8")
            except OSError:
                continue
            found = re.search(r"^(?:__version__|version)\s*=\s*['\"]([^'\"]+)['\"]", text, re.M)
            if found:
                return found.group(1)
    import importlib

    return importlib.import_module(package).__version__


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

    from . import __version__

    parts = [
        f"format {FORMAT}",
        layout.content_hash,
        layout.source,
        kind,
        __version__,
        _version("sympy"),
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
    return _read_entry(folder(), name, lambda entry: _valid(entry, name), ", ".join(ENTRY_KEYS))


def _read_entry(where: Path, prefix: str, valid, keys: str) -> dict | None:
    """The first file ``where / <prefix>_<SHA-256>.json`` that matches its checksum, parses and
    is ``valid``; the others are refused (removed with a RuntimeWarning)."""
    try:
        candidates = sorted(where.glob(f"{prefix}_*.json"))
    except OSError:
        return None
    for path in candidates:
        try:
            data = path.read_bytes()
        except OSError:
            continue
        if hashlib.sha256(data).hexdigest() != path.stem[len(prefix) + 1 :]:
            _refuse(path, "does not match its SHA-256 checksum (truncated or changed)")
            continue
        try:
            entry = json.loads(data.decode("utf-8"))
        except ValueError:
            _refuse(path, "is not valid JSON")
            continue
        if not valid(entry):
            _refuse(path, f"lacks one of the keys {keys} (or is of another format)")
            continue
        return entry
    return None


def store(layout, kind: str, entry: dict) -> Path | None:
    """Write ``entry`` (summary, describe, latex and numeric: JSON-able) for ``layout``; returns
    the file, or None when the cache is off or its folder cannot be written."""
    if not layout.content_hash or not enabled():
        return None
    name = key(layout, kind)
    text = json.dumps(
        {"format": FORMAT, "key": name, **entry}, allow_nan=True
    )  # order kept: printed as it is
    return _write_entry(folder(), name, text)


def _write_entry(where: Path, prefix: str, text: str) -> Path | None:
    from .files import OutputError, write_atomic

    path = where / f"{prefix}_{hashlib.sha256(text.encode('utf-8')).hexdigest()}.json"
    try:
        write_atomic(path, text)
    except (OutputError, OSError):
        return None
    return path


def checks_key(content_hash: str) -> str:
    """The SHA-256 (hex) naming the record of a layout text's checks: the text's SHA-256, the
    versions of curvedswim, SymPy (the parser and lambdify) and NumPy (the box's values), and
    the source of the checking code itself (CHECKING_CODE), so that a changed check (a
    development version keeps its number) checks every text again."""
    import numpy

    from . import __version__

    here = Path(__file__).parent
    code = hashlib.sha256(b"".join((here / name).read_bytes() for name in CHECKING_CODE))
    parts = [
        f"checks format {FORMAT}",
        content_hash,
        __version__,
        _version("sympy"),
        numpy.__version__,
        code.hexdigest(),
    ]
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


def checks(content_hash: str) -> dict | None:
    """What the checks of :func:`curvedswim.layout.load_layout` found for the layout text whose
    SHA-256 is ``content_hash`` (check_on_surface's dict), or None: never checked (or it failed,
    or the cache is off): check it in full."""
    if not content_hash or not enabled():
        return None
    name = checks_key(content_hash)
    entry = _read_entry(
        folder() / "checks",
        name,
        lambda entry: (
            isinstance(entry, dict)
            and entry.get("format") == FORMAT
            and entry.get("key") == name
            and entry.get("content_hash") == content_hash
            and isinstance(entry.get("checks"), dict)
        ),
        "format, key, content_hash, checks",
    )
    return None if entry is None else entry["checks"]


def store_checks(content_hash: str, found: dict) -> Path | None:
    """Record that the layout text of ``content_hash`` passed every check, with what the box
    check found (call it only then); returns the file, or None (cache off or not writable)."""
    if not content_hash or not enabled():
        return None
    name = checks_key(content_hash)
    text = json.dumps(
        {"format": FORMAT, "key": name, "content_hash": content_hash, "checks": found},
        allow_nan=False,
    )
    return _write_entry(folder() / "checks", name, text)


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


def _decoded(text: str) -> bytes:
    """The bytes of a stream of letters a-p, two per byte, low nibble first (NumPy: a model's
    streams hold ~10^5 letters, which a Python loop reads in milliseconds)."""
    import numpy as np

    nibbles = np.frombuffer(text.encode("ascii"), dtype=np.uint8) - 97
    return (nibbles[0::2] | (nibbles[1::2] << 4)).astype(np.uint8).tobytes()


def _plain_sx(text: str) -> bool:
    """Whether a serialised stream is one SXFunction that names no other kind of function.
    CasADi writes each byte as two letters a-p (low nibble first); its header is 18 bytes,
    then the class name, length first (4 bytes, little-endian)."""
    if not isinstance(text, str) or len(text) % 2 or any(c < "a" or c > "p" for c in set(text)):
        return False
    data = _decoded(text)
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
