"""Hostile output paths and a hostile compile cache: writes that cannot clobber a device,
a pipe, a link or a file's permissions, checks that fail before a run rather than after it,
and compiled libraries that are verified before they are loaded."""

import errno
import os
import stat
import subprocess
import sys
import textwrap
import warnings

import casadi as ca
import pytest

from curvedswim.store import compile_cache
from curvedswim.files import OutputError, check_output, distinct_outputs, new_figure, save_figure, write_atomic


# -- write_atomic ------------------------------------------------------------------------

def test_a_device_is_refused_and_stays_a_device(tmp_path):
    """The `--csv /dev/full` defect, on a device node of our own (the same major and minor
    numbers) so that a regression cannot turn the machine's /dev/full into a file."""
    if os.geteuid() != 0:
        pytest.skip("making a device node needs root")
    device = tmp_path / "full"
    try:
        os.mknod(device, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except PermissionError:
        pytest.skip("this container may not make device nodes")
    with pytest.raises(OutputError, match="is a character device"):
        write_atomic(device, "t,x\n")
    assert stat.S_ISCHR(os.lstat(device).st_mode)
    assert os.listdir(tmp_path) == ["full"]  # no temporary file left behind


def test_a_fifo_is_refused_and_stays_a_fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="FIFO"):
        write_atomic(fifo, b"data")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert os.listdir(tmp_path) == ["pipe"]


def test_a_folder_is_refused(tmp_path):
    folder = tmp_path / "out"
    (folder / "inside").mkdir(parents=True)
    with pytest.raises(OutputError, match=f"{folder}: is a folder"):
        write_atomic(folder, "text")
    assert stat.S_ISDIR(os.lstat(folder).st_mode) and os.listdir(folder) == ["inside"]


def test_a_symlink_stays_a_link_and_its_target_gets_the_content(tmp_path):
    target = tmp_path / "data" / "real.csv"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "latest.csv"
    link.symlink_to(os.path.relpath(target, tmp_path))
    write_atomic(link, "new\n")
    assert link.is_symlink() and os.readlink(link) == os.path.join("data", "real.csv")
    assert target.read_text() == "new\n"


def test_a_dangling_symlink_creates_its_target_and_stays_a_link(tmp_path):
    link = tmp_path / "latest.csv"
    link.symlink_to(tmp_path / "real.csv")
    write_atomic(link, "new\n")
    assert link.is_symlink() and (tmp_path / "real.csv").read_text() == "new\n"


def test_a_symlink_to_a_fifo_is_refused(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "link").symlink_to(tmp_path / "pipe")
    with pytest.raises(OutputError, match="FIFO"):
        write_atomic(tmp_path / "link", "x")
    assert stat.S_ISFIFO(os.lstat(tmp_path / "pipe").st_mode) and (tmp_path / "link").is_symlink()


def test_a_private_file_keeps_its_permissions_and_a_new_file_follows_the_umask(tmp_path):
    private = tmp_path / "secret.csv"
    private.write_text("old\n")
    private.chmod(0o600)
    write_atomic(private, "new\n")
    assert stat.S_IMODE(os.stat(private).st_mode) == 0o600 and private.read_text() == "new\n"
    umask = os.umask(0o027)
    try:
        write_atomic(tmp_path / "fresh.csv", "x\n")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(os.stat(tmp_path / "fresh.csv").st_mode) == 0o640


@pytest.mark.parametrize("failing", ["fsync", "replace"])
def test_a_full_disk_is_an_output_error_and_leaves_no_temporary_file(tmp_path, monkeypatch, failing):
    existing = tmp_path / "out.csv"
    existing.write_text("previous\n")

    def no_space(*arguments):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, failing, no_space)
    with pytest.raises(OutputError, match=f"{existing}: cannot be written \\(No space left on device\\)"):
        write_atomic(existing, "new\n")
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["out.csv"] and existing.read_text() == "previous\n"


def test_an_unwritable_folder_is_an_output_error(tmp_path, monkeypatch):
    """Root writes through permission bits, so the refusal of the folder is simulated."""
    def refused(*arguments, **keywords):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr("tempfile.mkstemp", refused)
    with pytest.raises(OutputError, match="cannot be written \\(Permission denied\\)"):
        write_atomic(tmp_path / "out.csv", "x\n")
    monkeypatch.undo()
    assert os.listdir(tmp_path) == []


def test_a_parent_that_is_a_file_is_an_output_error(tmp_path):
    (tmp_path / "plain").write_text("")
    with pytest.raises(OutputError, match="plain is not a folder"):
        write_atomic(tmp_path / "plain" / "sub" / "out.csv", "x\n")


def test_a_missing_parent_folder_is_still_created(tmp_path):
    write_atomic(tmp_path / "a" / "b" / "out.csv", "x\n")
    assert (tmp_path / "a" / "b" / "out.csv").read_text() == "x\n"


