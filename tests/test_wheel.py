"""The package from a wheel, installed into a fresh virtual environment outside the checkout.

The wheel is built from the working tree without build isolation (setuptools, and for
setuptools < 70.1 the wheel package, must be in the environment that runs this test: the
``dev`` extra brings both). The tree is first copied into a temporary folder, so the build
writes no build/ or egg-info into the checkout, and a stale build/lib cannot slip modules
that the tree no longer has into the wheel. The wheel is installed with its dependencies
(pip uses its cache) and the installed ``curvedswim`` console script is run from a folder
outside the checkout, with CURVEDSWIM_CACHE in a temporary folder.

Slow (a venv and a dependency install): ``pytest -m slow tests/test_wheel.py``.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"

# seconds
BUILD_TIMEOUT = 600
VENV_TIMEOUT = 300
INSTALL_TIMEOUT = 1800  # a cold pip cache downloads SymPy, CasADi, SciPy, Matplotlib, ...
COMMAND_TIMEOUT = 600


def _tail(text: str, limit: int = 6000) -> str:
    text = text or ""
    return text if len(text) <= limit else "...\n" + text[-limit:]


def _run(args, *, cwd: Path, env: dict | None = None, timeout: float, check: bool = True):
    """Run ARGS; on a timeout or (with check) a non-zero status fail with its stderr."""
    args = [str(a) for a in args]
    try:
        done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as error:
        stderr = error.stderr.decode(errors="replace") if isinstance(error.stderr, bytes) else error.stderr
        pytest.fail(f"timed out after {timeout} s: {' '.join(args)}\n--- stderr ---\n{_tail(stderr)}")
    if check and done.returncode != 0:
        pytest.fail(f"exit status {done.returncode}: {' '.join(args)}\n"
                    f"--- stdout ---\n{_tail(done.stdout, 2000)}\n--- stderr ---\n{_tail(done.stderr)}")
    return done


def _check_build_backend():
    """setuptools >= 64 (pyproject's build-system) and a bdist_wheel command in this environment,
    which --no-build-isolation needs."""
    try:
        version = importlib.metadata.version("setuptools")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail(f"setuptools is not installed in {sys.prefix}: the wheel is built with "
                    "--no-build-isolation, which uses this environment's build backend; "
                    "install it with pip install -e '.[dev]' (or pip install 'setuptools>=64' wheel)")
    numbers = tuple(int(part) for part in version.split(".")[:2] if part.isdigit())
    if numbers < (64,):
        pytest.fail(f"setuptools {version} in {sys.prefix} is older than the 64 pyproject.toml asks for")
    if numbers < (70, 1) and importlib.util.find_spec("wheel") is None:
        pytest.fail(f"setuptools {version} makes wheels through the wheel package, which is not "
                    f"installed in {sys.prefix}: pip install -e '.[dev]' (or pip install wheel)")


def _ignore(folder, names):
    """What the copy of the tree leaves out: the top level's dot folders (.git, .venv, ...),
    build/ and dist/, and caches and egg-info anywhere."""
    top = Path(folder) == ROOT
    return {name for name in names
            if name == "__pycache__" or name.endswith((".egg-info", ".pyc"))
            or (top and (name.startswith(".") or name in ("build", "dist")))}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """Build the wheel, make a fresh venv, install the wheel into it: a dict of paths and the env."""
    base = tmp_path_factory.mktemp("wheel")
    assert not base.resolve().is_relative_to(ROOT), f"the temporary folder {base} is inside the checkout"
    _check_build_backend()

    source = base / "source"
    shutil.copytree(ROOT, source, ignore=_ignore)
    wheels = base / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", wheels, source],
         cwd=base, timeout=BUILD_TIMEOUT)
    built = sorted(wheels.glob("curvedswim-*.whl"))
    assert len(built) == 1, f"expected one curvedswim wheel in {wheels}, found {built}"

    venv = base / "venv"
    _run([sys.executable, "-m", "venv", venv], cwd=base, timeout=VENV_TIMEOUT)
    bin_dir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bin_dir / ("python.exe" if os.name == "nt" else "python")

    env = {key: value for key, value in os.environ.items()
           if key not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV", "CURVEDSWIM_CACHE")}
    env.update(PATH=str(bin_dir) + os.pathsep + env.get("PATH", ""), VIRTUAL_ENV=str(venv),
               PYTHONNOUSERSITE="1", MPLBACKEND="Agg", CURVEDSWIM_CACHE=str(base / "cache"))
    work = base / "work"
    work.mkdir()
    _run([python, "-m", "pip", "install", built[0]], cwd=work, env=env, timeout=INSTALL_TIMEOUT)
    return {"base": base, "source": source, "wheel": built[0], "venv": venv, "python": python,
            "script": bin_dir / "curvedswim", "env": env, "work": work}


def _curvedswim(installed, *args, check=True, timeout=COMMAND_TIMEOUT):
    return _run([installed["script"], *args], cwd=installed["work"], env=installed["env"],
                timeout=timeout, check=check)


def test_the_wheel_holds_every_module_package_and_layout(installed):
    """Every .py under src/curvedswim (subpackages too) and every layouts/*.toml of the tree that
    was built is in the wheel, and the wheel has no module that the tree lacks."""
    package = installed["source"] / "src" / "curvedswim"
    tree = {f"curvedswim/{path.relative_to(package).as_posix()}" for path in package.rglob("*")
            if path.is_file() and "__pycache__" not in path.parts
            and (path.suffix == ".py" or (path.suffix == ".toml" and path.parent.name == "layouts"))}
    assert any(name.startswith("curvedswim/layouts/") for name in tree)
    with zipfile.ZipFile(installed["wheel"]) as wheel:
        names = {name for name in wheel.namelist() if name.startswith("curvedswim/")}
    assert tree - names == set(), f"missing from the wheel: {sorted(tree - names)}"
    extra = {name for name in names if name.endswith(".py")} - tree
    assert extra == set(), f"in the wheel but not in the tree: {sorted(extra)}"


def test_the_import_is_the_installed_wheel_not_the_checkout(installed):
    """curvedswim and every module under it come from the venv's site-packages, and the
    distribution is not an editable install."""
    program = (
        "import importlib, json, pkgutil, curvedswim\n"
        "import importlib.metadata as m\n"
        "names = [i.name for i in pkgutil.walk_packages(curvedswim.__path__, 'curvedswim.')\n"
        "         if not i.name.endswith('.__main__')]  # __main__ would run the command line\n"
        "files = {n: importlib.import_module(n).__file__ for n in names}\n"
        "direct = m.distribution('curvedswim').read_text('direct_url.json')\n"
        "print(json.dumps({'file': curvedswim.__file__, 'files': files, 'direct_url': direct}))\n"
    )
    done = _run([installed["python"], "-c", program], cwd=installed["work"], env=installed["env"],
                timeout=COMMAND_TIMEOUT)
    found = json.loads(done.stdout)
    venv = installed["venv"].resolve()
    top = Path(found["file"]).resolve()
    assert top.is_relative_to(venv), f"curvedswim imported from {top}, not from {venv}\n{done.stderr}"
    assert not top.is_relative_to(ROOT), f"curvedswim imported from the checkout: {top}"
    for name, file in found["files"].items():
        path = Path(file).resolve()
        assert path.is_relative_to(venv) and not path.is_relative_to(ROOT), f"{name} from {path}"
    for name in ("curvedswim.model.derivations", "curvedswim.model.symbolic", "curvedswim.cli"):
        assert name in found["files"], f"{name} is not importable from the wheel: {sorted(found['files'])}"
    direct = json.loads(found["direct_url"] or "{}")
    assert not direct.get("dir_info", {}).get("editable", False), f"an editable install: {direct}"


def test_help(installed):
    done = _curvedswim(installed, "--help")
    for command in ("derive", "simulate", "reproduce"):
        assert command in done.stdout, done.stdout


def test_derive_json_names_the_layout(installed):
    done = _curvedswim(installed, "derive", "paper2022", "--json")
    try:
        summary = json.loads(done.stdout)
    except json.JSONDecodeError as error:
        pytest.fail(f"derive --json did not print JSON ({error}):\n{_tail(done.stdout, 2000)}\n{done.stderr}")
    assert summary["layout"] == "paper2022", f"{summary}\n{done.stderr}"


def test_derive_write_out_matches_the_checkout_generated_files(installed):
    out = installed["base"] / "derived"
    done = _curvedswim(installed, "derive", "paper2022", "--write", "--out", out)
    for name in ("paper2022_model.py", "paper2022.tex"):
        written = out / name
        assert written.is_file(), f"{written} was not written\n{done.stderr}"
        assert written.read_text() == (GENERATED / name).read_text(), \
            f"{name} from the wheel differs from generated/{name}\n{done.stderr}"


def test_derive_write_without_out_refuses_from_an_installation(installed):
    """An installed wheel has no generated/ folder: --write needs --out (nothing goes elsewhere)."""
    done = _curvedswim(installed, "derive", "paper2022", "--write", check=False)
    assert done.returncode != 0, f"derive --write without --out succeeded\n{done.stdout}\n{done.stderr}"
    assert "--out" in done.stderr, done.stderr


def test_derive_latex_of_a_free_so3_layout(installed):
    done = _curvedswim(installed, "derive", "three_tracks_free", "--latex")
    assert "\\begin{align}" in done.stdout and "three_tracks_free" in done.stdout, \
        f"{_tail(done.stdout, 2000)}\n{done.stderr}"
    assert done.stdout == (GENERATED / "three_tracks_free_so3.tex").read_text(), \
        f"the LaTeX from the wheel differs from generated/three_tracks_free_so3.tex\n{done.stderr}"


def test_simulate_json_has_a_finite_phi_end(installed):
    done = _curvedswim(installed, "simulate", "paper2022", "--method", "rk4", "--dt", "0.01",
                       "--t-end", "60", "--json")
    result = json.loads(done.stdout)
    assert result["layout"] == "paper2022", f"{result}\n{done.stderr}"
    assert math.isfinite(result["phi_end"]), f"{result}\n{done.stderr}"
    cache = Path(installed["env"]["CURVEDSWIM_CACHE"])
    assert cache.is_dir() and any(cache.iterdir()), f"nothing cached in CURVEDSWIM_CACHE={cache}\n{done.stderr}"


def test_reproduce_writes_the_figure(installed):
    out = installed["base"] / "reproduction"
    done = _curvedswim(installed, "reproduce", "--only", "fig2c", "--out", out, "--no-progress")
    png, pdf = sorted(out.glob("fig2c*.png")), sorted(out.glob("fig2c*.pdf"))
    assert png and pdf, f"no fig2c PNG and PDF in {out}: {sorted(p.name for p in out.iterdir())}\n{done.stderr}"
    assert png[0].read_bytes().startswith(b"\x89PNG"), f"{png[0]} is not a PNG"
    assert pdf[0].read_bytes().startswith(b"%PDF"), f"{pdf[0]} is not a PDF"
