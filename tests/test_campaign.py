"""Campaigns: the design, the store that survives kills, local and Dask execution, the
statistics against scipy and numpy, limit diagrams and workability on constructed cases."""

import json
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import offshore_crane as oc
from offshore_crane import campaign
from offshore_crane.campaign import limits as lim
from offshore_crane.campaign import statistics as st
from offshore_crane.cli import main

# A short move in a JONSWAP sea (arriving at about 9.3 s: 3 s and the ZVD shaper's period of
# the 10 m pendulum), two controllers: 24 runs of 12 s at dt = 5 ms take about 0.2 s.
BASE = """
title = "test campaign"
duration = 12.0
dt = 0.005

[move]
start = [0.0, 0.0, 10.0]
target = [2.0, 3.0, 9.0]
duration = 3.0

[ship]
kind = "jonswap"
hs = 1.0
tp = 8.0
heading_deg = 135.0
n_components = 50

[[run]]
label = "TP-SMC"
controller = { kind = "tp-smc" }

[[run]]
label = "TP-PD"
controller = { kind = "tp-pd" }
"""

CAMPAIGN = (
    BASE
    + """
[campaign]
seed = 11
repetitions = 3
chunk_size = 4
limits = { residual_longitudinal_sway = 0.02, rmse_after_arrival_x = 0.1 }

[campaign.grid]
"ship.hs" = [0.5, 2.0]
"ship.tp" = [6.0, 9.0]
"""
)


def write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture
def small(tmp_path):
    return write(tmp_path, CAMPAIGN)


# --- the design ------------------------------------------------------------------------------


def test_run_ids_cells_and_paired_seeds(small):
    c = campaign.load_campaign(small)
    assert (c.cells, c.runs, c.labels) == (4, 24, ("TP-SMC", "TP-PD"))
    rows = [c.row(i) for i in range(c.runs)]
    # id = (repetition * cells + cell) * controllers + controller
    assert [(r["cell"], r["repetition"], r["label"]) for r in rows[:4]] == [
        (0, 0, "TP-SMC"),
        (0, 0, "TP-PD"),
        (1, 0, "TP-SMC"),
        (1, 0, "TP-PD"),
    ]
    assert [(r["cell"], r["repetition"]) for r in rows[8:10]] == [(0, 1), (0, 1)]
    assert rows[2]["ship.hs"] == 0.5 and rows[2]["ship.tp"] == 9.0 and rows[2]["cell"] == 1
    # Every controller meets the same sea; every repetition and cell is another sea.
    seeds = {(r["cell"], r["repetition"]): set() for r in rows}
    for r in rows:
        seeds[(r["cell"], r["repetition"])].add(r["seed"])
    assert all(len(s) == 1 for s in seeds.values())
    assert len({next(iter(s)) for s in seeds.values()}) == 12
    # ... drawn from the campaign seed with SeedSequence(seed, spawn_key=(sea, repetition)).
    expected = int(
        np.random.SeedSequence(11, spawn_key=(rows[13]["sea"], rows[13]["repetition"])).generate_state(2)[0]
    )
    assert rows[13]["seed"] == expected


def test_unpaired_campaigns_give_each_run_its_own_sea(tmp_path):
    c = campaign.load_campaign(write(tmp_path, CAMPAIGN.replace("seed = 11", "seed = 11\npaired = false")))
    assert len({c.row(i)["seed"] for i in range(c.runs)}) == c.runs


def test_controller_axes_keep_the_same_seas(tmp_path):
    text = BASE.replace(
        'label = "TP-PD"\ncontroller = { kind = "tp-pd" }', 'label = "ASMC"\ncontroller = { kind = "asmc" }'
    )
    c = campaign.load_campaign(
        write(
            tmp_path,
            text
            + """
[campaign]
seed = 2
repetitions = 2
[campaign.grid]
"controller.k1" = [0.5, 1.0]
"ship.hs" = [1.0, 2.0]
""",
        )
    )
    rows = pd.DataFrame([c.row(i) for i in range(c.runs)])
    # The gain is a controller axis: its two values meet the same seas.
    for _, group in rows.groupby(["ship.hs", "repetition"]):
        assert group["seed"].nunique() == 1 and group["controller.k1"].nunique() == 2
    s = c.scenarios([0, 4])  # k1 = 0.5 and 1.0 (the outer axis: 2 cells apart) of the first sea
    assert (s[0].controller.k1, s[1].controller.k1) == (0.5, 1.0)
    assert np.array_equal(s[0].ship.coefficients, s[1].ship.coefficients)
    assert not np.array_equal(
        s[0].ship.coefficients, c.scenario(8, record_every=0).ship.coefficients
    )  # repetition 1 of the first cell: after the 4 cells' first repetition, 2 runs each


def test_axes_reach_lists_and_the_controllers_belief(tmp_path):
    c = campaign.load_campaign(
        write(
            tmp_path,
            BASE
            + """
[campaign]
[campaign.grid]
"move.target[2]" = [8.0, 9.5]
"controller.model.payload_mass" = [15000.0]
""",
        )
    )
    s = c.scenario(2, record_every=0)  # the second rope length, first controller
    assert s.move.target == (2.0, 3.0, 9.5)
    assert s.controller.model.payload_mass == 15000.0 and s.plant.payload_mass == 20000.0
    assert c.scenario(3, record_every=0).controller.kp == oc.TPPD().kp  # TP-PD has no model: unchanged
    # The Sea State IV preset takes a model like TP-SMC (the kinds that do come from the core's schema).
    tuned = BASE.replace(
        'controller = { kind = "tp-smc" }', 'controller = { kind = "tp-smc", preset = "sea-state-4" }'
    )
    c = campaign.load_campaign(
        write(
            tmp_path,
            tuned
            + """
[campaign]
[campaign.grid]
"controller.model.payload_mass" = [15000.0]
""",
            "tuned.toml",
        )
    )
    s = c.scenario(0, record_every=0)
    assert s.controller.model.payload_mass == 15000.0 and s.controller.k1 == oc.TPSMC.sea_state_4().k1


