"""CasADi functions compiled to C, in a cache keyed by content and verified by the store.

A library is named by the hash of its C source, the compiler, the machine and the flags
(so a changed model never loads stale code) and by its tag in the content store
(:class:`curvedswim.store.ContentStore` ``("libraries", ...)``): an HMAC of its bytes under this
user's secret, checked over the whole file before the loader maps it.  A library no process of
this user built (planted, even under the SHA-256 name earlier versions used), truncated or
altered, is removed and rebuilt, never loaded: ``dlopen`` runs a library's constructors before
anything else could refuse it.  The store also refuses folders and files not owned by the user
or writable by others.  Builds happen in folders of their own inside the checked folder, named
by process, so that a killed build is cleaned up by the next one.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..files import STALE_SECONDS, process_gone
from . import ContentStore

__all__ = ["compile_functions", "compiled_once"]

COMPILE_FLAGS = ("-O3", "-fPIC", "-shared")
BUILD_PREFIX = ".build-"  # + pid + "-" + random: a build folder whose process is gone is abandoned
_RESERVED_NAMES = ("null", "jac", "hess")  # names CasADi refuses for a function or generated file
LIBRARIES = ContentStore("libraries", "shared library 1")


def _c_identifier(name: str) -> str:
    """``name`` (free text: it comes from a layout's name) as a C identifier CasADi accepts
    for generated code and that is safe in a file name: a letter first, then letters, digits
    and single underscores.  Accents are dropped, any other run of characters becomes one
    ``_``; when that changed the name, 8 hex digits of its hash keep different names apart.

    >>> _c_identifier("so3_paper2022_rk4")
    'so3_paper2022_rk4'
    >>> _c_identifier("my-layout ünïcode")
    'my_layout_unicode_a639641a'
    >>> _c_identifier("2 masses")
    'lib_2_masses_e53ba7db'
    """
    import hashlib
    import re
    import unicodedata

    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    identifier = re.sub(r"[^A-Za-z0-9]+", "_", ascii_name)[:48]
    if not identifier[:1].isalpha() or identifier in _RESERVED_NAMES:
        identifier = "lib_" + identifier.lstrip("_")
    if identifier != name:
        identifier = f"{identifier.rstrip('_')}_{hashlib.sha256(name.encode()).hexdigest()[:8]}"
    return identifier


def _remove_abandoned_builds(folder: Path) -> None:
    """Remove the build folders in ``folder`` left by a compile that was killed: their process
    is gone, or they are older than ``files.STALE_SECONDS`` (the pid may have been reused)."""
    import re
    import shutil
    import time

    for entry in folder.glob(f"{BUILD_PREFIX}*"):
        owner = re.fullmatch(rf"{re.escape(BUILD_PREFIX)}(\d+)-.*", entry.name)
        try:
            age = time.time() - entry.lstat().st_mtime
        except OSError:
            continue  # removed meanwhile
        if owner and (process_gone(int(owner[1])) or age > STALE_SECONDS):
            shutil.rmtree(entry, ignore_errors=True)


class _CompilerFailed(Exception):
    """The C compiler ran and refused the generated code; the message is its output."""


def _build_library(folder: Path, stem: str, identifier: str, source: str, compiler: str) -> Path:
    """Compile ``source`` in ``folder`` (the store's checked folder) and place the library in
    the store as ``<stem>_<tag>.so``; returns its path.

    The build happens in a folder of its own (named with this process's id, so that a later
    run can tell it was abandoned) and the library is renamed into place whole, so a reader
    never sees half a library and two processes building at once both succeed.  Raises
    OSError when ``folder`` cannot be written, _CompilerFailed when the compiler fails.
    """
    import shutil
    import subprocess

    _remove_abandoned_builds(folder)
    work = Path(tempfile.mkdtemp(prefix=f"{BUILD_PREFIX}{os.getpid()}-", dir=folder))
    try:
        (work / f"{identifier}.c").write_text(source)
        # relative names, so the build folder's random name does not end up in the library
        result = subprocess.run(
            [compiler, *COMPILE_FLAGS, f"{identifier}.c", "-o", "built.so", "-lm"],
            cwd=work,
            capture_output=True,
            text=True,
        )
        if result.returncode != 0:
            raise _CompilerFailed(result.stderr.strip()[:500])
        return LIBRARIES.place(stem, work / "built.so", "so")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def compile_functions(name: str, functions: list):
    """The CasADi ``functions`` compiled to C in one shared library, as a dict
    name -> casadi.Function loaded from it.

    ``name`` may be any text; it is made a C identifier first.  The library is named by the
    hash of its C source, the compiler, the machine and the flags, so a changed model never
    loads stale code, and by its tag in the content store, checked over the whole file before
    it is loaded: a planted, truncated or altered library is removed and rebuilt (with a
    RuntimeWarning), never loaded.  A cache folder that is not the user's own, or cannot be
    created or written, warns once and this process compiles into a private temporary folder
    instead.  Without a C compiler, or when compiling fails, this warns and returns the
    functions as they are (CasADi's virtual machine).
    """
    import hashlib
    import platform
    import shutil
    import warnings

    import casadi as ca

    def interpreted():
        return {function.name(): function for function in functions}

    requested = os.environ.get("CC")
    compiler = shutil.which(requested) if requested else (shutil.which("cc") or shutil.which("gcc"))
    if compiler is None:
        warnings.warn(
            "no C compiler found (set CC): running CasADi's virtual machine, which is slower",
            RuntimeWarning,
            stacklevel=2,
        )
        return interpreted()
    identifier = _c_identifier(name)
    generator = ca.CodeGenerator(f"{identifier}.c", {"with_header": False})
    for function in functions:
        generator.add(function)
    source = generator.dump()
    key = "\n".join([source, ca.__version__, compiler, platform.machine(), *COMPILE_FLAGS])
    stem = f"{identifier}_{hashlib.sha256(key.encode()).hexdigest()[:20]}"
    library = LIBRARIES.path(stem, "so")
    try:
        if library is None:
            library = _build(stem, identifier, source, compiler)
    except (OSError, _CompilerFailed) as problem:
        warnings.warn(
            f"compiling {name} failed ({getattr(problem, 'strerror', None) or problem}): running "
            "CasADi's virtual machine",
            RuntimeWarning,
            stacklevel=2,
        )
        return interpreted()
    return {function.name(): ca.external(function.name(), str(library)) for function in functions}


def _build(stem: str, identifier: str, source: str, compiler: str) -> Path:
    """:func:`_build_library` in the store's folder; where that folder cannot be created or
    written, in the private folder the store uses instead from then on (warned once)."""
    try:
        folder = LIBRARIES.folder(create=True)
        if folder is None:
            raise OSError("it cannot be created")
        return _build_library(folder, stem, identifier, source, compiler)
    except OSError as problem:
        if LIBRARIES.is_private():
            raise
        LIBRARIES.use_private(f"cannot be used ({problem.strerror or problem})")
    return _build_library(LIBRARIES.folder(create=True), stem, identifier, source, compiler)


_LOADED: dict = {}  # functions this process compiled or loaded, by their key


def compiled_once(name: str, key: str, build, compile: bool = True) -> dict:
    """``build()`` (a list of CasADi Functions) compiled with :func:`compile_functions`, as a
    dict name -> Function, kept in memory by ``key`` (a text naming everything the functions
    depend on): building folds, generating C and loading a library cost more than a short run."""
    import hashlib

    digest = hashlib.sha256(f"{name}|{key}|{compile}".encode()).hexdigest()
    if digest not in _LOADED:
        functions = build()
        _LOADED[digest] = (
            compile_functions(name, functions)
            if compile
            else {function.name(): function for function in functions}
        )
    return _LOADED[digest]
