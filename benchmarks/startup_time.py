"""How long the command line takes to start, and what the model cache saves.

Times, side by side in one run (each command run REPEATS times, interleaved, the median
reported): ``curvedswim --help`` and each ``curvedswim VERB --help`` (target: under 0.3 s),
then ``curvedswim derive paper2022 --json`` and ``curvedswim theory paper2022 --json`` with a
cold model cache (its models/ folder emptied before each run; compiled libraries kept, so
only the SymPy derivation differs) against a warm one, with their ratio; last, the warm
``curvedswim theory paper2022`` against its 1 s target (wall clock, and the CPU time of the
process, which a busy machine inflates less), beside the old path it replaced (the same command
after deriving the closed forms with SymPy's RotatingWave and importing scipy's optimize and
integrate for brentq and quad, as theory.py did before generated_rotating_wave.py), and the
floor under it: an empty interpreter, ``import numpy, casadi`` (the model's functions) and
``import numpy, casadi, scipy.optimize, scipy.integrate`` (brentq and quad, which the theory
needs and imports where it uses them).

Modules are read from bytecode, as in an installed package: the runs write theirs into the
temporary folder ($PYTHONPYCACHEPREFIX; $PYTHONDONTWRITEBYTECODE is dropped for them), so a
checkout that never wrote .pyc files is not timed compiling its sources.

    python benchmarks/startup_time.py [--repeats 5]

Prints a Markdown table and writes nothing else: the caches live in a temporary folder
($CURVEDSWIM_CACHE), removed at the end.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HELP_TARGET = 0.3  # s
THEORY_TARGET = 1.0  # s, warm
FLOOR = {  # what no curvedswim code can save: the interpreter and the libraries the theory needs
    "python -c pass": "pass",
    "import numpy, casadi": "import numpy, casadi",
    "+ scipy.optimize, scipy.integrate": "import numpy, casadi, scipy.optimize, scipy.integrate",
}
# the old path of `curvedswim theory paper2022`: its SymPy derivation and scipy imports, then the command
OLD_THEORY = (
    "from curvedswim.model.symbolic import RotatingWave\n"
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


def run_once(arguments: list, env: dict, program: list | None = None, cpu: list | None = None) -> float:
    """Seconds of one run (wall clock) of curvedswim, or of ``program``; a failed run is an error.
    ``cpu`` gets the run's CPU seconds (user + system) appended."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(program or [*command(), *arguments], env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"curvedswim {' '.join(arguments)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    if cpu is not None:
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs of each command (default 5); the median counts")
    options = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="curvedswim-startup-") as folder:
        env = {**os.environ, "CURVEDSWIM_CACHE": folder, "PYTHONPYCACHEPREFIX": str(Path(folder) / "pyc")}
        env.pop("CURVEDSWIM_NO_MODEL_CACHE", None)
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        models = Path(folder) / "models"
        helps = [["--help"]] + [[verb, "--help"] for verb in verbs()]
        pairs = [["derive", "paper2022", "--json"], ["theory", "paper2022", "--json"]]
        for arguments in pairs:
            run_once(arguments, env)  # compiles what theory needs once, so cold and warm differ only in models/
        run_once(["theory", "paper2022"], env, [sys.executable, "-c", OLD_THEORY])  # its bytecode too
        for code in FLOOR.values():
            run_once([], env, [sys.executable, "-c", code])
        times: dict = {}
        cpu: dict = {}
        for _ in range(options.repeats):  # interleaved: a slow moment of the machine hits every row alike
            for arguments in helps:
                times.setdefault(" ".join(arguments), []).append(run_once(arguments, env))
            for arguments in pairs:
                name = " ".join(arguments)
                shutil.rmtree(models, ignore_errors=True)
                times.setdefault((name, "cold"), []).append(run_once(arguments, env))
                times.setdefault((name, "warm"), []).append(run_once(arguments, env))
            theory = ["theory", "paper2022"]
            times.setdefault("theory new", []).append(run_once(theory, env, cpu=cpu.setdefault("theory new", [])))
            old = [sys.executable, "-c", OLD_THEORY]
            times.setdefault("theory old", []).append(
                run_once(theory, env, old, cpu=cpu.setdefault("theory old", []))
            )
            for name, code in FLOOR.items():
                program = [sys.executable, "-c", code]
                times.setdefault(name, []).append(run_once([], env, program, cpu=cpu.setdefault(name, [])))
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
    cpu_median = {key: statistics.median(values) for key, values in cpu.items()}
    verdict = "ok" if new <= THEORY_TARGET else "MISS"
    cpu_verdict = "ok" if cpu_median["theory new"] <= THEORY_TARGET else "MISS"
    print("\n| command (warm) | now s | old path s | old / now | target |")
    print("| --- | ---: | ---: | ---: | --- |")
    print(f"| curvedswim theory paper2022, wall | {new:.3f} | {old:.3f} | {old / new:.2f} | "
          f"<= {THEORY_TARGET} s: {verdict} |")
    print(f"| curvedswim theory paper2022, CPU | {cpu_median['theory new']:.3f} | "
          f"{cpu_median['theory old']:.3f} | {cpu_median['theory old'] / cpu_median['theory new']:.2f} | "
          f"<= {THEORY_TARGET} s: {cpu_verdict} |")
    print("\n| the floor under it | wall s | CPU s |")
    print("| --- | ---: | ---: |")
    for name in FLOOR:
        print(f"| {name} | {median[name]:.3f} | {cpu_median[name]:.3f} |")
    print(f"| curvedswim's own share of theory paper2022 | "
          f"{new - median[list(FLOOR)[-1]]:.3f} | {cpu_median['theory new'] - cpu_median[list(FLOOR)[-1]]:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