@pytest.mark.parametrize("method", ["sobol", "lhs"])
def test_random_designs_fill_their_ranges_reproducibly(tmp_path, method):
    text = (
        BASE
        + f"""
[campaign]
seed = 5
[campaign.random]
method = "{method}"
samples = 16
axes = {{ "plant.payload_mass" = {{ low = 10000.0, high = 30000.0 }}, "ship.tp" = {{ low = 5.0, high = 12.0, distribution = "log-uniform" }} }}
"""
    )
    a = campaign.load_campaign(write(tmp_path, text))
    b = campaign.load_campaign(write(tmp_path, text, "again.toml"))
    p = a.random_points
    assert p.shape == (16, 2) and np.array_equal(p, b.random_points)
    assert p[:, 0].min() >= 10000 and p[:, 0].max() <= 30000 and p[:, 1].min() >= 5 and p[:, 1].max() <= 12
    # Stratified: each of 16 equal bins of the unit interval holds exactly one point.
    unit = (p[:, 0] - 10000) / 20000
    assert sorted(np.floor(unit * 16).astype(int)) == list(range(16))
    assert a.scenario(2 * 5, record_every=0).plant.payload_mass == p[5, 0]


# --- bad campaign files ------------------------------------------------------------------


@pytest.mark.parametrize(
    "campaign_table, pattern",
    [
        ("", "needs a \\[campaign\\] table"),
        ("[campaign]\nrepetitions = 0", "campaign.repetitions = 0: must be an integer from 1"),
        ("[campaign]\nsed = 1", "unknown key 'campaign.sed'"),
        (
            "[campaign]\n[campaign.grid]\n'ship.hs' = []",
            "campaign.grid.'ship.hs' = \\[\\]: must be a non-empty list",
        ),
        ("[campaign]\n[campaign.grid]\n'ship.hs' = [1.0, 1.0]", "the values must differ"),
        ("[campaign]\n[campaign.grid]\n'ship.hs' = [1.0, 'big']", "must all be numbers, all strings"),
        (
            "[campaign]\n[campaign.grid]\n'ship.hs' = [1.0, 45.0]",
            "campaign.grid.'ship.hs'\\[1\\] = 45.0: .*ship.hs = 45.0: must be",
        ),
        ("[campaign]\n[campaign.grid]\n'ship.seed' = [1, 2]", "'ship.seed' cannot be varied"),
        ("[campaign]\n[campaign.grid]\n'ship..hs' = [1]", "must be a path such as"),
        ("[campaign]\n[campaign.grid]\n'move.target[5]' = [1.0]", "target\\[5\\] does not exist"),
        ("[campaign]\n[campaign.grid]\n'ship.wave_height' = [1.0]", "unknown key 'ship.wave_height'"),
        (
            "[campaign]\n[campaign.grid]\n'controller.band' = [1.0]",
            "no \\[\\[run\\]\\]'s controller has the key 'band'",
        ),
        (
            "[campaign]\n[campaign.grid]\n'controller.boundary_layer' = [-1.0]",
            "'controller.boundary_layer'\\[0\\] = -1.0: .*boundary_layer = -1.0: must be > 0",
        ),
        (
            "[campaign]\n[campaign.random]\nsamples = 4\naxes = { 'ship.hs' = { low = 2.0, high = 1.0 } }",
            "low < high",
        ),
        (
            "[campaign]\n[campaign.random]\nmethod = 'grid'\nsamples = 4\naxes = { 'ship.hs' = { low = 1.0, high = 2.0 } }",
            "method = 'grid'",
        ),
        (
            "[campaign]\n[campaign.random]\nsamples = 4\naxes = { 'ship.tp' = { low = 0.0, high = 9.0, distribution = 'log-uniform' } }",
            "log-uniform range needs low > 0",
        ),
        ("[campaign]\nlimits = { rmse = 0.1 }", "unknown key 'campaign.limits.rmse'; allowed here: "),
        ("[campaign]\nlimits = { rmse_x = -1 }", "campaign.limits.rmse_x = -1: must be >= 0"),
        (
            "[campaign]\nscatter = 'nowhere.csv'",
            "campaign.scatter = 'nowhere.csv': '.*nowhere.csv' does not exist",
        ),
        (
            "[campaign]\nscatter = 'example'",
            "workability needs limits and campaign.grid axes 'ship.hs' and 'ship.tp'",
        ),
        (
            "[campaign]\n[campaign.grid]\n'run[0].controller.kind' = ['asmc']",
            "an axis starts with one of plant, move",
        ),
        ("[campaign]\n[campaign.grid]\n'ship.hs' = [1, 1.0]", "the values must differ"),
        ("[campaign]\n[campaign.grid]\n'ship.hs[0]' = [1.0]", "hs is not a list in the base scenario"),
        ("[campaign]\n[campaign.grid]\nship.hs = [1.0]", "write a dotted path in quotes"),
        (
            "[campaign]\n[campaign.random]\nsamples = 6\naxes = { 'ship.hs' = { low = 1.0, high = 2.0 } }",
            "a Sobol design needs a power of 2",
        ),
        ("[campaign]\nacceptable_probability = 1.5", "acceptable_probability = 1.5"),
    ],
)
def test_each_kind_of_bad_campaign_gives_its_message(tmp_path, campaign_table, pattern):
    path = write(tmp_path, BASE + campaign_table)
    with pytest.raises(campaign.CampaignError, match=pattern) as e:
        campaign.load_campaign(path)
    assert str(path) in str(e.value)


