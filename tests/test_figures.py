"""The reproduction as a whole: each figure its own maker (``--only NAME`` writes only NAME),
every figure with its data beside it as NAME.csv, no text outside any figure, and the summary
table's rows with their paper numbers."""

import csv

import pytest

from curvedswim.cli import main
from curvedswim.reproduce import FIGURES, reproduce


def _figure_names(folder):
    return {path.stem for path in folder.glob("*.png")}


def read_data(path):
    """(header line, rows as dicts) of a figure's CSV."""
    with open(path, newline="") as stream:
        first = stream.readline()
        return first, list(csv.DictReader(stream))


def test_only_writes_only_the_figures_it_names(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig1b", "table", "--no-progress"]) == 0
    written = capsys.readouterr().out.split()
    assert len(_figure_names(tmp_path)) == 1
    (stem,) = _figure_names(tmp_path)
    assert stem.startswith("fig1b")
    assert {path.name for path in tmp_path.iterdir()} == {
        f"{stem}.png", f"{stem}.pdf", f"{stem}.csv", "summary.md", "summary.csv"
    } | {path.name for path in tmp_path.glob(f"{stem}_*.csv")}
    assert all(str(path) in written for path in tmp_path.iterdir())


def test_a_partial_run_leaves_the_summary_alone_and_a_bad_out_is_refused(tmp_path, capsys):
    reproduce(tmp_path, ["table"], progress=False)
    summary = (tmp_path / "summary.csv").read_text()
    reproduce(tmp_path, ["fig1b"], progress=False)  # no table: the summary is not rewritten
    assert (tmp_path / "summary.csv").read_text() == summary
    (tmp_path / "afile").write_text("")
    assert main(["reproduce", "--out", str(tmp_path / "afile"), "--only", "table"]) == 2
    assert main(["reproduce", "--out", str(tmp_path / "afile" / "x"), "--only", "table"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 2 and all(line.startswith("curvedswim: error: --out") for line in errors)


def test_the_progress_bar_counts_every_figure_it_makes(tmp_path, progress_bars):
    reproduce(tmp_path, ["fig1b", "table"], progress=True)
    (bar,) = progress_bars
    assert bar.settings["total"] == 2 and sum(bar.updates) == 2


def test_a_figure_named_twice_is_made_once(tmp_path, progress_bars):
    reproduce(tmp_path, ["table", "table"], progress=True)
    assert progress_bars[0].settings["total"] == 1


def test_the_summary_rows_set_the_papers_number_beside_ours(tmp_path):
    result = reproduce(tmp_path, ["table"], progress=False)
    with open(tmp_path / "summary.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == len(result.rows)
    stated = [row for row in rows if row["paper"]]
    assert stated, "the tilt's torque is stated in the paper"
    for row in stated:
        paper, ours = float(row["paper"]), float(row["value"])
        assert float(row["difference_percent"]) == pytest.approx(100 * (ours - paper) / abs(paper))
    # a Markdown row per claim, the pipes inside a claim escaped so the columns stay seven
    table = [line for line in (tmp_path / "summary.md").read_text().splitlines() if line.startswith("| ")]
    assert len(table) == len(rows) + 1
    assert all(line.replace("\\|", "").count("|") == 8 for line in table)


@pytest.mark.slow
def test_every_figure_has_its_data_and_no_text_outside_it(tmp_path):
    result = reproduce(tmp_path, progress=False)
    figures = _figure_names(tmp_path)
    assert len(figures) == len(FIGURES) - 1  # every maker but the table draws one figure
    for stem in figures:
        header, rows = read_data(tmp_path / f"{stem}.csv")
        assert header.startswith(f"# {stem}: ") and "settings:" in header, stem
        assert rows, stem
    assert result.clipped and not any(result.clipped.values()), result.clipped


def test_figures_made_in_two_processes_are_those_made_in_one(tmp_path):
    one = reproduce(tmp_path / "one", ["fig1b", "s5", "table"], progress=False, jobs=1)
    two = reproduce(tmp_path / "two", ["fig1b", "s5", "table"], progress=False, jobs=2)
    assert [(row.claim, row.ours, row.note) for row in one.rows] == [
        (row.claim, row.ours, row.note) for row in two.rows
    ]
    assert [path.name for path in one.written] == [path.name for path in two.written]
    for path in one.written:
        if path.suffix == ".csv":
            assert path.read_text() == (tmp_path / "two" / path.name).read_text(), path.name
    assert (tmp_path / "one" / "summary.csv").read_text() == (tmp_path / "two" / "summary.csv").read_text()


def test_jobs_below_one_are_refused(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "table", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
