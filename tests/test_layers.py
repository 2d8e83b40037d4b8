"""The package's folders are its layers: no import circle between modules, no import back up.

The import graph of ``src/curvedswim`` is read from the source (``ast``), not by importing
it: every ``import`` and ``from ... import``, at any depth (an import inside a function
counts: it runs as surely as one at the top, only later), relative or absolute.  A
``from a.b import c`` where ``c`` is a module is an import of ``a.b.c``; otherwise of
``a.b`` itself (its ``__init__``, which belongs to folder ``b``).

The layers, lowest first (a module may import its own layer and the layers below it;
modules in one folder may import each other, but never in a circle):

0. base: ``errors``, ``paper`` (the paper's numbers), ``limits``, ``checks``, ``files``, and
   the package's ``__init__`` (``__version__``; it names the public classes for users by
   string, when first asked for, and imports nothing of the package itself)
1. ``store``     the content store and caches
2. ``model``     layouts, SymPy, CasADi
3. ``gaits``     s(t)
4. ``dynamics``  the environment, the march, simulation, servos
5. ``theory``    the averaged theory
6. ``orbits``    period maps, steady states, continuation
7. faces: ``scenario`` (the settings of one run), ``swimmer`` (the robot of a layout)
8. ``optimal``
9. ``sweeps``
10. ``identify``
11. ``viz``
12. ``reproduce``
13. ``cli``, ``__main__``

Two places differ from the order the data flows in, because the code shows it:

* ``theory`` lies below ``orbits``: a steady state is found by Newton from the averaged
  theory's prediction (``orbits.steady`` starts from ``Theory``'s phi_ss and its well), while
  the theory never needs an orbit.
* the faces lie below ``optimal``, ``sweeps``, ``identify`` and ``viz``, not just under
  ``reproduce``: a Swimmer and a Scenario are what those take and build on (a sweep varies one
  field of a Scenario and checks it against ``SWEEPABLE``; a cluster worker, an animation and a
  reorientation build ``Swimmer.from_layout``), and the faces themselves need only the engines
  below them (model, gaits, dynamics, theory, orbits).
"""

import ast
from pathlib import Path

PACKAGE = "curvedswim"
SOURCE = Path(__file__).resolve().parents[1] / "src" / PACKAGE

LAYERS = (
    ("errors", "paper", "limits", "checks", "files", ""),  # "": the package's __init__
    ("store",),
    ("model",),
    ("gaits",),
    ("dynamics",),
    ("theory",),
    ("orbits",),
    ("scenario", "swimmer"),
    ("optimal",),
    ("sweeps",),
    ("identify",),
    ("viz",),
    ("reproduce",),
    ("cli", "__main__"),
)


def modules(source=SOURCE, package=PACKAGE):
    """Dotted name -> path of every module under ``source`` (a package's ``__init__`` is
    named by its package)."""
    found = {}
    for path in sorted(source.rglob("*.py")):
        parts = (package, *path.relative_to(source).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def import_graph(found):
    """Module -> the set of the package's modules it imports anywhere in its text."""
    graph = {}
    for name, path in found.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")
                    parts = parts[: len(parts) - node.level + 1]
                    base = ".".join(parts + ([base] if base else []))
                for alias in node.names:
                    child = f"{base}.{alias.name}"
                    targets.add(child if child in found else base)
        graph[name] = {target for target in targets if target in found and target != name}
    return graph


def circles(graph):
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def layer(name, package=PACKAGE):
    """The index in :data:`LAYERS` of a module's top folder (or root module)."""
    top = name[len(package) + 1 :].split(".")[0] if name != package else ""
    for number, members in enumerate(LAYERS):
        if top in members:
            return number
    raise AssertionError(f"{name} is in no layer: add its folder to LAYERS")


def imports_up(graph):
    """(importer, imported) pairs where the imported module's layer is above the importer's."""
    return sorted((a, b) for a, b in ((a, b) for a in graph for b in graph[a]) if layer(b) > layer(a))


def test_every_module_is_in_a_layer():
    for name in modules():
        layer(name)


def test_no_import_circle_between_modules():
    found = circles(import_graph(modules()))
    assert not found, "import circles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_no_import_from_a_lower_layer_to_a_higher_one():
    found = imports_up(import_graph(modules()))
    assert not found, "imports back up:\n" + "\n".join(
        f"{a} (layer {layer(a)}) imports {b} (layer {layer(b)})" for a, b in found
    )


def test_the_checks_can_fail(tmp_path):
    """A made-up package with a circle and an import back up (one lazy, one relative) is
    caught by both checks."""
    root = tmp_path / PACKAGE
    (root / "gaits").mkdir(parents=True)
    (root / "gaits" / "__init__.py").write_text("")
    (root / "gaits" / "a.py").write_text("from . import b\n")
    (root / "gaits" / "b.py").write_text("def f():\n    from .a import x\n")
    (root / "gaits" / "c.py").write_text("def g():\n    import curvedswim.scenario\n")
    (root / "scenario.py").write_text("from .gaits import a\n")  # down: allowed
    graph = import_graph(modules(root))
    assert circles(graph) == [[f"{PACKAGE}.gaits.a", f"{PACKAGE}.gaits.b"]]
    assert imports_up(graph) == [(f"{PACKAGE}.gaits.c", f"{PACKAGE}.scenario")]