def test_an_unknown_axis_key_lists_only_the_keys_an_axis_may_vary(tmp_path):
    # ship.seed is a key of the ship table, but an axis may not vary it: offering it in the
    # list of keys allowed would send the user to the next error.
    path = write(tmp_path, BASE + "[campaign]\n[campaign.grid]\n'ship.wave_height' = [1.0]")
    with pytest.raises(campaign.CampaignError) as e:
        campaign.load_campaign(path)
    (line,) = [p for p in e.value.problems if "allowed here" in p]
    allowed = line.split("allowed here: ")[1].split(", ")
    assert "hs" in allowed
    assert "seed" not in allowed


def test_an_unknown_key_of_the_base_scenario_lists_every_key(tmp_path):
    # In the base scenario ship.seed is a key like any other: a typo there is pointed to it.
    path = write(tmp_path, BASE.replace("[ship]\n", "[ship]\nsed = 3\n", 1) + "[campaign]\n")
    with pytest.raises(campaign.CampaignError) as e:
        campaign.load_campaign(path)
    (line,) = [p for p in e.value.problems if "allowed here" in p]
    assert "seed" in line.split("allowed here: ")[1].split(", ")


def test_an_unknown_design_method_is_one_problem_not_two(tmp_path):
    # Six samples are no power of 2: the unknown method must not add Sobol's complaint.
    path = write(
        tmp_path,
        BASE
        + "[campaign]\n[campaign.random]\nmethod = 'halton'\nsamples = 6\naxes = { 'ship.hs' = { low = 1.0, high = 2.0 } }",
    )
    with pytest.raises(campaign.CampaignError, match="method = 'halton'") as e:
        campaign.load_campaign(path)
    assert len(e.value.problems) == 1, e.value.problems


def test_an_axis_a_run_overrides_is_refused(tmp_path):
    text = BASE.replace(
        'label = "TP-PD"\ncontroller = { kind = "tp-pd" }',
        'label = "TP-PD"\ncontroller = { kind = "tp-pd" }\nplant = { payload_mass = 20000.0 }',
    )
    with pytest.raises(campaign.CampaignError, match=r"run\[1\] \('TP-PD'\) sets plant.payload_mass itself"):
        campaign.load_campaign(
            write(tmp_path, text + "[campaign]\n[campaign.grid]\n'plant.payload_mass' = [5000.0, 40000.0]\n")
        )


def test_labels_that_name_the_same_files_are_refused(tmp_path):
    text = BASE.replace('label = "TP-PD"', 'label = "tp smc"')
    with pytest.raises(
        campaign.CampaignError, match="run labels 'TP_SMC' and 'tp smc' name the same output files"
    ):
        campaign.load_campaign(
            write(tmp_path, text.replace('label = "TP-SMC"', 'label = "TP_SMC"') + "[campaign]\n")
        )


def test_a_campaign_too_large_to_count_is_refused(tmp_path):
    grid = f"'ship.hs' = [{', '.join(str(0.1 + 0.01 * i) for i in range(40))}]"
    many = "\n".join(
        f"'move.target[{i % 3}]' = [{', '.join(str(6.0 + 0.01 * j) for j in range(200))}]" for i in range(3)
    )
    text = BASE + "[campaign]\nrepetitions = 10000000\n[campaign.grid]\n" + grid + "\n" + many + "\n"
    with pytest.raises(
        campaign.CampaignError, match="runs \\(cells x repetitions x \\[\\[run\\]\\]s\\): at most 10000000"
    ):
        campaign.load_campaign(write(tmp_path, text))


def test_repetitions_of_a_sea_without_randomness_are_refused(tmp_path):
    text = BASE.replace('kind = "jonswap"', 'kind = "none"').replace(
        "hs = 1.0\ntp = 8.0\nheading_deg = 135.0\nn_components = 50\n", ""
    )
    with pytest.raises(campaign.CampaignError, match="nothing in the scenario is random"):
        campaign.load_campaign(write(tmp_path, text + "[campaign]\nrepetitions = 4\n"))


def test_every_problem_is_reported_at_once(tmp_path):
    with pytest.raises(campaign.CampaignError) as e:
        campaign.load_campaign(
            write(tmp_path, BASE + "[campaign]\nrepetitions = -1\nsed = 2\nlimits = { rmse = 1 }\n")
        )
    assert len(e.value.problems) == 3


# --- running, storing, resuming ----------------------------------------------------------------


def test_a_campaign_end_to_end_matches_single_runs(small, tmp_path):
    done = campaign.run_campaign(small, tmp_path / "out", progress=False)
    table = done.results()
    assert list(table["run_id"]) == list(range(24)) and (table["status"] == "completed").all()
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["runs"] == 24 and manifest["package_version"] == oc.__version__
    assert len(list((tmp_path / "out" / "chunks").glob("chunk-*.parquet"))) == 6
    # Any run rebuilt alone from the file and its id gives the stored numbers, bit for bit.
    c = campaign.load_campaign(small)
    for run_id in (0, 7, 23):
        alone = oc.simulate(c.scenario(run_id)).metrics().as_dict()
        assert np.isfinite(list(alone.values())).sum() >= 12  # all but perhaps the settling time
        np.testing.assert_array_equal(
            list(alone.values()), table.loc[run_id, list(alone)].to_numpy(dtype=float)
        )


