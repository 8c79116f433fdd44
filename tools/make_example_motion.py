"""Makes python/offshore_crane/data/example_ship_motion.csv, the example measured record.

120 s of the built-in vessel in the Sea State III preset (waves from 45 degrees off the
starboard bow, seed 2026), sampled at 10 Hz as a motion sensor would report it: heave in
centimetres, roll and pitch in degrees with roll positive port-down (the opposite of the
model's convention, to exercise the import options), plus white sensor noise. Run from the
repository root: python tools/make_example_motion.py
"""

from pathlib import Path

import numpy as np

from offshore_crane import sea

OUT = Path(__file__).resolve().parents[1] / "python" / "offshore_crane" / "data" / "example_ship_motion.csv"


def main() -> None:
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=2026, heading_deg=135.0)
    t = np.arange(0.0, 120.0 + 1e-9, 0.1)
    m = sea.ship_motion(waves).sample(t)
    rng = np.random.default_rng(7)
    heave_cm = 100 * m[:, 0] + rng.normal(0, 0.2, len(t))
    roll_deg = -np.rad2deg(m[:, 3]) + rng.normal(0, 0.01, len(t))
    pitch_deg = np.rad2deg(m[:, 6]) + rng.normal(0, 0.01, len(t))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with OUT.open("w", encoding="utf-8") as f:
        f.write("time,heave_cm,roll_deg,pitch_deg\n")
        for row in zip(t, heave_cm, roll_deg, pitch_deg, strict=True):
            f.write("{:.2f},{:.3f},{:.4f},{:.4f}\n".format(*row))
    print(f"wrote {OUT} ({len(t)} samples)")


if __name__ == "__main__":
    main()
