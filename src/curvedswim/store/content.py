"""The content store: cache files whose integrity and ownership this user's own process proves.

Every cache (derived models, checked layouts, compiled libraries, saved numbers) keeps its files
in a :class:`ContentStore` ``(kind, version)``: the folder ``cache_folder() / kind``, one file per
entry, named ``<key>_<tag>.<ext>``.

**Integrity: a keyed digest, not a checksum.**  The ``tag`` is the HMAC-SHA256 of the kind, the
version, the key and the file's bytes, under a secret of 32 random bytes kept in the cache root
(``.secret``: created exclusively, mode 0600, readable by this user only).  Reading recomputes the
tag from the bytes read and compares it with the name's (``hmac.compare_digest``).  A checksum in a
file's name proves nothing: whoever can plant a file can compute its SHA-256 and name it so.  The
tag is the index of expected digests that this code computes from what it built: only a process
holding this user's secret can produce a matching one, so a file that matches was written by this
user's own curvedswim, from bytes it made.  A file whose tag does not match (a plain SHA-256, as
earlier versions named their files, or anything else) is refused: removed with a RuntimeWarning,
and the caller builds the thing again.

**Ownership.**  The cache root and each kind folder must be owned by this user and not writable by
group or others, checked at their real path (a symlinked folder is checked at its target, and the
warning says so).  Every file is opened without following a symlink (``O_NOFOLLOW``) and checked on
the open descriptor (a regular file, owned by this user, not writable by group or others) before a
byte is read.  A folder that fails is neither read nor written: the process warns once (one line:
the folder, what is wrong, how to fix it) and keeps that kind in a private temporary folder,
removed at exit.  A folder that does not exist yet is no error, nor is one that cannot be created:
:meth:`ContentStore.put` then returns None and the caller simply does not keep its result.

``$CURVEDSWIM_CACHE`` names the root (else ``$XDG_CACHE_HOME/curvedswim``, else
``~/.cache/curvedswim``).

>>> import os, tempfile
>>> os.environ["CURVEDSWIM_CACHE"] = tempfile.mkdtemp()
>>> numbers = ContentStore("example", "1")
>>> path = numbers.put_json("abc", {"x": 1.5})
>>> path.name.startswith("abc_") and len(path.stem) == len("abc_") + 64
True
>>> numbers.get_json("abc")
{'x': 1.5}
>>> del os.environ["CURVEDSWIM_CACHE"]
"""

from __future__ import annotations

import contextlib
import hmac
import os
import re
import stat
import warnings
from pathlib import Path

__all__ = ["ContentStore", "cache_folder"]

SECRET_NAME = ".secret"  # in the cache root
SECRET_BYTES = 32
_TAG = re.compile(r"[0-9a-f]{64}")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # a kind, key or extension: no separators
_DOMAIN = b"curvedswim content store 1"  # what the tag is for: no other HMAC under the secret
_OTHERS_WRITE = stat.S_IWGRP | stat.S_IWOTH
_SECRETS: dict = {}  # real path of a root -> its secret, read once per process
_REPLACED: dict = {}  # a refused or unusable folder (as named) -> the private folder used instead