# -- check_output, distinct_outputs, save_figure -----------------------------------------

def test_check_output_accepts_what_can_be_written(tmp_path):
    (tmp_path / "old.csv").write_text("")
    (tmp_path / "link.csv").symlink_to(tmp_path / "old.csv")
    for path in (tmp_path / "old.csv", tmp_path / "link.csv", tmp_path / "new" / "deeper" / "x.csv"):
        check_output(path, "--csv")
    check_output(tmp_path / "figure.PDF", "--plot", figure=True)


def test_check_output_refuses_each_bad_case_naming_the_flag(tmp_path, monkeypatch):
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "folder").mkdir()
    (tmp_path / "plain").write_text("")
    (tmp_path / "to_folder").symlink_to(tmp_path / "folder")
    cases = {tmp_path / "pipe": "is a named pipe", tmp_path / "folder": "is a folder",
             tmp_path / "to_folder": "is a folder \\(through the symbolic link",
             tmp_path / "plain" / "x.csv": f"{tmp_path / 'plain'} is not a folder"}
    for path, problem in cases.items():
        with pytest.raises(OutputError, match=f"^--csv {path}: {problem}"):
            check_output(path, "--csv")
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    with pytest.raises(OutputError, match=f"^--npz {tmp_path / 'new' / 'x.npz'}: the folder {tmp_path} is not"):
        check_output(tmp_path / "new" / "x.npz", "--npz")


def test_check_output_refuses_a_figure_suffix_matplotlib_cannot_write(tmp_path):
    with pytest.raises(OutputError, match=r"^--plot a\.xyz: Matplotlib cannot write \.xyz .*\.png, .*\.svg") as error:
        check_output("a.xyz", "--plot", figure=True)
    assert "\n" not in str(error.value)
    check_output("a.xyz", "--csv")  # only a figure's suffix matters


def test_save_figure_refuses_an_unsupported_suffix_and_writes_through_a_link(tmp_path):
    figure, axes = new_figure()
    axes.plot([0, 1], [1, 0])
    with pytest.raises(OutputError, match="cannot write .xyz"):
        save_figure(figure, tmp_path / "a.xyz")
    assert os.listdir(tmp_path) == []
    (tmp_path / "latest.png").symlink_to(tmp_path / "real.png")
    save_figure(figure, tmp_path / "latest.png")
    assert (tmp_path / "latest.png").is_symlink()
    assert (tmp_path / "real.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_distinct_outputs_finds_one_file_under_two_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputError, match="^--csv and --npz both name x; give each output its own file$"):
        distinct_outputs({"--csv": "x", "--plot": None, "--npz": "./x"})
    (tmp_path / "real").write_text("")
    (tmp_path / "alias").symlink_to("real")
    with pytest.raises(OutputError, match=f"^--csv and --plot both name {tmp_path / 'real'}; "):
        distinct_outputs({"--csv": tmp_path / "real", "--plot": "alias"})
    distinct_outputs({"--csv": "x", "--npz": "y", "--plot": None})


# -- the compile cache ---------------------------------------------------------------------

def _square_plus_one():
    x = ca.SX.sym("x")
    return ca.Function("f", [x], [x**2 + 1])


def _sha256(path):
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _libraries(cache):
    """The libraries of the cache root ``cache`` (its store folder ``libraries``)."""
    return sorted(path for path in (cache / "libraries").glob("*.so"))


CHILD = textwrap.dedent("""
    import json, warnings
    import casadi as ca
    from curvedswim.store.compile_cache import compile_functions
    x = ca.SX.sym("x")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        functions = compile_functions("unit", [ca.Function("f", [x], [x**2 + 1])])
    print(json.dumps({"value": float(functions["f"](3.0)),
                      "warnings": [f"{w.category.__name__}: {w.message}" for w in caught]}))
""")


def _child(cache):
    """Compile and evaluate in a process of its own, so that loading a damaged library
    crashes the child (a failed test) rather than pytest."""
    import json

    result = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "CURVEDSWIM_CACHE": str(cache)})
    assert result.returncode == 0, f"the child died ({result.returncode}): {result.stderr[-2000:]}"
    return json.loads(result.stdout.splitlines()[-1])


