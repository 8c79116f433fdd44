"""The robustness study's bookkeeping on constructed data, and a small study end to end."""

import math

import pandas as pd

from offshore_crane import robustness


def test_margins_walk_from_the_ideal_end_and_stop_at_the_first_failure():
    rows = []
    for level, placed in zip(robustness.DELAYS, (1, 1, 1, 0.5, 1, 0, 0, 0), strict=True):
        rows.append({"study": "delay", "level": level, "label": "A", "placed": placed, "completed": 1.0})
    for level in robustness.NOISE:
        rows.append({"study": "noise", "level": level, "label": "A", "placed": 1.0, "completed": 1.0})
    for level, placed in zip(robustness.SATURATION, (0.9, 1, 1, 1, 1, 1), strict=True):
        rows.append({"study": "saturation", "level": level, "label": "A", "placed": placed, "completed": 1.0})
    m = robustness.margins(pd.DataFrame(rows))["A"]
    # A later success after a failure does not count (0.1 s places every sea, 0.05 s did not).
    assert m["delay"] == 0.02 and m["noise"] == 0.01 and math.isnan(m["saturation"])


def test_a_small_study_runs_and_summarizes(monkeypatch, tmp_path):
    monkeypatch.setattr(robustness, "DELAYS", (0.0, 0.1))
    monkeypatch.setattr(robustness, "NOISE", (0.0, 0.005))
    monkeypatch.setattr(robustness, "SATURATION", (1.0, 0.5))
    table = robustness.study(seeds=1)
    assert len(table) == 4 * (2 + 2 + 2)  # TP-SMC, ASMC, TP-PD and the MPC
    s = robustness.summarize(table)
    ideal = s[(s["study"] == "delay") & (s["level"] == 0.0)].set_index("label")
    assert ideal.loc["TP-SMC", "placed"] == 1.0 and ideal.loc["TP-SMC", "completed"] == 1.0
    # The noise runs with zero noise are the delay runs with zero delay: the same ideal crane.
    quiet = s[(s["study"] == "noise") & (s["level"] == 0.0)].set_index("label")
    assert (quiet["rmse_y_median"] == ideal["rmse_y_median"]).all()
    assert len(robustness.plot(s, tmp_path)) == 3
    # At half its ideal peak the MPC, told its drives' limits, keeps its command inside them.
    half = table[(table["study"] == "saturation") & (table["level"] == 0.5) & (table["label"] == "MPC")]
    full = table[(table["study"] == "saturation") & (table["level"] == 1.0) & (table["label"] == "MPC")]
    assert half["max_fy"].iloc[0] <= 0.5 * full["max_fy"].iloc[0] * (1 + 1e-12)
