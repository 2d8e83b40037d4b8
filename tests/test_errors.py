"""One error base: every domain error is a curvedswim.CurvedswimError, and the command maps
that one class (not a hand-written list) to one line and exit status 2.

The classes are found by importing every module of the package and collecting the exception
classes each defines, so a new error class that forgets the base fails here.
"""

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import curvedswim
from curvedswim.cli import EXIT_BAD_INPUT, main
from curvedswim.errors import CurvedswimError

SOURCE = Path(curvedswim.__file__).parent

# Exceptions defined in the package that are not domain errors (bad input or settings), each
# with the reason it must not be one: a CurvedswimError is printed as one line with exit 2.
NOT_DOMAIN_ERRORS = {
    "curvedswim.sweeps.sweep.SweepInterrupted": "a KeyboardInterrupt: Ctrl-C, exit 130",
    "curvedswim.sweeps.cluster.GridInterrupted": "a KeyboardInterrupt: Ctrl-C or a lost "
    "scheduler, exit 130 with what was kept",
    "curvedswim.sweeps.cluster.SchedulerLost": "a ConnectionError: the scheduler went away "
    "(the grid turns it into GridInterrupted); not the user's input",
    "curvedswim.files.NotRegularFile": "an OSError of the file reader, as FileNotFoundError "
    "is: every caller catches it as OSError and names the file in its own domain error",
    "curvedswim.store.compile_cache._CompilerFailed": "private: caught in compile_cache, "
    "which then runs CasADi's virtual machine with a warning",
}


def _modules():
    """Every module of the package, imported (not __main__, which runs the command)."""
    found = [curvedswim]
    for info in pkgutil.walk_packages(curvedswim.__path__, "curvedswim."):
        if info.name != "curvedswim.__main__":
            found.append(importlib.import_module(info.name))
    return found


def _exception_classes():
    """qualified name -> class, for every exception class a module of the package defines."""
    classes = {}
    for module in _modules():
        for value in vars(module).values():
            if (
                inspect.isclass(value)
                and issubclass(value, BaseException)
                and value.__module__ == module.__name__
            ):
                classes[f"{module.__name__}.{value.__qualname__}"] = value
    return classes


def test_every_error_the_package_defines_is_a_curvedswim_error():
    classes = _exception_classes()
    assert len(classes) > 20  # the walk found the package's modules
    outside = sorted(
        name
        for name, cls in classes.items()
        if not issubclass(cls, (CurvedswimError, Warning)) and name not in NOT_DOMAIN_ERRORS
    )
    assert not outside, f"not CurvedswimError subclasses: {outside}"
    for name in ("curvedswim.model.layout_schema.LayoutError", "curvedswim.cli.common.BadInput",
                 "curvedswim.sweeps.cluster.BadChunk", "curvedswim.sweeps.cluster.WorkerMismatch",
                 "curvedswim.model.expressions.UnknownNameError"):
        assert issubclass(classes[name], CurvedswimError), name


def test_the_exceptions_are_real_and_not_domain_errors():
    """Each listed exception exists (a stale entry would hide nothing) and is not a
    CurvedswimError (else the command would print it as bad input); warnings are not either."""
    classes = _exception_classes()
    for name in NOT_DOMAIN_ERRORS:
        assert name in classes, f"{name} is listed but no longer defined"
        assert not issubclass(classes[name], CurvedswimError), name
    warnings = [cls for cls in classes.values() if issubclass(cls, Warning)]
    assert warnings and not any(issubclass(cls, CurvedswimError) for cls in warnings)


def test_the_base_is_a_value_error_importable_from_the_package_root():
    from curvedswim import CurvedswimError as from_root

    assert from_root is CurvedswimError
    assert "CurvedswimError" in curvedswim.__all__
    assert issubclass(CurvedswimError, ValueError)  # callers' `except ValueError` still catch


def test_a_new_domain_error_from_deep_inside_a_verb_exits_2_with_one_line(monkeypatch, capsys):
    class UnheardOfError(CurvedswimError):
        pass

    def refuse(*arguments, **keywords):
        raise UnheardOfError("the layout has a wobble at key 'surface.kind'\nsecond line")

    monkeypatch.setattr("curvedswim.swimmer.Swimmer.from_layout", refuse)
    assert main(["derive", "paper2022"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == "curvedswim: error: the layout has a wobble at key 'surface.kind'\n"


@pytest.mark.parametrize(
    "problem",
    [ValueError("a plain ValueError"), RuntimeError("a bug"), ConnectionError("lost")],
    ids=["ValueError", "RuntimeError", "ConnectionError"],
)
def test_an_error_that_is_not_a_domain_error_keeps_its_traceback(monkeypatch, problem):
    def fail(*arguments, **keywords):
        raise problem

    monkeypatch.setattr("curvedswim.swimmer.Swimmer.from_layout", fail)
    with pytest.raises(type(problem)):
        main(["derive", "paper2022"])


def test_no_module_defines_or_names_environment_error():
    """The builtin's name (an alias of OSError) is neither shadowed nor used: a reference left
    behind by the rename would silently mean OSError."""
    for module in _modules():
        assert "EnvironmentError" not in vars(module), module.__name__
    for path in sorted(SOURCE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            names = (
                [node.name] if isinstance(node, ast.ClassDef)
                else [node.id] if isinstance(node, ast.Name)
                else [node.attr] if isinstance(node, ast.Attribute)
                else [alias.name for alias in node.names] if isinstance(node, ast.ImportFrom)
                else []
            )
            assert "EnvironmentError" not in names, f"{path}:{node.lineno}"