def test_refuses_to_mix_campaigns_in_one_folder(small, tmp_path):
    out = tmp_path / "out"
    campaign.run_campaign(small, out, progress=False)
    with pytest.raises(campaign.CampaignError, match=r"already holds a campaign.*--resume"):
        campaign.run_campaign(small, out, progress=False)
    changed = write(tmp_path, CAMPAIGN.replace("seed = 11", "seed = 12"), "changed.toml")
    with pytest.raises(campaign.CampaignError, match="the campaign file changed"):
        campaign.run_campaign(changed, out, resume=True, progress=False)
    with pytest.raises(campaign.CampaignError, match="nothing to resume"):
        campaign.run_campaign(small, tmp_path / "empty", resume=True, progress=False)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(campaign.CampaignError, match="not an empty folder"):
        campaign.run_campaign(small, tmp_path / "busy", progress=False)


def test_a_campaign_killed_with_sigkill_resumes_to_the_same_numbers(tmp_path):
    # Long enough that the kill lands mid-way: 8 chunks of 4 runs of 20 s at 2 ms.
    text = CAMPAIGN.replace("duration = 12.0\ndt = 0.005", "duration = 20.0\ndt = 0.002").replace(
        "repetitions = 3", "repetitions = 4"
    )
    path = write(tmp_path, text)
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "offshore_crane.cli",
        "campaign",
        str(path),
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-plots",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "chunks").glob("chunk-*.parquet"))) < 2:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stored = len(list((out / "chunks").glob("chunk-*.parquet")))
    assert 2 <= stored < 8, f"the kill should land mid-way; {stored} of 8 chunks were stored"
    resumed = campaign.run_campaign(path, out, resume=True, progress=False)
    assert resumed.resumed == 4 * stored and resumed.computed == 32 - 4 * stored
    whole = campaign.run_campaign(path, tmp_path / "whole", progress=False).results()
    table = resumed.results()
    assert list(table["run_id"]) == list(range(32))  # every run once
    pd.testing.assert_frame_equal(table, whole)
    assert not list((out / "chunks").glob(".*"))  # no temporary file left


def test_limits_and_the_scatter_change_the_report_not_the_runs(small, tmp_path):
    out = tmp_path / "out"
    campaign.run_campaign(small, out, progress=False)
    looser = write(
        tmp_path, CAMPAIGN.replace("rmse_after_arrival_x = 0.1", "rmse_after_arrival_x = 0.5"), "looser.toml"
    )
    again = campaign.run_campaign(looser, out, resume=True, progress=False)
    assert again.computed == 0 and again.resumed == 24


def test_a_damaged_chunk_and_a_busy_folder_are_named(small, tmp_path):
    out = tmp_path / "out"
    campaign.run_campaign(small, out, progress=False)
    c = campaign.load_campaign(small)
    from offshore_crane.campaign.store import Store

    first = Store.open(out, c, 4, resume=True)
    first.lock()
    with pytest.raises(campaign.CampaignError, match="is in use by another campaign process"):
        campaign.run_campaign(small, out, resume=True, progress=False)
    first._lock.close()
    chunk = out / "chunks" / "chunk-000003.parquet"
    chunk.write_bytes(chunk.read_bytes()[:100])
    with pytest.raises(
        campaign.CampaignError,
        match=r"(?s)chunk-000003.parquet: is damaged .*--resume moves these to set-aside/",
    ):
        campaign.read_results(out)
    again = campaign.run_campaign(small, out, resume=True, progress=False)
    assert (
        again.computed == 4
        and len(again.set_aside) == 1
        and again.set_aside[0].startswith("chunk-000003.parquet: is damaged")
    )
    assert [p.name.split(".parquet")[0] for p in (out / "set-aside").iterdir()] == ["chunk-000003"]


def test_an_unpaired_campaign_is_not_compared_as_paired(tmp_path):
    path = write(tmp_path, CAMPAIGN.replace("seed = 11", "seed = 11\npaired = false"))
    table = campaign.run_campaign(path, tmp_path / "out", progress=False).results()
    with pytest.raises(campaign.CampaignError, match="did not meet the same seas"):
        st.compare(table, "TP-SMC", "TP-PD")
    with pytest.raises(campaign.CampaignError, match="label 'TPPD' is not in the table"):
        st.compare(table, "TP-SMC", "TPPD")


def test_a_diverging_run_is_a_row_with_its_status(tmp_path):
    # kp = 1e9 N/m at dt = 10 ms: RK4 is unstable (kp dt^2 / m >> 1) and the state blows up.
    text = BASE.replace("dt = 0.005", "dt = 0.01").replace(
        'controller = { kind = "tp-pd" }', 'controller = { kind = "tp-pd", kp = [1e9, 1e9, 1e9] }'
    )
    done = campaign.run_campaign(
        write(tmp_path, text + "[campaign]\nrepetitions = 2\n"), tmp_path / "out", progress=False
    )
    table = done.results()
    pd_runs = table[table["label"] == "TP-PD"]
    assert (pd_runs["status"] == "diverged").all() and done.statuses == {"diverged": 2}
    assert (pd_runs["final_time"] < 12.0).all() and pd_runs["stop_reason"].str.len().min() > 10
    assert (table[table["label"] == "TP-SMC"]["status"] == "completed").all()


