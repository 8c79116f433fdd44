"""The Sea State IV tuned TP-SMC against the paper's, on a few of the held-out seas of the
shipped comparison campaign (docs/control.md has the full 50-sea comparison)."""

import numpy as np

from offshore_crane import simulate_batch
from offshore_crane.campaign import load_campaign
from offshore_crane.campaign.design import SHIPPED_DIR


def test_the_tuned_gains_beat_the_papers_on_held_out_seas():
    c = load_campaign(SHIPPED_DIR / "tuned_tp_smc_sea_state_4.toml", repetitions=6)
    assert c.labels == ("tuned TP-SMC", "paper TP-SMC")
    results = simulate_batch(c.scenarios(range(c.runs)))
    metrics = [r.metrics() for r in results]
    tuned, paper = metrics[0::2], metrics[1::2]  # runs alternate the two labels, sea by sea

    def diff(name):
        return np.array([getattr(t, name) - getattr(p, name) for p, t in zip(paper, tuned, strict=True)])

    # Measured on these 6 seas: the tuned gains win every sea on both residual sways and on
    # the RMSE after arrival in x and y (the full campaign: 90 to 98 % of 50 seas).
    for name in (
        "residual_lateral_sway",
        "residual_longitudinal_sway",
        "rmse_after_arrival_x",
        "rmse_after_arrival_y",
    ):
        assert np.all(diff(name) < 0), (name, diff(name))
    # Peak forces are extremes of the sea: the median peak is lower on every axis (measured on
    # these seas: fx 4954 against 5522 N, fy 19385 against 23401 N, fl 208085 against 208179 N).
    for axis in ("max_fx", "max_fy", "max_fl"):
        assert np.median(diff(axis)) < 0, axis
