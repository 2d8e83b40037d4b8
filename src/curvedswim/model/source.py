"""The digest of the model layer's own source: what a derived model and a checked layout depend
on besides their text and the versions of curvedswim, SymPy, NumPy and CasADi.

A development version keeps its version number while its code changes; the model cache keys
(:mod:`curvedswim.store.model_cache`) therefore include this digest, so that an edit of the
parser, the box check, the surfaces, the derivation or the translation to CasADi derives and
checks every layout again instead of serving what older code found.

>>> len(source_digest())
64
>>> "layout_box.py" in source_files()
True
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__all__ = ["source_digest", "source_files"]

_HERE = Path(__file__).resolve().parent


def source_files() -> list[str]:
    """The model layer's Python files, relative to ``model/`` ('/'-separated), sorted."""
    return sorted(path.relative_to(_HERE).as_posix() for path in _HERE.rglob("*.py"))


@functools.cache
def source_digest() -> str:
    """SHA-256 (hex) of every file of :func:`source_files`, its path and its bytes, computed once
    per process."""
    digest = hashlib.sha256()
    for name in source_files():
        digest.update(name.encode("utf-8") + b"\0")
        digest.update(hashlib.sha256((_HERE / name).read_bytes()).digest())
    return digest.hexdigest()
