"""A cache of derived models, keyed by the layout's content, so a second command skips SymPy.

Deriving a layout's equations with SymPy costs a second or more; the results the commands
print (``Swimmer.summary()``, ``describe()``, ``latex()``) and the numeric model's CasADi
functions depend only on the layout's text, where it was read from (the LaTeX header and
the summary name it), the swimmer's kind, the versions of curvedswim, SymPy and CasADi, and
the code that derives them (the caller's ``code``: the model layer's source digest, so that a
development version whose code changed derives again).  :func:`key` hashes exactly those; an
entry is one JSON file of the content store
(:class:`curvedswim.store.ContentStore` ``("models", ...)``), named ``<key>_<tag>.json`` where
the tag is an HMAC under this user's secret: an entry no process of this user wrote (planted,
edited, renamed to its own SHA-256, or named by the SHA-256 scheme of earlier versions) is
refused with a RuntimeWarning (and removed), and the caller derives again; so is one that does
not parse or lacks a key.  Folders and files not owned by the user, or writable by others, are
never read (see the store).  A cache folder that cannot be written is not an error: nothing is
stored.  ``$CURVEDSWIM_NO_MODEL_CACHE=1`` turns the cache off.

What is stored is data: JSON text and numbers, and each CasADi function as
``casadi.Function.serialize()`` gives it.  Deserialising a plain SXFunction rebuilds its
expression graph (operation codes and constants, run by CasADi's virtual machine), but CasADi's
format can also describe an ``External`` function (a shared library to load) or a function
with ``jit`` on, whose ``jit_options`` name a compiler command that CasADi runs while reading
it.  Behind the tag, :func:`functions` therefore reads a stream only when it is one SXFunction
with JIT off, no JIT options and nothing else inside (checked on the bytes, before CasADi
reads them).

Beside the models it keeps one record per layout text that passed every check of
:func:`curvedswim.model.layout.load_layout` (the parse of every key and expression, and
:func:`~curvedswim.model.layout_box.check_on_surface` over the shape box), in the store ``checks``,
keyed by the text's SHA-256 and the versions of curvedswim, SymPy and NumPy (:func:`checks_key`),
holding what the box check found; it is tagged as the models are, so a forged record is refused.
A text with a record is read without SymPy; a text without one (never loaded, changed by a byte,
or failing a check, which stores nothing) is checked in full.  Reading a key costs no SymPy
import: its version is read from the installed package.

>>> import os, tempfile
>>> from curvedswim.model.layout import load_layout
>>> os.environ["CURVEDSWIM_CACHE"] = tempfile.mkdtemp()
>>> layout = load_layout("paper2022")
>>> code = "a digest of the deriving code"
>>> load(layout, "rotation_z", code=code) is None
True
>>> entry = {"summary": {"a": 1.5}, "describe": "d", "latex": "l", "numeric": None}
>>> path = store(layout, "rotation_z", entry, code=code)
>>> load(layout, "rotation_z", code=code)["summary"]
{'a': 1.5}
>>> del os.environ["CURVEDSWIM_CACHE"]
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

from . import ContentStore, cache_folder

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
MODELS = ContentStore("models", f"model entry format {FORMAT}")
CHECKS = ContentStore("checks", f"checks record format {FORMAT}")
# a function's JIT fields, as CasADi writes them: jit and jit_cleanup (one byte each), then
# jit_serialize (a length and one of these words); a nested function has fields of its own
_JIT_FIELDS = re.compile(
    rb"(.)(.)(\x06\x00\x00\x00source|\x04\x00\x00\x00link|\x05\x00\x00\x00embed)", re.S
)
# the modules whose code decides whether a layout text passes (their source is in checks_key)


def enabled() -> bool:
    """False when ``$CURVEDSWIM_NO_MODEL_CACHE`` is set (to anything but "" or "0")."""
    return os.environ.get("CURVEDSWIM_NO_MODEL_CACHE", "") in ("", "0")


def folder() -> Path:
    """Where the entries live: ``cache_folder() / "models"`` (its real path, or the private
    folder used instead of one that is not the user's own)."""
    return MODELS.folder() or cache_folder() / "models"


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


def key(layout, kind: str, *, code: str) -> str:
    """The SHA-256 (hex) naming everything an entry depends on.

    Parameters
    ----------
    layout : Layout
        Its ``content_hash`` (the file's text) and ``source`` (printed in the results).
    kind : str
        The swimmer's kind (its motion: "rotation_z" or "so3").
    code : str
        The digest of the code that derives the entry
        (:func:`curvedswim.model.source.source_digest`).

    Returns
    -------
    str
        64 hex digits.
    """
    import casadi

    from .. import __version__

    parts = [
        f"format {FORMAT}",
        layout.content_hash,
        layout.source,
        kind,
        __version__,
        _version("sympy"),
        casadi.__version__,
        code,
    ]
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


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


def load(layout, kind: str, *, code: str) -> dict | None:
    """The entry of ``layout`` for ``kind`` (a dict with ENTRY_KEYS), or None: none stored, the
    cache turned off, or every stored file refused (see the module docstring)."""
    if not layout.content_hash or not enabled():
        return None
    name = key(layout, kind, code=code)
    return _read_entry(MODELS, name, lambda entry: _valid(entry, name), ", ".join(ENTRY_KEYS))


def _read_entry(where: ContentStore, name: str, valid, keys: str) -> dict | None:
    """The entry ``name`` of the store ``where`` when its tag matches (see the store), it
    parses and is ``valid``; else None, and a file that fails is refused (removed, warned)."""
    found = where.find(name)
    if found is None:
        return None
    path, data = found
    try:
        entry = json.loads(data.decode("utf-8"))
    except ValueError:
        where.refuse(path, "is not valid JSON")
        return None
    if not valid(entry):
        where.refuse(path, f"lacks one of the keys {keys} (or is of another format)")
        return None
    return entry


def store(layout, kind: str, entry: dict, *, code: str) -> Path | None:
    """Write ``entry`` (summary, describe, latex and numeric: JSON-able) for ``layout``; returns
    the file, or None when the cache is off or its folder cannot be written."""
    if not layout.content_hash or not enabled():
        return None
    name = key(layout, kind, code=code)
    text = json.dumps(
        {"format": FORMAT, "key": name, **entry}, allow_nan=True
    )  # order kept: printed as it is
    return MODELS.put(name, text.encode("utf-8"))


def checks_key(content_hash: str, *, code: str) -> str:
    """The SHA-256 (hex) naming the record of a layout text's checks: the text's SHA-256, the
    versions of curvedswim, SymPy (the parser and lambdify) and NumPy (the box's values), and
    the digest ``code`` of the checking code itself (the model layer's source), so that a changed
    check (a development version keeps its number) checks every text again."""
    import numpy

    from .. import __version__

    parts = [
        f"checks format {FORMAT}",
        content_hash,
        __version__,
        _version("sympy"),
        numpy.__version__,
        code,
    ]
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


def checks(content_hash: str, *, code: str) -> dict | None:
    """What the checks of :func:`curvedswim.model.layout.load_layout` found for the layout text
    whose SHA-256 is ``content_hash`` (check_on_surface's dict), or None: never checked (or it
    failed, or the cache is off): check it in full."""
    if not content_hash or not enabled():
        return None
    name = checks_key(content_hash, code=code)
    entry = _read_entry(
        CHECKS,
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


def store_checks(content_hash: str, found: dict, *, code: str) -> Path | None:
    """Record that the layout text of ``content_hash`` passed every check, with what the box
    check found (call it only then); returns the file, or None (cache off or not writable)."""
    if not content_hash or not enabled():
        return None
    name = checks_key(content_hash, code=code)
    text = json.dumps(
        {"format": FORMAT, "key": name, "content_hash": content_hash, "checks": found},
        allow_nan=False,
    )
    return CHECKS.put(name, text.encode("utf-8"))


def serialized(functions) -> dict:
    """name -> ``casadi.Function.serialize()`` of each function (SXFunctions without JIT)."""
    texts = {}
    for function in functions:
        if function.class_name() != _CLASS.decode():
            raise TypeError(
                f"only SXFunctions are cached, not {function.class_name()} {function.name()}"
            )
        texts[function.name()] = function.serialize()
        if not _plain_sx(texts[function.name()]):
            raise TypeError(f"only SXFunctions without JIT are cached, not {function.name()}")
    return texts


def _decoded(text: str) -> bytes:
    """The bytes of a stream of letters a-p, two per byte, low nibble first (NumPy: a model's
    streams hold ~10^5 letters, which a Python loop reads in milliseconds)."""
    import numpy as np

    nibbles = np.frombuffer(text.encode("ascii"), dtype=np.uint8) - 97
    return (nibbles[0::2] | (nibbles[1::2] << 4)).astype(np.uint8).tobytes()


def _plain_sx(text: str) -> bool:
    """Whether a serialised stream is one SXFunction with JIT off, no JIT options and no other
    function inside.  CasADi writes each byte as two letters a-p (low nibble first); its header
    is 18 bytes, then the class name, length first (4 bytes, little-endian); a function's JIT
    fields follow its input and output names: jit and jit_cleanup (a byte each), jit_serialize
    (a length and a word), one byte, the JIT base name (a length and a name) and the
    jit_options (a count, 8 bytes, then the options).  Exactly one such block may appear (a
    second is a nested function), with jit 0, "source" and no options."""
    if not isinstance(text, str) or len(text) % 2 or any(c < "a" or c > "p" for c in set(text)):
        return False
    data = _decoded(text)
    named = (
        data[18:22] == len(_CLASS).to_bytes(4, "little") and data[22 : 22 + len(_CLASS)] == _CLASS
    )
    if not named or b"External" in data or b"Importer" in data:
        return False
    blocks = list(_JIT_FIELDS.finditer(data))
    if len(blocks) != 1 or blocks[0][1] != b"\x00" or not blocks[0][3].endswith(b"source"):
        return False
    at = blocks[0].end() + 1  # past the byte after jit_serialize
    length = int.from_bytes(data[at : at + 4], "little")
    options = at + 4 + length
    return length <= 256 and data[options : options + 8] == bytes(8)


def functions(texts: dict) -> dict:
    """The CasADi functions of :func:`serialized`'s dict, name -> Function; ValueError when a
    stream is not a plain SXFunction without JIT (checked before CasADi reads it)."""
    import casadi as ca

    loaded = {}
    for name, text in texts.items():
        if not _plain_sx(text):
            raise ValueError(
                f"the cached function {name} is not a plain SXFunction (JIT off, no options)"
            )
        loaded[name] = ca.Function.deserialize(text)
        if loaded[name].class_name() != _CLASS.decode() or loaded[name].name() != name:
            raise ValueError(
                f"the cached function {name} did not read back as the SXFunction {name}"
            )
    return loaded