def cache_folder() -> Path:
    """The cache root: $CURVEDSWIM_CACHE, else the user's cache folder (not checked here)."""
    if os.environ.get("CURVEDSWIM_CACHE"):
        return Path(os.environ["CURVEDSWIM_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "curvedswim"


def _ownership_problem(status: os.stat_result) -> tuple[str, str] | None:
    """(what is wrong, how to fix it) of a folder's or file's status, or None: it is ours."""
    uid = os.getuid()
    if status.st_uid != uid:
        return (
            f"is owned by uid {status.st_uid}, not by you (uid {uid})",
            "set CURVEDSWIM_CACHE to a folder of your own",
        )
    if status.st_mode & _OTHERS_WRITE:
        return (
            f"is writable by others (mode {stat.S_IMODE(status.st_mode):o})",
            None,  # the caller names the folder to chmod
        )
    return None


def _private(folder: Path, problem: str, fix: str, where: str | None = None) -> Path:
    """The private temporary folder (removed at exit) this process uses instead of ``folder``,
    made and warned about once per process and folder."""
    import atexit
    import shutil
    import tempfile

    named = str(folder)
    if named not in _REPLACED:
        private = Path(tempfile.mkdtemp(prefix="curvedswim-cache-"))
        atexit.register(shutil.rmtree, private, ignore_errors=True)
        _REPLACED[named] = private
        warnings.warn(
            f"the cache folder {where or folder} {problem}: nothing in it is read or written, "
            f"this process keeps its cache in {private} (fix: {fix})",
            RuntimeWarning,
            stacklevel=4,
        )
    return _REPLACED[named]


def _checked(folder: Path, create: bool) -> Path | None:
    """The real path of ``folder`` when it is ours (owned by this user, not writable by others),
    the private folder used instead when it is not (warned once), None when it does not exist
    (or cannot be created: ``create``)."""
    if str(folder) in _REPLACED:
        return _REPLACED[str(folder)]
    try:
        if create:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        # resolved first, then examined: the path returned is the one whose owner was checked
        # (a symlink re-pointed between a stat and a realpath would hand over another folder)
        real = os.path.realpath(folder)
        status = os.stat(real, follow_symlinks=False)
    except OSError:
        return None
    if not stat.S_ISDIR(status.st_mode):
        return None
    problem = _ownership_problem(status)
    if problem is None:
        return Path(real)
    where = str(folder) if real == os.path.abspath(folder) else f"{folder} (a symlink to {real})"
    own = "set CURVEDSWIM_CACHE to a folder of your own"
    # a sticky world-writable folder (/tmp) is shared by design: never advise chmod on it
    shared = status.st_mode & stat.S_ISVTX
    fix = problem[1] or (own if shared else f"chmod go-w {real} if it is yours alone, or {own}")
    return _private(folder, problem[0], fix, where)


def _read_checked(path: Path) -> bytes | str | None:
    """The bytes of ``path``, opened without following a symlink, once its descriptor shows a
    regular file owned by this user and not writable by others (:func:`files.read_regular`);
    else what is wrong (a str), or None when it vanished meanwhile."""
    from ..files import NotRegularFile, read_regular

    def ours(status):
        problem = _ownership_problem(status)
        return None if problem is None else problem[0]

    try:
        return read_regular(path, None, follow_links=False, check=ours)
    except FileNotFoundError:
        return None
    except NotRegularFile as problem:
        return str(problem)
    except OSError:
        return "cannot be opened"


def _secret(root: Path) -> bytes | None:
    """This user's secret in the (checked) folder ``root``, made there when missing; None when
    it cannot be made (then nothing can be stored or read)."""
    if root in _SECRETS:
        return _SECRETS[root]
    path = root / SECRET_NAME
    secret = _read_checked(path)
    if isinstance(secret, bytes | str) and not _good_secret(path, secret):
        warnings.warn(
            f"the cache's secret {path} {secret if isinstance(secret, str) else 'is not one'} "
            "(or is readable by others): replaced, and every file made with it is built again",
            RuntimeWarning,
            stacklevel=4,
        )
        with contextlib.suppress(OSError):
            path.unlink()
        secret = None
    if secret is None:
        secret = _new_secret(root, path)
    if secret is not None:
        _SECRETS[root] = secret
    return secret


def _good_secret(path: Path, secret) -> bool:
    """Whether a secret read is one this user alone can read: 32 bytes, mode 0600 or stricter."""
    if not isinstance(secret, bytes) or len(secret) != SECRET_BYTES:
        return False
    try:
        return not os.lstat(path).st_mode & (stat.S_IRWXG | stat.S_IRWXO)
    except OSError:
        return False


def _new_secret(root: Path, path: Path) -> bytes | None:
    """Write a new secret beside ``path`` (O_CREAT|O_EXCL, mode 0600) and link it into place,
    so that a reader never sees half a secret and two processes starting at once agree on one
    (the second link fails and both read the first)."""
    import secrets

    temporary = root / f"{SECRET_NAME}-{os.getpid()}-{secrets.token_hex(8)}"
    try:
        handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        with os.fdopen(handle, "wb") as stream:
            stream.write(secrets.token_bytes(SECRET_BYTES))
        with contextlib.suppress(FileExistsError):
            os.link(temporary, path)
    except OSError:
        return None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
    secret = _read_checked(path)
    return secret if _good_secret(path, secret) else None


class ContentStore:
    """The files of one ``kind`` (a folder of the cache root), tagged for ``version`` (a text
    naming the format of what is stored: a changed version refuses every older file).

    Keys and extensions are names without separators (letters, digits, ``_ . -``); a key should
    name everything its content depends on (a SHA-256 of the inputs, say).
    """

    def __init__(self, kind: str, version: str):
        if not _NAME.fullmatch(kind):
            raise ValueError(f"a store's kind is a plain name, not {kind!r}")
        self.kind, self.version = kind, str(version)

    def __repr__(self) -> str:
        return f"ContentStore({self.kind!r}, {self.version!r})"

    # -- folders --------------------------------------------------------------------------

    def _folders(self, create: bool) -> tuple[Path, Path] | None:
        """(the folder holding the secret, the kind's folder), both checked, or None."""
        named = cache_folder() / self.kind
        if str(named) in _REPLACED:  # this kind alone was moved to a private folder
            return _REPLACED[str(named)], _REPLACED[str(named)]
        root = _checked(cache_folder(), create)
        if root is None:
            return None
        folder = _checked(root / self.kind, create)
        if folder is None:
            return None
        return (folder if folder in _REPLACED.values() else root), folder

    def folder(self, create: bool = False) -> Path | None:
        """The checked folder of this kind (its real path, or the private folder used instead),
        or None: it does not exist (or, with ``create``, cannot be created)."""
        folders = self._folders(create)
        return None if folders is None else folders[1]

    def is_private(self) -> bool:
        """Whether this process keeps this kind in a private temporary folder."""
        folder = self.folder()
        return folder is not None and any(
            folder == private or private in folder.parents for private in _REPLACED.values()
        )

    def use_private(self, problem: str) -> Path:
        """Keep this kind in a private temporary folder from now on in this process, because
        its folder cannot be used (``problem``: why, one phrase); warned once."""
        return _private(
            cache_folder() / self.kind, problem, "set CURVEDSWIM_CACHE to a folder you can write"
        )

    # -- tags -----------------------------------------------------------------------------

    def _tag(self, secret: bytes, key: str, data: bytes) -> str:
        mac = hmac.new(secret, digestmod="sha256")
        for part in (_DOMAIN, self.kind.encode(), self.version.encode(), key.encode()):
            mac.update(len(part).to_bytes(8, "little") + part)  # lengths: no two splits alike
        mac.update(data)
        return mac.hexdigest()

    @staticmethod
    def _names(key: str, ext: str) -> None:
        if not _NAME.fullmatch(key) or not _NAME.fullmatch(ext):
            raise ValueError(f"a store's key and extension are plain names, not {key!r}, {ext!r}")

    # -- reading --------------------------------------------------------------------------

    def find(self, key: str, ext: str = "json") -> tuple[Path, bytes] | None:
        """(path, bytes) of the file of ``key`` whose tag matches the bytes read, or None; every
        other file of ``key`` is refused (removed with a RuntimeWarning)."""
        self._names(key, ext)
        folders = self._folders(create=False)
        if folders is None:
            return None
        root, folder = folders
        try:
            found = sorted(folder.glob(f"{key}_*.{ext}"))
        except OSError:
            return None
        tags = {path: path.name[len(key) + 1 : -len(ext) - 1] for path in found}
        candidates = [path for path in found if _TAG.fullmatch(tags[path])]
        secret = _secret(root) if candidates else None
        if secret is None:
            return None
        for path in candidates:
            data = _read_checked(path)
            if data is None:
                continue
            if isinstance(data, str):
                self.refuse(path, data)
            elif not hmac.compare_digest(self._tag(secret, key, data), tags[path]):
                self.refuse(
                    path,
                    "does not carry this user's tag (planted, changed or written "
                    "by an earlier version)",
                )
            else:
                return path, data
        return None

    def get(self, key: str, ext: str = "json") -> bytes | None:
        """The verified bytes of ``key``, or None (none stored, or every file refused)."""
        found = self.find(key, ext)
        return None if found is None else found[1]

    def get_json(self, key: str):
        """The verified JSON value of ``key``, or None (refused with a warning if not JSON)."""
        import json

        found = self.find(key, "json")
        if found is None:
            return None
        try:
            return json.loads(found[1].decode("utf-8"))
        except ValueError:
            self.refuse(found[0], "is not valid JSON")
            return None

    def path(self, key: str, ext: str) -> Path | None:
        """The verified file of ``key`` (a library to hand to the loader), or None.  It lies in
        a folder no one else can write, so it stays the file that was verified."""
        found = self.find(key, ext)
        return None if found is None else found[0]

    @staticmethod
    def refuse(path: Path, problem: str) -> None:
        """Warn that the cached file ``path`` ``problem`` and remove it (it is in our folder)."""
        warnings.warn(
            f"the cached file {path} {problem}: ignored and removed, built again",
            RuntimeWarning,
            stacklevel=4,
        )
        with contextlib.suppress(OSError):
            path.unlink()

    # -- writing --------------------------------------------------------------------------

    def put(self, key: str, data: bytes, ext: str = "json") -> Path | None:
        """Store ``data`` under ``key`` (a temporary file, mode 0600, renamed into place);
        returns the file, or None when the folder cannot be used (nothing stored, no error)."""
        self._names(key, ext)
        folders = self._folders(create=True)
        if folders is None:
            return None
        root, folder = folders
        secret = _secret(root)
        if secret is None:
            return None
        import tempfile

        path = folder / f"{key}_{self._tag(secret, key, data)}.{ext}"
        temporary = None
        try:
            handle, temporary = tempfile.mkstemp(prefix=f".{key[:24]}-", suffix=".tmp", dir=folder)
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.replace(temporary, path)
        except OSError:
            if temporary is not None:
                with contextlib.suppress(OSError):
                    os.unlink(temporary)
            return None
        return path

    def put_json(self, key: str, value, allow_nan: bool = False) -> Path | None:
        """:meth:`put` of ``value`` as JSON text."""
        import json

        return self.put(key, json.dumps(value, allow_nan=allow_nan).encode("utf-8"), "json")

    def place(self, key: str, built: Path, ext: str) -> Path:
        """Move the file ``built`` (made by this process, in this kind's folder) into place as
        the tagged file of ``key``, mode 0600; OSError when that cannot be done."""
        self._names(key, ext)
        folders = self._folders(create=True)
        secret = None if folders is None else _secret(folders[0])
        if secret is None:
            raise OSError(f"the cache folder {cache_folder() / self.kind} cannot keep a secret")
        path = folders[1] / f"{key}_{self._tag(secret, key, Path(built).read_bytes())}.{ext}"
        os.chmod(built, 0o600)
        os.replace(built, path)
        return path
