"""Campaigns, measured from Python.

    python benches/campaign.py [--runs 1000] [--memory-runs 10000]

1. ``--runs`` runs of the 40 s Sea State III TP-SMC scenario at 1 kHz, each with its own sea,
   metrics only, as a campaign on the local threads (all cores), against the same runs in one
   ``simulate_batch`` call (the Rust batch alone: no chunks, no files); then the same campaign
   on a 2-worker Dask ``LocalCluster`` (a process per worker, one thread each), against local.
2. Memory: peak RSS of a campaign of ``--memory-runs`` short runs (2 s at 10 ms) against one
   of a tenth as many, each in a fresh subprocess: flat if the store, not memory, holds the rows.

Times are single runs of the whole campaign (they last tens of seconds); ratios are taken in
the same process.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from offshore_crane import campaign, simulate_batch

SEA_STATE_III = """
title = "benchmark: TP-SMC in Sea State III, a sea per run"
duration = {duration}
dt = {dt}

[move]
start = [0.0, 0.0, 10.0]
target = [5.0, 10.0, 8.0]
duration = 15.0
shaper = "zvd"
damping_ratio = 0.02

[ship]
kind = "sea-state"
code = 3
heading_deg = 135.0
n_components = 200

[[run]]
label = "TP-SMC"
controller = {{ kind = "tp-smc" }}

[campaign]
seed = 1
repetitions = {runs}
"""


def write(folder: Path, runs: int, duration: float = 40.0, dt: float = 0.001) -> Path:
    path = folder / f"bench_{runs}_{duration:g}.toml"
    path.write_text(SEA_STATE_III.format(runs=runs, duration=duration, dt=dt))
    return path


def speed(runs: int) -> None:
    from distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        c = campaign.load_campaign(write(folder, runs))
        t = time.perf_counter()
        scenarios = c.scenarios(range(runs))
        simulate_batch(scenarios)
        batch = time.perf_counter() - t
        t = time.perf_counter()
        campaign.run_campaign(c, folder / "local", progress=False)
        local = time.perf_counter() - t
        with (
            LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(
                lambda: __import__("offshore_crane.campaign")
            )  # workers import the package before the clock starts
            t = time.perf_counter()
            campaign.run_campaign(c, folder / "dask", client=client, progress=False)
            dask = time.perf_counter() - t
        same = campaign.read_results(folder / "local").equals(campaign.read_results(folder / "dask"))
    print(f"{runs} runs of 40 s Sea State III TP-SMC at 1 kHz, a sea each, metrics only:")
    print(f"  one simulate_batch call (building the scenarios included): {batch:.2f} s")
    print(
        f"  campaign, local threads:  {local:.2f} s ({runs / local:.1f} runs/s; {local / batch:.3f}x the batch)"
    )
    print(
        f"  campaign, 2-worker Dask LocalCluster: {dask:.2f} s ({dask / local:.3f}x local); same rows: {same}"
    )


MEASURE = """
import resource, sys
from offshore_crane import campaign
campaign.run_campaign(sys.argv[1], sys.argv[2], progress=False, chunk_size=64)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def memory(runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        peaks = {}
        for n in (runs // 10, runs):
            path = write(folder, n, duration=2.0, dt=0.01)
            out = subprocess.run(
                [sys.executable, "-c", MEASURE, str(path), str(folder / f"out{n}")],
                capture_output=True,
                text=True,
                check=True,
            )
            peaks[n] = int(out.stdout.split()[-1]) / 1024
    small, large = peaks[runs // 10], peaks[runs]
    print(
        f"peak RSS of a campaign of 2 s runs: {runs // 10} runs {small:.1f} MB, {runs} runs {large:.1f} MB "
        f"({large / small:.3f}x for 10x the runs)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--memory-runs", type=int, default=10000)
    args = parser.parse_args()
    speed(args.runs)
    memory(args.memory_runs)


if __name__ == "__main__":
    main()
