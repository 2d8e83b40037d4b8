"""The README's API example runs as printed (in a temporary folder)."""

import re
import runpy
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_api_example_runs(tmp_path, monkeypatch, capsys):
    [example] = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    script = tmp_path / "example.py"
    script.write_text(example)
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(script), run_name="__main__")
    assert "SteadyState" in capsys.readouterr().out
    assert (tmp_path / "optimum.csv").read_text().startswith("t,theta_h,theta_v\n")
