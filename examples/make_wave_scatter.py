"""Writes python/offshore_crane/data/example_wave_scatter.csv, the example wave scatter diagram
the campaigns' workability uses (docs/campaigns.md).

It is made, not measured: an illustrative site, the joint model of DNV-RP-C205 (section 3.6.3)
with round parameters. Hs follows a three-parameter Weibull distribution (scale 1.6 m, shape
1.4, location 0.1 m); given Hs, ln Tp is normal with mean 1.55 + 0.35 Hs^0.45 and standard
deviation 0.08 + 0.12 exp(-0.5 Hs). Each cell holds the probability of its Hs and Tp bins (bin
centres in the file), in parts per million of the time, so the file reads as hours per 10^6.

    python examples/make_wave_scatter.py
"""

from pathlib import Path

import numpy as np
from scipy import stats

HS = np.arange(0.25, 5.0, 0.5)  # bin centres, m; bins 0.5 m wide
TP = np.arange(3.0, 17.0, 1.0)  # bin centres, s; bins 1 s wide


def scatter() -> np.ndarray:
    hs_edges = np.concatenate([HS - 0.25, [HS[-1] + 0.25]])
    tp_edges = np.concatenate([TP - 0.5, [TP[-1] + 0.5]])
    p_hs = np.diff(stats.weibull_min.cdf(hs_edges, 1.4, loc=0.1, scale=1.6))
    out = np.zeros((HS.size, TP.size))
    for i, h in enumerate(HS):
        mu, sigma = 1.55 + 0.35 * h**0.45, 0.08 + 0.12 * np.exp(-0.5 * h)
        out[i] = p_hs[i] * np.diff(stats.norm.cdf(np.log(tp_edges), mu, sigma))
    return np.round(out * 1e6)


def main() -> None:
    path = (
        Path(__file__).resolve().parent.parent
        / "python"
        / "offshore_crane"
        / "data"
        / "example_wave_scatter.csv"
    )
    lines = [
        "# An illustrative wave scatter diagram made by offshore-crane (examples/make_wave_scatter.py):",
        "# not a measured site. Rows: Hs bin centre (m); columns: Tp bin centre (s); values: parts per",
        "# million of the time (the bins cover 99.2 % of it; workability divides by the file's total).",
        "hs/tp," + ",".join(f"{t:g}" for t in TP),
    ]
    for h, row in zip(HS, scatter(), strict=True):
        lines.append(f"{h:g}," + ",".join(f"{v:.0f}" for v in row))
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
