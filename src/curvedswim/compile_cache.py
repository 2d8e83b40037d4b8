"""CasADi functions compiled to C, in a cache keyed and verified by content.

A library is named by the hash of its C source, the compiler, the machine and the flags
(so a changed model never loads stale code) and by the SHA-256 of its own bytes, checked
over the whole file before the loader maps it (a truncated or altered library is removed
and rebuilt, never loaded).  Builds happen in folders of their own, named by process, so
that a killed build is cleaned up by the next one.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["cache_folder", "compile_functions", "compiled_once"]

COMPILE_FLAGS = ("-O3", "-fPIC", "-shared")
BUILD_PREFIX = ".build-"  # + pid + "-" + random: a build folder whose process is gone is abandoned
ABANDONED_AFTER = (
    3600.0  # s: a build folder this old is abandoned even if its pid is alive (reused)
)
_RESERVED_NAMES = ("null", "jac", "hess")  # names CasADi refuses for a function or generated file
# unusable cache folder -> the temporary folder this process compiles into
_PRIVATE_FOLDERS: dict = {}


def cache_folder() -> Path:
    """Where compiled models live: $CURVEDSWIM_CACHE, else the user's cache folder."""
    if os.environ.get("CURVEDSWIM_CACHE"):
        return Path(os.environ["CURVEDSWIM_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "curvedswim"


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


def _sha256(path: Path) -> str:
    """The SHA-256 of a whole file, hex."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _verified_library(folder: Path, stem: str) -> Path | None:
    """The cached library ``<stem>_<sha256>.so`` in ``folder`` whose content has that SHA-256,
    or None.  A library that does not match its checksum, or has none (``<stem>.so``, as
    earlier versions wrote), is removed with a RuntimeWarning and never loaded: the loader
    maps the file, so a truncated one crashes the process and a changed one runs changed code.
    """
    import contextlib
    import warnings

    for candidate in [folder / f"{stem}.so", *sorted(folder.glob(f"{stem}_*.so"))]:
        if not candidate.is_file():
            continue
        expected = candidate.name[len(stem) + 1 : -len(".so")]
        try:
            intact = _sha256(candidate) == expected
        except OSError:
            intact = False
        if intact:
            return candidate
        warnings.warn(
            f"the cached library {candidate} does not match its SHA-256 checksum (truncated, "
            "changed or written without one): removed and rebuilt",
            RuntimeWarning,
            stacklevel=3,
        )
        with contextlib.suppress(OSError):
            candidate.unlink()
    return None


def _process_alive(pid: int) -> bool:
    """Whether a process with this id exists (signal 0 only asks)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # it exists but belongs to someone else
    return True


def _remove_abandoned_builds(folder: Path) -> None:
    """Remove the build folders in ``folder`` left by a compile that was killed: their process
    is gone, or they are older than ``ABANDONED_AFTER`` (the pid may have been reused)."""
    import re
    import shutil
    import time

    for entry in folder.glob(f"{BUILD_PREFIX}*"):
        owner = re.fullmatch(rf"{re.escape(BUILD_PREFIX)}(\d+)-.*", entry.name)
        try:
            age = time.time() - entry.lstat().st_mtime
        except OSError:
            continue  # removed meanwhile
        if owner and (not _process_alive(int(owner[1])) or age > ABANDONED_AFTER):
            shutil.rmtree(entry, ignore_errors=True)


class _CompilerFailed(Exception):
    """The C compiler ran and refused the generated code; the message is its output."""


def _build_library(folder: Path, stem: str, identifier: str, source: str, compiler: str) -> Path:
    """Compile ``source`` into ``folder/<stem>_<sha256 of the library>.so`` and return that path.

    The build happens in a folder of its own (named with this process's id, so that a later
    run can tell it was abandoned) and the library is renamed into place whole, so a reader
    never sees half a library and two processes building at once both succeed.  Raises
    OSError when ``folder`` cannot be created or written, _CompilerFailed when the compiler fails.
    """
    import shutil
    import subprocess

    folder.mkdir(parents=True, exist_ok=True)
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
        library = folder / f"{stem}_{_sha256(work / 'built.so')}.so"
        os.replace(work / "built.so", library)
        return library
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _private_folder(cache: Path, problem: OSError) -> Path:
    """A temporary folder, removed at exit, to compile into instead of the unusable ``cache``;
    made (and warned about) once per process and cache folder."""
    import atexit
    import shutil
    import warnings

    if cache not in _PRIVATE_FOLDERS:
        private = Path(tempfile.mkdtemp(prefix="curvedswim-cache-"))
        atexit.register(shutil.rmtree, private, ignore_errors=True)
        _PRIVATE_FOLDERS[cache] = private
        warnings.warn(
            f"the compile cache {cache} cannot be used ({problem.strerror or problem}): compiling "
            f"into {private} for this process instead",
            RuntimeWarning,
            stacklevel=3,
        )
    return _PRIVATE_FOLDERS[cache]


def compile_functions(name: str, functions: list):
    """The CasADi ``functions`` compiled to C in one shared library, as a dict
    name -> casadi.Function loaded from it.

    ``name`` may be any text; it is made a C identifier first.  The library is named by the
    hash of its C source, the compiler, the machine and the flags, so a changed model never
    loads stale code, and by the SHA-256 of its own content, checked over the whole file
    before it is loaded: a truncated or altered library is removed and rebuilt (with a
    RuntimeWarning), never loaded.  A cache folder that cannot be created or written warns
    once and this process compiles into a temporary folder instead.  Without a C compiler,
    or when compiling fails, this warns and returns the functions as they are (CasADi's
    virtual machine).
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
    cache = cache_folder()
    folder = _PRIVATE_FOLDERS.get(cache, cache)
    library = _verified_library(folder, stem)
    try:
        if library is None:
            try:
                library = _build_library(folder, stem, identifier, source, compiler)
            except OSError as problem:
                if folder != cache:
                    raise
                folder = _private_folder(cache, problem)
                library = _build_library(folder, stem, identifier, source, compiler)
    except (OSError, _CompilerFailed) as problem:
        warnings.warn(
            f"compiling {name} failed ({getattr(problem, 'strerror', None) or problem}): running "
            "CasADi's virtual machine",
            RuntimeWarning,
            stacklevel=2,
        )
        return interpreted()
    return {function.name(): ca.external(function.name(), str(library)) for function in functions}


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
