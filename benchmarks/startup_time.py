"""How long the command line takes to start, and what the model cache saves.

Times, side by side in one run (each command run REPEATS times, interleaved, the median
reported): ``curvedswim --help`` and each ``curvedswim VERB --help`` (target: under 0.3 s),
then ``curvedswim derive paper2022 --json`` and ``curvedswim theory paper2022 --json`` with a
cold model cache (its models/ folder emptied before each run; compiled libraries kept, so
only the SymPy derivation differs) against a warm one, with their ratio; last, the warm
``curvedswim theory paper2022`` against its 1 s target, beside the old path it replaced (the
same command after deriving the closed forms with SymPy's RotatingWave and importing scipy's
optimize and integrate for brentq and quad, as theory.py did before generated_rotating_wave.py).

    python benchmarks/startup_time.py [--repeats 5]

Prints a Markdown table and writes nothing else: the caches live in a temporary folder
($CURVEDSWIM_CACHE), removed at the end.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HELP_TARGET = 0.3  # s
THEORY_TARGET = 1.0  # s, warm
# the old path of `curvedswim theory paper2022`: its SymPy derivation and scipy imports, then the command
OLD_THEORY = (
    "from curvedswim.symbolic import RotatingWave\n"
    "rw = RotatingWave()\n"
    "for name in ('L_ss', 'phi_ss', 'L_ss_over_phi_ss', 'cutoff_friction', 'envelope_period'):\n"
    "    getattr(rw, name)\n"
    "import scipy.optimize, scipy.integrate\n"
    "from curvedswim.cli import main\n"
    "raise SystemExit(main(['theory', 'paper2022']))\n"
)


def command() -> list:
    """How to run curvedswim: its console script, else ``python -m curvedswim``."""
    script = shutil.which("curvedswim")
    return [script] if script else [sys.executable, "-m", "curvedswim"]


def verbs() -> list:
    from curvedswim.cli import VERBS

    return [verb.__name__.rsplit(".", 1)[-1] for verb in VERBS]


def run_once(arguments: list, env: dict, program: list | None = None) -> float:
    """Seconds of one run (wall clock) of curvedswim, or of ``program``; a failed run is an error."""
    start = time.perf_counter()
    done = subprocess.run(program or [*command(), *arguments], env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"curvedswim {' '.join(arguments)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs of each command (default 5); the median counts")
    options = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="curvedswim-startup-") as folder:
        env = {**os.environ, "CURVEDSWIM_CACHE": folder}
        env.pop("CURVEDSWIM_NO_MODEL_CACHE", None)
        models = Path(folder) / "models"
        helps = [["--help"]] + [[verb, "--help"] for verb in verbs()]
        pairs = [["derive", "paper2022", "--json"], ["theory", "paper2022", "--json"]]
        for arguments in pairs:
            run_once(arguments, env)  # compiles what theory needs once, so cold and warm differ only in models/
        times: dict = {}
        for _ in range(options.repeats):  # interleaved: a slow moment of the machine hits every row alike
            for arguments in helps:
                times.setdefault(" ".join(arguments), []).append(run_once(arguments, env))
            for arguments in pairs:
                name = " ".join(arguments)
                shutil.rmtree(models, ignore_errors=True)
                times.setdefault((name, "cold"), []).append(run_once(arguments, env))
                times.setdefault((name, "warm"), []).append(run_once(arguments, env))
            theory = ["theory", "paper2022"]
            times.setdefault("theory new", []).append(run_once(theory, env))
            old = [sys.executable, "-c", OLD_THEORY]
            times.setdefault("theory old", []).append(run_once(theory, env, old))
    median = {key: statistics.median(values) for key, values in times.items()}
    print(f"curvedswim start-up, median of {options.repeats} runs (s); command: {' '.join(command())}\n")
    print("| command | median s | min s | max s | target |")
    print("| --- | ---: | ---: | ---: | --- |")
    for arguments in helps:
        key = " ".join(arguments)
        verdict = "ok" if median[key] < HELP_TARGET else "MISS"
        print(f"| curvedswim {key} | {median[key]:.3f} | {min(times[key]):.3f} | {max(times[key]):.3f} | "
              f"< {HELP_TARGET} s: {verdict} |")
    print("\n| command | cold model cache s | warm s | cold / warm |")
    print("| --- | ---: | ---: | ---: |")
    for arguments in pairs:
        name = " ".join(arguments)
        cold, warm = median[(name, "cold")], median[(name, "warm")]
        print(f"| curvedswim {name} | {cold:.3f} | {warm:.3f} | {cold / warm:.2f} |")
    new, old = median["theory new"], median["theory old"]
    verdict = "ok" if new <= THEORY_TARGET else "MISS"
    print("\n| command (warm) | now s | old path s | old / now | target |")
    print("| --- | ---: | ---: | ---: | --- |")
    print(f"| curvedswim theory paper2022 | {new:.3f} | {old:.3f} | {old / new:.2f} | "
          f"<= {THEORY_TARGET} s: {verdict} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
