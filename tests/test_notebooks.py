"""The teaching notebooks: stored without outputs, each opening with a markdown cell that
says what it shows and cites the paper, with its equations in LaTeX in the markdown, ending
with an Exercises cell, referring to nothing outside the repository, listed in
notebooks/README.md, and each running top to bottom without an error (or anything on
stderr) in a python3 kernel of this interpreter."""

import json
import re
import sys
import time
from pathlib import Path

import pytest

FOLDER = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(FOLDER.glob("*.ipynb"))
EXPECTED = {
    "01_geometric_phase",
    "02_friction_plateau",
    "03_new_layout",
    "04_optimal_gaits",
    "05_which_curvature",
}
CELL_TIMEOUT = 120  # s, per cell


def ids(paths):
    return [path.stem for path in paths]


def read(path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def test_the_four_notebooks_are_there():
    assert EXPECTED <= {path.stem for path in NOTEBOOKS}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_stored_without_outputs(path):
    notebook = read(path)
    for index, cell in enumerate(notebook["cells"]):
        if cell["cell_type"] == "code":
            assert cell.get("outputs") == [], f"{path.name}: cell {index} has outputs; strip them"
            assert cell.get("execution_count") is None, f"{path.name}: cell {index} has an execution count"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_opens_by_saying_what_it_shows(path):
    first = read(path)["cells"][0]
    text = "".join(first["source"])
    assert first["cell_type"] == "markdown" and text.startswith("# ")
    assert "Fig." in text, f"{path.name}: the opening cell should cite the paper's figures"


def markdown(path) -> list[str]:
    return ["".join(cell["source"]) for cell in read(path)["cells"] if cell["cell_type"] == "markdown"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_equations_in_latex(path):
    """The key equations are typeset: inline $...$ or display $$...$$ math with a LaTeX
    command in it (not only Unicode or code output)."""
    maths = [m for text in markdown(path) for m in re.findall(r"\$\$(.+?)\$\$|\$([^$\n]+?)\$", text, re.S)]
    commands = [m for pair in maths for m in pair if "\\" in m]
    assert commands, f"{path.name}: no LaTeX ($...$ with a \\command) in any markdown cell"
    assert any("$$" in text for text in markdown(path)), f"{path.name}: no displayed equation ($$...$$)"
    for index, text in enumerate(markdown(path)):
        unescaped = len(re.findall(r"(?<!\\)\$", text))
        assert unescaped % 2 == 0, f"{path.name}: markdown cell {index} has an unpaired $ ({text[:60]!r}...)"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_ends_with_exercises(path):
    last = read(path)["cells"][-1]
    text = "".join(last["source"])
    assert last["cell_type"] == "markdown" and text.startswith("## Exercises"), \
        f"{path.name}: the last cell should be a markdown cell starting '## Exercises'"
    assert text.count("\n1. ") + text.count("\n- ") >= 1 and "`" in text, \
        f"{path.name}: the Exercises cell should list knobs (variables in `code`)"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_refers_to_nothing_outside_the_repository(path):
    """No notes or paths outside a clone (../shared, DESIGN.md): the paper by title and
    authors, the repository's docs/ by relative links that exist."""
    raw = path.read_text(encoding="utf-8")
    for banned in ("../shared", "shared/", "DESIGN"):
        assert banned not in raw, f"{path.name} mentions {banned!r}"
    for link in re.findall(r"\]\((\.\./[^)#\s]+)", "\n".join(markdown(path))):
        assert (FOLDER / link).resolve().exists(), f"{path.name}: link {link} is not in the repository"


def test_the_readme_refers_to_nothing_outside_the_repository():
    readme = (FOLDER / "README.md").read_text(encoding="utf-8")
    for banned in ("../shared", "DESIGN"):
        assert banned not in readme
    for link in re.findall(r"\]\((\.\./[^)#\s]+)", readme):
        assert (FOLDER / link).resolve().exists(), f"README.md: link {link} is not in the repository"


def test_the_readme_lists_every_notebook():
    readme = (FOLDER / "README.md").read_text(encoding="utf-8")
    for path in NOTEBOOKS:
        assert path.name in readme, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=ids(NOTEBOOKS))
def test_runs_top_to_bottom(path):
    import nbclient
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    # the kernel must be this interpreter (the project's environment), not another python3
    notebook.cells.insert(0, nbformat.v4.new_code_cell("import sys\nprint(sys.executable)"))
    client = nbclient.NotebookClient(notebook, timeout=CELL_TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(FOLDER)}})
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError, naming the cell, on any error
    elapsed = time.perf_counter() - start
    executable = notebook.cells[0].outputs[0]["text"].strip()
    assert Path(executable).resolve() == Path(sys.executable).resolve()
    stderr = [(index, output["text"]) for index, cell in enumerate(notebook.cells[1:])
              if cell.cell_type == "code" for output in cell.outputs
              if output.get("output_type") == "stream" and output.get("name") == "stderr"]
    assert not stderr, f"{path.name} wrote to stderr (cell, text): {stderr}"
    print(f"{path.name}: {elapsed:.1f} s")