def test_a_library_is_stored_under_its_tag(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    functions = compile_cache.compile_functions("unit", [_square_plus_one()])
    assert float(functions["f"](3.0)) == 10.0
    [library] = _libraries(tmp_path)
    tag = library.stem.rsplit("_", 1)[1]
    assert len(tag) == 64 and tag != _sha256(library)  # keyed: not a checksum anyone can compute
    assert stat.S_IMODE(library.stat().st_mode) == 0o600
    assert sorted(path.name for path in tmp_path.iterdir()) == [".secret", "libraries"]
    assert [path.name for path in (tmp_path / "libraries").iterdir()] == [library.name]  # no build folder


TAG = "does not carry this user's tag"


@pytest.mark.parametrize("damage", ["truncate to half", "flip 8 bytes in the middle"])
def test_a_damaged_library_is_never_loaded_but_rebuilt(tmp_path, damage):
    first = _child(tmp_path)
    assert first == {"value": 10.0, "warnings": []}
    [library] = _libraries(tmp_path)
    intact = library.read_bytes()
    if damage == "truncate to half":
        os.truncate(library, len(intact) // 2)
    else:
        middle = len(intact) // 2
        library.write_bytes(intact[:middle] + bytes(b ^ 0xFF for b in intact[middle:middle + 8])
                            + intact[middle + 8:])
    second = _child(tmp_path)
    assert second["value"] == 10.0
    assert len(second["warnings"]) == 1 and second["warnings"][0].startswith("RuntimeWarning")
    assert TAG in second["warnings"][0]
    [rebuilt] = _libraries(tmp_path)
    assert rebuilt.read_bytes() == intact
    assert _child(tmp_path) == {"value": 10.0, "warnings": []}  # the rebuilt library is trusted


def test_a_library_named_by_its_sha256_is_removed_and_rebuilt(tmp_path, monkeypatch):
    """A library cached as <stem>_<SHA-256>.so, as an earlier version named them."""
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    compile_cache.compile_functions("unit", [_square_plus_one()])
    [library] = _libraries(tmp_path)
    checksummed = library.with_name(f"{library.name.rsplit('_', 1)[0]}_{_sha256(library)}.so")
    library.rename(checksummed)
    with pytest.warns(RuntimeWarning, match=TAG):
        functions = compile_cache.compile_functions("unit", [_square_plus_one()])
    assert float(functions["f"](2.0)) == 5.0
    assert _libraries(tmp_path) == [library]


def test_abandoned_build_folders_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    builds = tmp_path / "libraries"
    builds.mkdir(mode=0o700)
    finished = subprocess.Popen([sys.executable, "-c", "pass"])
    finished.wait()
    dead, old, live = (builds / f".build-{finished.pid}-x", builds / f".build-{os.getpid()}-old",
                       builds / f".build-{os.getpid()}-busy")
    for folder in (dead, old, live):
        folder.mkdir()
        (folder / "unit.c").write_text("/* half a build */")
    two_hours_ago = os.stat(old).st_mtime - 7200
    os.utime(old, (two_hours_ago, two_hours_ago))
    functions = compile_cache.compile_functions("unit", [_square_plus_one()])
    assert float(functions["f"](3.0)) == 10.0
    assert not dead.exists() and not old.exists() and live.exists()


@pytest.mark.parametrize("unusable", ["below a regular file", "permission denied"])
def test_an_unusable_cache_warns_once_and_still_compiles(tmp_path, monkeypatch, unusable):
    from curvedswim.store import content

    monkeypatch.setattr(content, "_REPLACED", {})
    if unusable == "below a regular file":
        (tmp_path / "plain").write_text("")
        cache = tmp_path / "plain" / "cache"
    else:
        cache = tmp_path / "cache"
        real_mkdtemp = compile_cache.tempfile.mkdtemp

        def refuse_the_cache(*arguments, dir=None, **keywords):
            if dir is not None and os.path.realpath(dir).startswith(str(cache)):
                raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dir))
            return real_mkdtemp(*arguments, dir=dir, **keywords)

        monkeypatch.setattr(compile_cache.tempfile, "mkdtemp", refuse_the_cache)
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(cache))
    with pytest.warns(RuntimeWarning, match=f"the cache folder {cache / 'libraries'} cannot be used") as caught:
        functions = compile_cache.compile_functions("unit", [_square_plus_one()])
    assert len(caught) == 1
    assert float(functions["f"](3.0)) == 10.0
    private = content._REPLACED[str(cache / "libraries")]
    assert [library.name for library in private.glob("*.so")][0].startswith("unit_")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = compile_cache.compile_functions("unit", [_square_plus_one()])  # from the private folder, no warning
    assert float(again["f"](2.0)) == 5.0


def test_a_free_text_name_compiles_and_loads(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    functions = compile_cache.compile_functions("my-layout ünïcode", [_square_plus_one()])
    assert float(functions["f"](3.0)) == 10.0
    [library] = _libraries(tmp_path)
    assert library.name.isascii() and library.name.startswith("my_layout_unicode_")
    other = compile_cache.compile_functions("my layout unicode", [_square_plus_one()])
    assert float(other["f"](2.0)) == 5.0 and len(_libraries(tmp_path)) == 2  # no collision
