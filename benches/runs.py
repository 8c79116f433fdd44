"""Runs that carry their own sea, measured from Python in one process.

    python benches/runs.py

1. A 60 s TP-SMC run at 1 kHz with Sea State III generated in the loop, against the same run
   in still water (everything included: describing, running, the result).
2. ``simulate_batch`` of 64 runs of 40 s, each with its own sea seed, metrics only: 2 threads
   against 1.
3. Peak memory of a metrics-only run of 3 h simulated at 1 kHz (in a fresh subprocess, whose
   peak RSS is read from the kernel: VmHWM of /proc/self/status), against an interpreter that
   only imports the package.

Times are the best of a few repetitions; ratios are taken in the same process.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time

import offshore_crane as oc
from offshore_crane import sea


def best(f, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def sea_in_the_loop() -> None:
    ship = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1, heading_deg=135))
    still = oc.Scenario(duration=60.0)
    moving = still.replace(ship=ship)
    oc.simulate(moving)  # the generator of the record is built once and cached
    a = best(lambda: oc.simulate(still))
    b = best(lambda: oc.simulate(moving))
    print(
        f"1. 60 s at 1 kHz from Python: still water {a * 1e3:.1f} ms, Sea State III generated {b * 1e3:.1f} ms, "
        f"ratio {b / a:.2f}"
    )


def batch_speedup() -> None:
    scenarios = [
        oc.Scenario(
            duration=40.0,
            ship=sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=seed, heading_deg=135)),
            record_every=0,
            name=f"seed {seed}",
        )
        for seed in range(64)
    ]
    one = best(lambda: oc.simulate_batch(scenarios, threads=1), repeat=3)
    two = best(lambda: oc.simulate_batch(scenarios, threads=2), repeat=3)
    print(
        f"2. 64 runs of 40 s, own seas, metrics only: 1 thread {one:.2f} s, 2 threads {two:.2f} s, "
        f"speed-up {one / two:.2f}x"
    )


# VmHWM, the peak RSS of this process's own memory. Not getrusage's ru_maxrss: Linux keeps
# that across exec, so a child forked from this (by then 50 MB) process reported the parent's
# size (49 MB for a bare import that peaks at 31 MB).
PEAK = "print(next(line.split()[1] for line in open('/proc/self/status') if line.startswith('VmHWM:')))"
LONG_RUN = (
    "import offshore_crane as oc; from offshore_crane import sea\n"
    "ship = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1))\n"
    "r = oc.simulate(oc.Scenario(duration=3 * 3600.0, ship=ship, record_every=0))\n"
    "assert r.complete, r.stop_reason\n"
)


def peak_memory() -> None:
    def rss(code: str) -> float:
        out = subprocess.run(
            [sys.executable, "-c", code + "\n" + PEAK], capture_output=True, text=True, check=True
        )
        return int(out.stdout.split()[-1]) / 1024  # VmHWM is in KiB

    base = rss("import offshore_crane")
    t = time.perf_counter()
    run = rss(LONG_RUN)
    print(
        f"3. metrics-only run of 3 h at 1 kHz ({time.perf_counter() - t:.1f} s): peak RSS {run:.1f} MB "
        f"(the import alone: {base:.1f} MB)"
    )


if __name__ == "__main__":
    del resource
    sea_in_the_loop()
    batch_speedup()
    peak_memory()
