"""The leaderboard (docs/leaderboard.md): a reduced one end to end, its pairing, its drive
limits told to the MPC, its resume, and its scoring."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import offshore_crane as oc
from offshore_crane.studies import leaderboard as lb

SMALL = dataclasses.replace(
    lb.FULL,
    tp_factors=(1.0,),
    headings_deg=(90.0, 180.0),
    payload_beliefs=(1.0,),
    target_ropes=(4.0,),
    sea_states=(3,),
    hardware=("ideal", "delay 50 ms", "drives 60 %"),
    laws=("TP-SMC", "TP-PD", "MPC"),
)


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    out = tmp_path_factory.mktemp("leaderboard")
    lines = lb.run(out, seeds=2, env=SMALL, progress=False, say=lambda _: None)
    return out, lines


def test_a_reduced_leaderboard_writes_its_ranking_cells_runs_and_figure(board):
    out, lines = board
    for name in (
        "leaderboard.csv",
        "leaderboard_cells.csv",
        "leaderboard_runs.csv",
        "leaderboard_record.csv",
        "leaderboard.png",
        "leaderboard.md",
    ):
        assert (out / name).is_file(), name
    # Every law but TP-SMC has a record in each of the 3 cells.
    record = pd.read_csv(out / "leaderboard_record.csv")
    assert len(record) == 3 * (len(SMALL.laws) - 1)
    assert "cells in which it beats TP-SMC" in (out / "leaderboard.md").read_text()
    ranking = pd.read_csv(out / "leaderboard.csv")
    assert sorted(ranking["label"]) == sorted(SMALL.laws)
    runs = pd.read_csv(out / "leaderboard_runs.csv")
    # 3 cells x 2 conditions x 2 seas x 3 laws.
    assert len(runs) == 3 * 2 * 2 * 3
    cells = pd.read_csv(out / "leaderboard_cells.csv")
    assert len(cells) == 3 * 3
    for _, r in cells.iterrows():
        assert r["placed_low"] <= r["placed"] <= r["placed_high"], r
    # TP-SMC against itself: every pair a tie, counted half.
    assert (cells[cells["label"] == lb.REFERENCE]["win_rate"] == 0.5).all()
    assert len(lines) == 1 + len(SMALL.laws)


def test_every_law_meets_tp_smcs_seas(board):
    out, _ = board
    runs = pd.read_csv(out / "leaderboard_runs.csv")
    keys = ["sea_state", "hardware", "cell", "repetition"]
    seeds = runs.groupby(keys)["seed"].nunique()
    assert (seeds == 1).all()  # one sea per condition and repetition, whatever the law
    assert runs.groupby(keys).size().eq(len(SMALL.laws)).all()


def test_the_drive_limited_cell_limits_the_drives_at_the_share_of_tp_smcs_ideal_peak(board):
    out, _ = board
    runs = pd.read_csv(out / "leaderboard_runs.csv")
    ideal = runs[(runs["hardware"] == "ideal") & (runs["label"] == lb.REFERENCE)]
    limit_x, limit_y = 0.6 * ideal["max_fx"].median(), 0.6 * ideal["max_fy"].median()
    mpc = runs[(runs["hardware"] == "drives 60 %") & (runs["label"] == "MPC")]
    # The MPC is told the limits: its command stays inside them (1e-9 N: the clamp is exact).
    assert (mpc["max_fx"] <= limit_x + 1e-9).all() and (mpc["max_fy"] <= limit_y + 1e-9).all()
    # TP-SMC is not told: its command exceeds the limit the drives then apply.
    tp = runs[(runs["hardware"] == "drives 60 %") & (runs["label"] == lb.REFERENCE)]
    assert (tp["max_fy"] > limit_y).any()


def test_running_again_resumes_every_cell_and_changes_nothing(board):
    out, _ = board
    before = pd.read_csv(out / "leaderboard_runs.csv")
    said: list[str] = []
    lb.run(out, seeds=2, env=SMALL, progress=False, figures=False, say=said.append)
    assert said and all(line.endswith("(resuming)") for line in said), said
    pd.testing.assert_frame_equal(pd.read_csv(out / "leaderboard_runs.csv"), before)


def _run(label: str, status: str, x: float, y: float, rope: float) -> dict[str, object]:
    """One row of a leaderboard table, in the first cell, condition and sea."""
    return {
        "sea_state": 3,
        "hardware": "ideal",
        "cell": 0,
        "repetition": 0,
        "seed": 7,
        "label": label,
        "status": status,
        "rmse_after_arrival_x": x,
        "rmse_after_arrival_y": y,
        "rmse_after_arrival_l": rope,
        **{m: 1.0 for m in lb.SHOWN if not m.startswith("rmse") and m != "energy_difference"},
    }


def test_a_run_that_does_not_complete_loses_and_ties_count_half():
    rows = [
        _run(label, status, rmse, rmse / 2, rmse / 4)
        for label, status, rmse in (
            ("TP-SMC", "completed", 0.1),
            ("A", "diverged", math.nan),
            ("B", "completed", 0.1),
        )
    ]
    s = lb.summarize(pd.DataFrame(rows)).set_index("label")
    assert s.loc["A", "win_rate"] == 0.0 and s.loc["A", "placed"] == 0.0
    assert s.loc["B", "win_rate"] == 0.5 and s.loc["B", "placed"] == 1.0
    assert np.isnan(s.loc["A", "rmse_after_arrival_x_median"])
    assert s.loc["B", "tie_rate"] == 1.0 and s.loc["A", "tie_rate"] == 0.0


def test_a_share_every_sea_agrees_on_has_wilsons_interval_over_the_seas_not_none():
    # Four seas, each won by B and lost by A: the bootstrap over the seas has no width there.
    rows = []
    for sea in range(4):
        for label, rmse in (("TP-SMC", 0.1), ("A", 0.2), ("B", 0.05)):
            rows.append({**_run(label, "completed", rmse, rmse, rmse / 4), "cell": sea, "seed": sea})
    s = lb.summarize(pd.DataFrame(rows)).set_index("label")
    from offshore_crane.campaign.statistics import wilson_interval

    wins, losses = wilson_interval(4, 4), wilson_interval(0, 4)
    assert (s.loc["B", "win_rate"], s.loc["B", "win_low"], s.loc["B", "win_high"]) == (1.0, *wins)
    assert (s.loc["A", "win_low"], s.loc["A", "win_high"]) == losses and wins[0] < 0.6
    # TP-SMC against itself ties every pair: 1/2 by construction, exactly.
    assert (s.loc["TP-SMC", "win_low"], s.loc["TP-SMC", "win_high"]) == (0.5, 0.5)
    # Another law that ties every pair (both fail every sea) is an estimate: Wilson's over 4 seas.
    failing = [
        {**_run(label, "diverged", math.nan, math.nan, math.nan), "cell": sea, "seed": sea}
        for sea in range(4)
        for label in ("TP-SMC", "C")
    ]
    c = lb.summarize(pd.DataFrame(failing)).set_index("label").loc["C"]
    assert (c["win_rate"], c["tie_rate"]) == (0.5, 1.0)
    assert (c["win_low"], c["win_high"]) == wilson_interval(2, 4) and c["win_low"] < 0.5 < c["win_high"]


def test_a_rope_left_off_its_target_is_not_placed():
    rows = [_run(label, "completed", 0.1, 0.1, rope) for label, rope in (("TP-SMC", 12.0), ("B", 0.01))]
    s = lb.summarize(pd.DataFrame(rows)).set_index("label")
    assert s.loc["TP-SMC", "placed"] == 0.0 and s.loc["B", "placed"] == 1.0 and s.loc["B", "win_rate"] == 1.0


def test_the_energy_difference_is_taken_against_the_tp_smc_run_of_the_same_sea():
    rows = []
    for seed, (reference, other) in enumerate(((5e5, 4e5), (6e5, 7e5), (3e5, 3.3e5))):
        for label, energy in (("TP-SMC", reference), ("B", other)):
            rows.append(
                {
                    **_run(label, "completed", 0.1, 0.1, 0.01),
                    "repetition": seed,
                    "seed": seed,
                    "energy": energy,
                }
            )
    s = lb.summarize(pd.DataFrame(rows)).set_index("label")
    # Paired differences -1e5, +1e5, +3e4: their median is 3e4 (unpaired medians would give 1e5).
    assert s.loc["B", "energy_difference_median"] == pytest.approx(3e4)
    assert s.loc["TP-SMC", "energy_difference_median"] == 0.0
    assert s.loc["B", "energy_median"] == pytest.approx(4e5)


def test_the_record_names_the_cells_a_law_loses_and_on_what():
    rows = []
    for hardware, fy in (("ideal", 0.5), ("delay 50 ms", 2.0)):
        for seed in range(3):
            base = {**_run("TP-SMC", "completed", 0.2, 0.2, 0.2), "hardware": hardware, "repetition": seed}
            rows.append({**base, "max_fy": 1.0})
            rows.append(
                {
                    **base,
                    **_run("B", "completed", 0.1, 0.1, 0.1),
                    "hardware": hardware,
                    "repetition": seed,
                    "max_fy": fy,
                }
            )
    # B's residual sways, like TP-SMC's, are 1.0 (_run): equal is not better.
    for r in rows:
        if r["label"] == "B":
            r["residual_lateral_sway"] = r["residual_longitudinal_sway"] = 0.5
    # One of B's runs diverges in the ideal cell: it counts as infinitely large, yet the median
    # of the three pairs still beats TP-SMC.
    rows[1] = {**rows[1], "status": "diverged"}
    rec = lb.record(pd.DataFrame(rows), "B").set_index("hardware")
    assert bool(rec.loc["ideal", "beats"]) and rec.loc["ideal", "loses_on"] == ""
    assert not rec.loc["delay 50 ms", "beats"] and rec.loc["delay 50 ms", "loses_on"] == "max_fy"
    assert rec.loc["delay 50 ms", "max_fy_difference"] == pytest.approx(1.0)
    assert rec.loc["ideal", "rmse_after_arrival_x_difference"] == pytest.approx(-0.1)
    with pytest.raises(ValueError, match="no run of 'C'"):
        lb.record(pd.DataFrame(rows), "C")
    with pytest.raises(ValueError, match="no TP-SMC run"):
        lb.record(
            pd.DataFrame([r for r in rows if not (r["label"] == "TP-SMC" and r["repetition"] == 0)]), "B"
        )


def test_a_cell_split_between_failures_is_a_tie_and_a_cell_of_failures_says_so():
    rows = []
    for seed, (ours, theirs) in enumerate((("diverged", "completed"), ("completed", "diverged"))):
        base = {**_run("TP-SMC", theirs, 0.2, 0.2, 0.2), "repetition": seed}
        rows += [base, {**base, **_run("B", ours, 0.1, 0.1, 0.1), "repetition": seed}]
    # Two pairs, one lost (+inf) and one won (-inf): the median is a tie, 0, not NaN.
    rec = lb.record(pd.DataFrame(rows), "B").iloc[0]
    assert rec["rmse_after_arrival_x_difference"] == 0.0
    assert rec["loses_on"].startswith("rmse_after_arrival_x")
    failing = [{**r, "status": "diverged"} if r["label"] == "B" else r for r in rows]
    failing = [{**r, "status": "completed"} if r["label"] == "TP-SMC" else r for r in failing]
    table = pd.DataFrame(failing)
    records = lb.record(table, "B")
    assert records.iloc[0]["max_fx_difference"] == math.inf
    text = lb.markdown(lb.rank(table), lb.summarize(table), records)
    assert "| B | 0 of 1 | SS3 ideal: over half its runs did not complete |" in text


@pytest.mark.parametrize(
    "change, pattern",
    [
        ({"hardware": ("drives 60 %",)}, r"the drive-limited cells need 'ideal'"),
        ({"laws": ("TP-SMC", "FOO")}, r"laws = \('TP-SMC', 'FOO'\) is not allowed: \['FOO'\] not among"),
        ({"laws": ("TP-PD", "HSMC")}, r"every law is paired against 'TP-SMC', so a board needs it"),
        ({"laws": ("TP-SMC",)}, r"so a board needs it and at least one other"),
        ({"sea_states": (3, 3)}, r"sea_states = \(3, 3\) is not allowed: each may be named once"),
        ({"sea_states": (9,)}, r"sea_states = \(9,\) is not allowed: \[9\] not among \(3, 4, 5\)"),
        ({"headings_deg": ()}, r"headings_deg = \(\) is not allowed"),
    ],
)
def test_an_envelope_it_cannot_run_is_refused_before_any_run(change, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        lb.run_parts(Path("unused"), 1, dataclasses.replace(SMALL, **change))


def test_a_board_stored_with_other_seeds_says_so(board):
    out, _ = board
    with pytest.raises(
        lb.InvalidInputError, match=r"holds 12 runs and this leaderboard's cell has 6 \(seeds = 1\)"
    ):
        lb.run_parts(out, 1, SMALL, progress=False, say=lambda _: None)


def test_the_envelope_preset_beats_tp_smc_in_the_cells_its_first_search_lost(tmp_path, monkeypatch):
    """docs/control.md, "TP-SMC tuned over the envelope": the first search's gains lost Sea State
    III with ideal drives, sway noise and drives at 75 % on the RMSE after arrival in y; the
    preset from the second search beats TP-SMC there. On the leaderboard's first sea of every
    condition (54 pairs a cell, a subset of its seas): the preset's median paired y difference is
    -9.4 mm in the ideal cell, where the first gains' is positive."""
    first = {
        "kind": "tp-smc",
        "lambda": [0.891, 0.628, 2.91],
        "k1": 15.2,
        "k2": -19.3,
        "switching_gain": [3510.0, 10200.0, 18700.0],
        "boundary_layer": 0.127,
    }
    monkeypatch.setitem(lb.LAWS, "first search", first)
    env = dataclasses.replace(
        lb.FULL,
        sea_states=(3,),
        hardware=("ideal", "sway noise 2 mrad", "drives 75 %"),
        laws=("TP-SMC", "TP-SMC tuned (envelope)", "first search"),
    )
    table = lb.run_parts(tmp_path, 1, env, progress=False, say=lambda _: None)
    preset = lb.record(table, "TP-SMC tuned (envelope)").set_index("hardware")
    assert preset["beats"].all(), preset["loses_on"].to_dict()
    old = lb.record(table, "first search").set_index("hardware")
    assert old.loc["ideal", "rmse_after_arrival_y_difference"] > 0
    assert not old.loc["ideal", "beats"]


def test_the_cli_runs_a_smaller_board_and_names_what_it_cannot_run(tmp_path, capsys):
    from offshore_crane.cli import main

    small = ["leaderboard", "--out", str(tmp_path / "b"), "--seeds", "1", "--no-plots"]
    assert main([*small, "--laws", "TP-PD,HSMC"]) == 1
    assert "every law is paired against 'TP-SMC', so a board needs it" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # argparse's exit for a malformed option
        main([*small, "--sea-states", "3,x"])
    assert e.value.code == 2 and "must be comma-separated integers" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()  # refused before anything ran
    assert main([*small, "--laws", "TP-SMC, TP-PD", "--sea-states", "3", "--hardware", "ideal"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("2 laws in 1 cells x 54 conditions x 1 seas: 108 runs")
    ranking = pd.read_csv(tmp_path / "b" / "leaderboard.csv")
    assert sorted(ranking["label"]) == ["TP-PD", "TP-SMC"]