def test_dask_gives_the_local_numbers_and_survives_a_lost_worker(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    local = campaign.run_campaign(small, tmp_path / "local", progress=False).results()
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = campaign.run_campaign(small, tmp_path / "dask", client=client, progress=False).results()
        pd.testing.assert_frame_equal(on_dask, local)
        # Kill a worker's process once the first chunk is stored: its chunks run again elsewhere.
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_one(k):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(k)

        slow = write(
            tmp_path,
            CAMPAIGN.replace("duration = 12.0\ndt = 0.005", "duration = 20.0\ndt = 0.002"),
            "slow.toml",
        )
        lost = campaign.run_campaign(
            slow, tmp_path / "lost", client=client, progress=False, on_chunk=kill_one
        ).results()
    assert killed
    assert list(lost["run_id"]) == list(range(24))
    pd.testing.assert_frame_equal(
        lost, campaign.run_campaign(slow, tmp_path / "lost-local", progress=False).results()
    )


def test_cli_options_that_do_not_go_together_are_named(small, tmp_path, capsys):
    assert main(["campaign", str(small), "--out", str(tmp_path / "o"), "--plot"]) == 1
    assert "--plot draws one run: it needs --run ID" in capsys.readouterr().err
    assert main(["campaign", str(small), "--out", str(tmp_path / "o"), "--run", "1", "--resume"]) == 1
    assert "does not take --resume, --scheduler or --scheduler-file" in capsys.readouterr().err
    assert main(["campaign", str(small), "--scheduler", "bogus"]) == 1
    assert "cannot connect to a Dask scheduler there" in capsys.readouterr().err
    (tmp_path / "afile").write_text("x")
    assert main(["campaign", str(small), "--out", str(tmp_path / "afile" / "sub")]) == 1
    assert "Traceback" not in capsys.readouterr().err


def test_a_shipped_campaign_name_is_not_shadowed_by_its_output_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lift_limits").mkdir()
    assert main(["campaign", "lift_limits", "--out", "lift_limits", "--run", "0"]) == 0
    assert "lift_limits.toml" in capsys.readouterr().out


def test_the_cli_runs_reports_and_reruns_one_run(small, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["campaign", str(small), "--out", str(out), "--workers", "2"]) == 0
    text = capsys.readouterr().out
    assert (
        "median [5 %, 95 %]" in text
        and "TP-SMC against TP-PD on the same seas" in text
        and "limiting Hs" in text
    )
    for name in (
        "summary.csv",
        "exceedance.csv",
        "comparison.csv",
        "limits.csv",
        "limit_diagram_TP-SMC.png",
        "paired_TP-SMC_vs_TP-PD.png",
    ):
        assert (out / name).is_file(), name
    assert main(["campaign", str(small), "--out", str(out), "--run", "5", "--plot"]) == 0
    text = capsys.readouterr().out
    assert "has the same metrics for this run" in text and (out / "run_5.png").is_file()
    # The run's data beside its figure, every column with its unit, the run's own trajectory.
    data = pd.read_csv(out / "run_5.csv")
    assert list(data.columns[:2]) == ["t [s]", "x [m]"] and "z [m]" in data.columns
    assert data["t [s]"].iloc[-1] == pytest.approx(12.0)
    # The store still opens (the rerun's files are allowed in its folder).
    assert main(["campaign", str(small), "--out", str(out), "--resume", "--no-plots"]) == 0
    text = capsys.readouterr().out
    # No earlier report outlives this one: --no-plots draws no figure and leaves none behind.
    assert "limit_diagram_TP-SMC.png" in text and "the figures (PNG)" not in text
    assert sorted(p.name for p in out.glob("*.png")) == ["run_5.png"]  # the rerun's own figure stays
    no_limits = write(tmp_path, CAMPAIGN.replace("limits = {", "# limits = {"), "no_limits.toml")
    assert main(["campaign", str(no_limits), "--out", str(out), "--resume", "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "removed an earlier report's exceedance.csv, limits.csv" in text
    assert not (out / "exceedance.csv").exists() and (out / "summary.csv").is_file()
    assert main(["campaign", str(small), "--out", str(out), "--run", "24"]) == 1
    assert "run id 24 is not allowed: the campaign has runs 0 to 23" in capsys.readouterr().err


# --- statistics on known data ------------------------------------------------------------------


def test_wilson_interval_matches_the_closed_form_and_known_values():
    # Wilson (1927) at 95 %: 0 of 10 gives [0, 0.2775]; 5 of 10 gives [0.2366, 0.7634].
    lo, hi = st.wilson_interval([0, 5], [10, 10])
    assert np.allclose(lo, [0.0, 0.2366], atol=1e-4) and np.allclose(hi, [0.2775, 0.7634], atol=1e-4)
    # Coverage near the nominal 95 % (Brown, Cai and DasGupta 2001: Wilson's dips to about 0.92
    # near p = 0 at n = 50, where the normal-approximation interval falls far lower).
    rng = np.random.default_rng(1)
    for p, least in ((0.02, 0.9), (0.2, 0.93), (0.5, 0.93)):
        k = rng.binomial(50, p, size=4000)
        lo, hi = st.wilson_interval(k, 50)
        assert np.mean((lo <= p) & (p <= hi)) > least


def test_median_interval_is_the_binomial_order_statistic_interval():
    x = np.arange(10.0)[::-1]
    assert st.median_interval(x) == (1.0, 8.0)  # n = 10: [x_(2), x_(9)], coverage 97.9 %
    assert all(math.isnan(v) for v in st.median_interval(np.arange(5.0)))
    rng = np.random.default_rng(3)
    hits = [lo <= 0 <= hi for lo, hi in (st.median_interval(rng.standard_normal(25)) for _ in range(3000))]
    assert np.mean(hits) >= 0.94  # nominal >= 95 %; 3000 draws give +-0.8 %


def known_table(rng, n=40):
    # Two controllers on n seas: B's metric is A's plus 1 plus noise, so A wins nearly always.
    a = rng.normal(2.0, 0.5, n)
    b = a + 1.0 + rng.normal(0, 0.3, n)
    rows = []
    for label, values in (("A", a), ("B", b)):
        for i, v in enumerate(values):
            rows.append(
                {
                    "label": label,
                    "cell": i // 4,
                    "repetition": i % 4,
                    "status": "completed",
                    **{m: v for m in campaign.METRICS},
                }
            )
    return pd.DataFrame(rows), a, b


def test_summary_agrees_with_numpy():
    table, a, _ = known_table(np.random.default_rng(4))
    s = st.summary(table, ["label"], ["rmse_x"])
    ra = s[s["label"] == "A"].iloc[0]
    assert ra["n"] == 40 and ra["mean"] == pytest.approx(a.mean(), rel=1e-14)
    assert ra["std"] == pytest.approx(a.std(ddof=1), rel=1e-14)
    assert (ra["q05"], ra["median"], ra["q95"]) == tuple(np.quantile(a, [0.05, 0.5, 0.95]))
    # The median's interval over A's 40 runs: the 14th and 27th of them sorted (the binomial
    # order statistics' j = 14 at 95 %, as the interval's own test derives).
    x = np.sort(a)
    assert (ra["median_low"], ra["median_high"]) == (x[13], x[26])


def test_exceedance_counts_failures_and_not_completed_runs():
    table, a, _ = known_table(np.random.default_rng(5))
    table.loc[0, "status"] = "diverged"
    e = st.exceedance(table, {"rmse_x": 2.0}, ["label"])
    ra = e[e["label"] == "A"].iloc[0]
    k = int(np.sum(a > 2.0)) + (0 if a[0] > 2.0 else 1)
    assert ra["p_any"] == k / 40 and ra["p_rmse_x"] == k / 40
    lo, hi = st.wilson_interval(k, 40)
    assert (ra["p_any_low"], ra["p_any_high"]) == (lo, hi)


def test_paired_comparison_finds_the_known_winner():
    table, a, b = known_table(np.random.default_rng(6))
    c = st.compare(table, "A", "B", ["rmse_x"]).iloc[0]
    d = b - a
    assert (
        c["pairs"] == 40 and c["first_wins"] == np.mean(d > 0) >= 0.95 and c["second_wins"] == np.mean(d < 0)
    )
    assert c["difference_median"] == np.median(d)
    assert c["difference_low"] < 1.0 < c["difference_high"]  # the true median difference is 1
    assert c["wilcoxon_p"] == stats.wilcoxon(d).pvalue < 1e-6
    assert c["improvement_median"] == pytest.approx(np.median(d / b), rel=1e-14)


# --- limit diagrams and workability on constructed cases ---------------------------------------


def diagram_table():
    # P(exceed) = 0 below Hs 2 for Tp 6, below Hs 3 for Tp 8; 10 runs per cell.
    rows = []
    for hs in (1.0, 2.0, 3.0, 4.0):
        for tp in (6.0, 8.0):
            limit = 2.0 if tp == 6.0 else 3.0
            for r in range(10):
                bad = hs > limit and r < 5  # half the runs exceed above the limit
                rows.append(
                    {
                        "label": "A",
                        "ship.hs": hs,
                        "ship.tp": tp,
                        "status": "completed",
                        "residual_longitudinal_sway": 0.05 if bad else 0.01,
                    }
                )
    return pd.DataFrame(rows)


def test_limit_diagram_of_a_constructed_case():
    (d,) = lim.limit_diagram(diagram_table(), {"residual_longitudinal_sway": 0.02}, acceptable=0.1)
    assert list(d.hs) == [1, 2, 3, 4] and list(d.tp) == [6, 8]
    assert np.array_equal(d.probability, [[0, 0], [0, 0], [0.5, 0], [0.5, 0.5]]) and (d.runs == 10).all()
    assert list(d.limit) == [2.0, 3.0]
    # Ten runs without an exceedance show P <= 0.28 with 95 % confidence (Wilson: z^2 / (n + z^2)),
    # not P <= 0.1: no Hs is confidently acceptable. 35 runs would be (3.84 / 38.84 = 0.099).
    z2 = stats.norm.ppf(0.975) ** 2
    assert d.probability_high[0, 0] == pytest.approx(z2 / (10 + z2), rel=1e-12)
    assert np.isnan(d.confident_limit).all()
    (loose,) = lim.limit_diagram(diagram_table(), {"residual_longitudinal_sway": 0.02}, acceptable=0.3)
    assert list(loose.confident_limit) == [2.0, 3.0]
    # A limit is the largest Hs up to which *every* cell is acceptable, not the largest acceptable.
    assert list(lim.limiting_hs([1, 2, 3], [[0.0], [0.5], [0.0]], 0.1)) == [1.0]
    assert math.isnan(lim.limiting_hs([1, 2], [[0.5], [0.0]], 0.1)[0])


def test_workability_of_a_constructed_scatter(tmp_path):
    (d,) = lim.limit_diagram(diagram_table(), {"residual_longitudinal_sway": 0.02}, acceptable=0.1)
    path = tmp_path / "scatter.csv"
    path.write_text(
        "# hours\nhs/tp, 6, 7, 8, 10\n1.0, 10, 10, 10, 5\n2.5, 20, 20, 20, 5\n3.5, 10, 10, 10, 0\n"
    )
    s = lim.read_scatter(path)
    # At Tp 6 the limit is 2 (Hs 1 allowed), at 8 it is 3 (Hs 1, 2.5), at 7 it is 2.5 by linear
    # interpolation (Hs 1, 2.5); Tp 10 lies outside the diagram and is not workable.
    assert lim.workability(d, s) == pytest.approx((10 + 30 + 30) / 130, rel=1e-14)
    assert lim.workability(d, s, confident=True) == 0.0  # no limit is shown with 10 runs a cell


@pytest.mark.parametrize(
    "content, pattern",
    [
        ("hs/tp, 6, 8\n1.0, 1\n", "row 2 has 2 values"),
        ("hs/tp, 6, x\n1.0, 1, 2\n", "column 3 \\(Tp\\) = ' x'"),
        ("hs/tp, 8, 6\n1.0, 1, 2\n", "increasing"),
        ("hs/tp, 6, 8\n1.0, -1, 2\n", "occurrences must be >= 0"),
        ("hs/tp\n", "a scatter needs"),
    ],
)
def test_bad_scatter_files_are_named(tmp_path, content, pattern):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(campaign.CampaignError, match=pattern):
        lim.read_scatter(path)


def test_the_shipped_example_scatter_reads():
    s = lim.read_scatter(lim.EXAMPLE_SCATTER)
    assert s.occurrence.sum() > 0 and s.hs.size >= 5 and s.tp.size >= 5


# --- the command line and the shipped campaigns -------------------------------------------------


def test_a_chunk_the_stop_cut_short_is_not_stored(tmp_path):
    """Local threads, a chunk each: an error on the main thread (here the callback after the
    first stored chunk) stops the chunk still running, whose rows are not stored, and raises
    (the pool's threads joined, not left to finish their chunks); a resume then completes the
    campaign."""
    if (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1) < 2:
        pytest.skip("the chunks run a thread each only with two cores")
    text = CAMPAIGN.replace("duration = 12.0\ndt = 0.005", "duration = 20.0\ndt = 0.001").replace(
        "repetitions = 3", "repetitions = 6"
    )
    path = write(tmp_path, text)
    out = tmp_path / "out"

    def fail(k):
        raise RuntimeError(f"after chunk {k}")

    with pytest.raises(RuntimeError, match="after chunk"):
        campaign.run_campaign(path, out, workers=2, progress=False, on_chunk=fail)
    rows = campaign.read_results(out)
    # One chunk stored (4 runs: chunk_size); the other thread's was running, and was stopped.
    assert len(rows) == 4 and "stopped" not in set(rows["status"]), rows["status"]
    done = campaign.run_campaign(path, out, resume=True, progress=False)
    assert done.resumed == 4 and len(done.results()) == 48


@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_keeps_the_stored_chunks_and_says_how_to_resume(tmp_path, workers):
    # One worker: the chunks one after the other on the main thread; two: a chunk a thread,
    # stopped through a StopRequest when the main thread gets the signal.
    text = CAMPAIGN.replace("duration = 12.0\ndt = 0.005", "duration = 20.0\ndt = 0.001").replace(
        "repetitions = 3", "repetitions = 6"
    )
    path = write(tmp_path, text)
    out = tmp_path / "out"
    code = (
        "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "from offshore_crane.cli import main\n"
        f"raise SystemExit(main(['campaign', {str(path)!r}, '--out', {str(out)!r}, '--workers', {workers!r}]))"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / "chunks").glob("chunk-*.parquet")):
        time.sleep(0.01)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    rows = campaign.read_results(out)
    stored = len(rows)
    assert 0 < stored < 48 and "Traceback" not in err
    assert "stopped" not in set(rows["status"])  # a chunk the signal cut short is not kept
    assert f"interrupted: {stored} of 48 runs are stored in {out}/; add --resume to run the rest" in err
    done = campaign.run_campaign(path, out, resume=True, progress=False)
    assert done.resumed == stored and len(done.results()) == 48


def test_the_cli_sends_chunks_to_a_dask_scheduler(small, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        assert (
            main(
                [
                    "campaign",
                    str(small),
                    "--out",
                    str(tmp_path / "d"),
                    "--scheduler",
                    cluster.scheduler_address,
                    "--no-plots",
                ]
            )
            == 0
        )
        out = capsys.readouterr().out
        assert "computed 24 runs" in out and f"on the Dask cluster at {cluster.scheduler_address}" in out
        # The same cluster through its scheduler file (what `dask scheduler --scheduler-file`
        # writes: the scheduler's identity, whose "address" the client reads).
        scheduler_file = tmp_path / "scheduler.json"
        scheduler_file.write_text(json.dumps({"address": cluster.scheduler_address}))
        argv = ["campaign", str(small), "--out", str(tmp_path / "f"), "--no-plots"]
        assert main([*argv, "--scheduler-file", str(scheduler_file)]) == 0
        assert "computed 24 runs" in capsys.readouterr().out
    assert main([*argv, "--scheduler-file", str(tmp_path / "nowhere.json")]) == 1
    assert "--scheduler-file" in capsys.readouterr().err
    for text, why in (("{}", "no 'address' in it"), ("garbage", "not JSON")):
        (tmp_path / "bad.json").write_text(text)
        assert main([*argv, "--scheduler-file", str(tmp_path / "bad.json")]) == 1
        assert f"not a scheduler's file ({why}" in capsys.readouterr().err
    local = campaign.run_campaign(small, tmp_path / "l", progress=False).results()
    pd.testing.assert_frame_equal(campaign.read_results(tmp_path / "d"), local)
    pd.testing.assert_frame_equal(campaign.read_results(tmp_path / "f"), local)


def test_the_progress_bar_is_quiet_off_a_terminal(small, tmp_path, capfd):
    campaign.run_campaign(small, tmp_path / "out")  # progress=None: a bar only on a terminal
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""


def test_a_base_scenario_in_its_own_file_is_part_of_the_campaign(tmp_path):
    base = write(tmp_path, BASE, "base.toml")
    path = write(tmp_path, '[campaign]\nscenario = "base.toml"\nrepetitions = 2\n')
    out = tmp_path / "out"
    done = campaign.run_campaign(path, out, progress=False)
    assert len(done.results()) == 4
    base.write_text(BASE.replace("hs = 1.0", "hs = 1.5"))
    with pytest.raises(campaign.CampaignError, match="the campaign file changed"):
        campaign.run_campaign(path, out, resume=True, progress=False)
    with pytest.raises(campaign.CampaignError, match="give the base scenario in one place"):
        campaign.load_campaign(write(tmp_path, BASE + '[campaign]\nscenario = "base.toml"\n', "both.toml"))
    with pytest.raises(
        campaign.CampaignError,
        match=re.escape("campaign.scenario = 'nothing.toml': the scenario file does not exist"),
    ):
        campaign.load_campaign(write(tmp_path, '[campaign]\nscenario = "nothing.toml"\n', "missing.toml"))


@pytest.mark.parametrize(
    "name", ["table3_sea_state_3.toml", "lift_limits.toml", "tuned_tp_smc_sea_state_4.toml"]
)
def test_the_shipped_campaigns_load_and_a_run_of_each_reruns(name):
    from offshore_crane.campaign.design import SHIPPED_DIR

    c = campaign.load_campaign(SHIPPED_DIR / name)
    assert c.runs >= 100
    s = c.scenario(c.runs - 1, record_every=0).replace(duration=1.0)
    assert oc.simulate(s).complete


def test_reproduce_seeds_prints_where_the_papers_values_fall(tmp_path, capsys):
    from offshore_crane.campaign.report import paper_percentiles

    table = pd.DataFrame({"label": ["A"] * 4, "status": ["completed"] * 4, "rmse_x": [1.0, 2.0, 3.0, 4.0]})
    frame = paper_percentiles(table, {"A": {"rmse_x": 2.5}}, ["label"])
    r = frame.iloc[0]
    assert (r["paper_percentile"], r["median"], r["q05"]) == (50.0, 2.5, np.quantile([1, 2, 3, 4], 0.05))


def test_the_campaign_table_in_the_docs_loads(tmp_path):
    import re

    docs = (Path(__file__).resolve().parents[1] / "docs" / "campaigns.md").read_text()
    block = re.findall(r"```toml\n(.*?)```", docs, re.S)[0]
    c = campaign.load_campaign(write(tmp_path, BASE + block))
    assert [a.key for a in c.grid] == ["ship.hs", "ship.tp", "ship.heading_deg"] and c.samples == 16
    assert c.runs == 4 * 3 * 3 * 16 * 20 * 2


def test_statistics_name_a_column_the_table_lacks(small, tmp_path):
    table = campaign.run_campaign(small, tmp_path / "out", progress=False).results()
    with pytest.raises(
        oc.InvalidInputError, match=r"by = \['label', 'nowhere'\]: the table has no column 'nowhere'"
    ):
        campaign.statistics.summary(table, ["label", "nowhere"])
    with pytest.raises(
        oc.InvalidInputError, match=r"limits = \['rmse_after_arival_x'\]: the table has no column"
    ):
        campaign.statistics.exceedance(table, {"rmse_after_arival_x": 0.1}, ["label"])
    with pytest.raises(oc.InvalidInputError, match=r"by = \['nowhere'\]: the table has no column"):
        campaign.statistics.compare(table, "TP-SMC", "TP-PD", by=["nowhere"])


def test_a_chunk_size_that_is_not_a_count_is_refused(small, tmp_path):
    for bad in (-1, 0, 1.5, True):
        with pytest.raises(
            campaign.CampaignError, match=f"chunk_size = {bad!r} is not allowed: must be an integer"
        ):
            campaign.run_campaign(small, tmp_path / "out", chunk_size=bad, progress=False)
    campaign.run_campaign(small, tmp_path / "out", chunk_size=4, progress=False)
    with pytest.raises(campaign.CampaignError, match=r"add --resume \(resume=True in Python\)"):
        campaign.run_campaign(small, tmp_path / "out", chunk_size=4, progress=False)


def test_a_gain_axis_is_compared_cell_by_cell_and_never_pooled(tmp_path, capsys):
    # TP-PD has no k1: its runs repeat unchanged in both cells, on the same two seas. Pooled, the
    # four pairs would be two seas counted twice, and two gain sets of TP-SMC mixed.
    path = write(
        tmp_path,
        BASE
        + """
[campaign]
seed = 3
repetitions = 2
[campaign.grid]
"controller.k1" = [12.0, 24.0]
""",
    )
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--out", str(out), "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "controller.k1 = 12.0" in text and "controller.k1 = 24.0" in text
    assert "[no 95 % interval below 6 pairs]" in text
    table = campaign.read_results(out)
    with pytest.raises(
        oc.InvalidInputError, match=r"2 seas recur among the 4 pairs .* by=\['controller.k1'\]"
    ):
        st.compare(table, "TP-SMC", "TP-PD")
    c = st.compare(table, "TP-SMC", "TP-PD", ["rmse_x"], by=["controller.k1"])
    assert list(c["controller.k1"]) == [12.0, 24.0] and list(c["pairs"]) == [2, 2]
    # Each cell's differences are its own runs' (TP-PD's are the same in both).
    for k1, row in zip((12.0, 24.0), c.itertuples(), strict=True):
        cell = table[table["controller.k1"] == k1].set_index(["repetition", "label"])["rmse_x"].unstack()
        assert row.difference_median == np.median(cell["TP-PD"] - cell["TP-SMC"])
    assert pd.read_csv(out / "comparison.csv")["controller.k1"].nunique() == 2


def test_seas_a_controller_did_not_finish_are_counted_not_dropped_silently():
    table, a, b = known_table(np.random.default_rng(7))
    second = table.index[table["label"] == "B"]
    table.loc[second[:5], "status"] = "diverged"
    c = st.compare(table, "A", "B", ["rmse_x"]).iloc[0]
    assert (c["seas"], c["pairs"], c["first_unfinished"], c["second_unfinished"]) == (40, 35, 0, 5)
    assert c["difference_median"] == np.median((b - a)[5:])


def test_a_campaign_whose_runs_end_before_the_arrival_is_warned_of(tmp_path):
    short = BASE.replace("duration = 12.0", "duration = 5.0", 1) + "[campaign]\n"
    with pytest.warns(UserWarning, match=r"the runs end at 5 s, before the planned arrival at 9\.18 s"):
        campaign.load_campaign(write(tmp_path, short))
