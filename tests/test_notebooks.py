"""The teaching notebooks: stored without outputs, each opening with a markdown cell that
says what it shows and cites the paper, listed in notebooks/README.md, and each running
top to bottom without an error (or anything on stderr) in a python3 kernel of this
interpreter."""

import json
import sys
import time
from pathlib import Path

import pytest

FOLDER = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(FOLDER.glob("*.ipynb"))
EXPECTED = {"01_geometric_phase", "02_friction_plateau", "03_new_layout", "04_optimal_gaits"}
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
