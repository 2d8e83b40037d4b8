"""Grid sweep speed: a 2-parameter grid of 256 points through threads and a LocalCluster.

The paper's scenario (paper2022, default gait, smoothed Coulomb) over 16 tau_C values
(log 1e-4 .. 1e-2 kg m^2/s^2) x 16 phase offsets (-150 .. 150 deg), RK4 at dt = 0.01 s to
t_end = 1500 s, through ``curvedswim.sweeps.cluster.run_grid``: the threads backend (CasADi's map
on all cores in this process) and ``scheduler="local"`` (a dask LocalCluster of one-thread
worker processes, one per core), side by side in one run, each warm (the compiled library
in the cache, the cluster started before the clock) and fresh chunk stores.  Then:

* the cost of one chunk as a function of its points, t(n) = a + b n (least squares over
  n = 4, 16, 64 on one thread): ``a`` the fixed cost of a chunk (a run_sweep call), ``b``
  the cost of a point; the smallest chunk whose fixed cost is under 5 % of its time;
* the scheduler's own overhead per task: the round trip of a task that does nothing, over
  200 tasks, and the chunk's time through the cluster less its time in this process;
* the cost of one orbit (``--steady``) per point, and the memory (RSS) of a worker after
  the grid.

    python benchmarks/sweep_grid_speed.py [--t-end 1500] [--out FILE.md]

About 2 minutes on 2 cores.  Time it on an idle machine: it shares the cores it times.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from curvedswim import Scenario, Swimmer
from curvedswim.sweeps.cluster import chunk_spec, run_chunk, run_grid
from curvedswim.files import write_atomic
from curvedswim.sweeps.grid import Chunk, Grid

TAU_C = tuple(float(v) for v in np.geomspace(1e-4, 1e-2, 16))
PHASE = tuple(float(v) for v in np.linspace(-150, 150, 16))
OVERHEAD_TARGET = 0.05


def timed_grid(numeric, grid, scenario, folder, **options):
    start = time.perf_counter()
    result = run_grid(
        numeric,
        "paper2022",
        grid,
        scenario,
        table=Path(folder) / "table.csv",
        folder=Path(folder) / "chunks",
        progress=False,
        **options,
    )
    return time.perf_counter() - start, result


def chunk_seconds(numeric, scenario, points, repeats=2):
    """Best time of one chunk of ``points`` tau_C values on one thread, in this process."""
    text = (Path(__file__).parents[1] / "src/curvedswim/layouts/paper2022.toml").read_text()
    values = tuple(float(v) for v in np.geomspace(1e-4, 1e-2, points))
    best = np.inf
    for repeat in range(repeats):
        chunk = Chunk("tau_c", values, (("phase_offset_deg", 30.0 + repeat),))
        spec = chunk_spec(text, "paper2022", scenario, chunk, False)
        start = time.perf_counter()
        run_chunk(spec, 1, numeric)
        best = min(best, time.perf_counter() - start)
    return best, spec


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=1500.0)
    parser.add_argument("--out", type=Path)
    options = parser.parse_args()
    from distributed import Client, LocalCluster

    cores = os.cpu_count() or 1
    scenario = Scenario(method="rk4", dt=0.01, t_end=options.t_end)
    numeric = Swimmer.from_layout("paper2022").turning_model("benchmark")
    grid = Grid(("tau_c", "phase_offset_deg"), (TAU_C, PHASE))
    lines = []
    say = lambda text="": (print(text, flush=True), lines.append(text))  # noqa: E731
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        timed_grid(numeric, Grid(grid.parameters, ((1e-3,), (0.0,))), scenario, folder / "warm")
        threads, reference = timed_grid(numeric, grid, scenario, folder / "threads", workers=cores)
        started = time.perf_counter()
        cluster = LocalCluster(n_workers=cores, threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
        cluster_start = time.perf_counter() - started
        # warm the workers (model and library loaded from the caches) before the clock
        warm = Grid(grid.parameters, ((1e-3, 2e-3), tuple(float(p) for p in range(cores))))
        _run_on(client, numeric, warm, scenario, folder / "warm-local")
        local, result = _run_on(client, numeric, grid, scenario, folder / "local")
        same = all(
            np.isclose(float(a[k]), float(b[k]), rtol=1e-12, atol=0)
            for a, b in zip(reference["rows"], result["rows"])
            for k in ("phi_end", "L_end")
        )
        started = time.perf_counter()
        client.gather([client.submit(_nothing, i, pure=False) for i in range(200)])
        tasks_per_second = 200 / (time.perf_counter() - started)  # submitted together
        noop_start = time.perf_counter()
        for i in range(50):
            client.submit(_nothing, 1000 + i, pure=False).result()
        round_trip = (time.perf_counter() - noop_start) / 50
        rss = client.run(_rss)
        one, spec = chunk_seconds(numeric, scenario, 16)
        started = time.perf_counter()
        client.submit(run_chunk, spec, pure=False).result()
        through_cluster = time.perf_counter() - started
        client.close()
        cluster.close()
    sizes = (4, 16, 64)
    seconds = [chunk_seconds(numeric, scenario, n)[0] for n in sizes]
    b, a = np.polyfit(sizes, seconds, 1)
    chosen = int(np.ceil(a * (1 - OVERHEAD_TARGET) / (OVERHEAD_TARGET * b)))
    orbit_text = (Path(__file__).parents[1] / "src/curvedswim/layouts/paper2022.toml").read_text()
    orbit_chunk = Chunk("tau_c", (2e-3, 3e-3, 4e-3, 5e-3), (("phase_offset_deg", 60.0),))
    started = time.perf_counter()
    run_chunk(chunk_spec(orbit_text, "paper2022", scenario, orbit_chunk, True), 1, numeric)
    orbit = (time.perf_counter() - started) / 4
    points = len(reference["rows"])
    say(
        f"## Grid sweep: {points} points (16 tau_c x 16 phase_offset_deg), RK4 dt = 0.01 s, "
        f"t_end = {options.t_end:g} s, {cores} cores"
    )
    say()
    say("| backend | seconds | points/s |")
    say("| --- | --- | --- |")
    say(f"| threads ({cores} CasADi threads) | {threads:.2f} | {points / threads:.1f} |")
    say(f"| LocalCluster ({cores} workers x 1 thread) | {local:.2f} | {points / local:.1f} |")
    say()
    say(
        f"LocalCluster / threads time: {local / threads:.2f}; rows equal to 1e-12: {same}; "
        f"cluster start {cluster_start:.2f} s (not in the timings)"
    )
    say(
        f"chunk cost on one thread t(n) = {a:.3f} s + {b * 1e3:.1f} ms x n "
        f"(n = {sizes}: {', '.join(f'{s:.3f}' for s in seconds)} s)"
    )
    say(
        f"transient point (1500 s scaled to t_end): {b * 1e3:.1f} ms on one core; orbit "
        f"(--steady) point: {orbit:.3f} s on one core"
    )
    say(f"fixed cost under {OVERHEAD_TARGET:.0%} of a chunk from {chosen} points")
    say(
        f"scheduler: {tasks_per_second:.0f} empty tasks/s submitted together, one at a time a "
        f"round trip of {round_trip * 1e3:.2f} ms; a 16-point chunk "
        f"{through_cluster:.3f} s through the cluster, {one:.3f} s in process "
        f"(overhead {(through_cluster - one) / one:+.1%})"
    )
    say(f"worker RSS after the grid: {', '.join(f'{v / 2**20:.0f} MiB' for v in rss.values())}")
    if options.out:
        write_atomic(options.out, "\n".join(lines) + "\n")


def _run_on(client, numeric, grid, scenario, folder):
    """run_grid through the running ``client`` (its scheduler's address)."""
    address = client.scheduler.address
    return timed_grid(numeric, grid, scenario, folder, scheduler=address)


def _nothing(value):
    return value


def _rss():
    import psutil

    return psutil.Process().memory_info().rss


if __name__ == "__main__":
    main()
