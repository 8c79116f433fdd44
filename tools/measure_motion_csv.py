"""Measures what reading a large measured-motion CSV costs (the numbers in docs/sea.md).

Writes a record of N samples (default 1.6 million, about 50 MB: the built-in vessel in Sea
State III at 10 Hz, in the format of the example file) to a temporary folder, then reads it
with the default smoothing in a fresh process and prints the time and the peak memory above
what the imports take. Run from the repository root:

    python tools/measure_motion_csv.py            # 1.6 M rows
    python tools/measure_motion_csv.py 200000     # another size
"""

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from offshore_crane import sea


def write_record(path: Path, n: int) -> None:
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=2026, heading_deg=135.0)
    t = 0.05 + 0.1 * np.arange(n)
    m = sea.ship_motion(waves).sample(t)
    rng = np.random.default_rng(7)
    data = np.column_stack(
        [
            t,
            100 * m[:, 0] + rng.normal(0, 0.2, n),
            -np.rad2deg(m[:, 3]) + rng.normal(0, 0.01, n),
            np.rad2deg(m[:, 6]) + rng.normal(0, 0.01, n),
        ]
    )
    with path.open("w", encoding="utf-8") as f:
        f.write("time,heave_cm,roll_deg,pitch_deg\n")
        np.savetxt(f, data, fmt=["%.2f", "%.3f", "%.4f", "%.4f"], delimiter=",")


def peak_mb() -> float:
    """The process's peak resident memory, MB (VmHWM: unlike ru_maxrss it starts afresh at exec)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def read(path: str) -> None:
    base = peak_mb()
    started = time.perf_counter()
    record = sea.read_ship_motion_csv(
        path,
        heave="heave_cm",
        roll="roll_deg",
        pitch="pitch_deg",
        length_unit="cm",
        roll_positive="port-down",
    )
    seconds = time.perf_counter() - started
    peak = peak_mb()
    print(
        f"read and smoothed {record.duration:g} s of record in {seconds:.2f} s; peak memory "
        f"{peak - base:.0f} MB above the {base:.0f} MB of the imports"
    )


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--read":
        read(sys.argv[2])
        return
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_600_000
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "motion.csv"
        write_record(path, n)
        print(f"{n} rows, {path.stat().st_size / 1e6:.0f} MB:", flush=True)
        subprocess.run([sys.executable, __file__, "--read", str(path)], check=True)


if __name__ == "__main__":
    main()
