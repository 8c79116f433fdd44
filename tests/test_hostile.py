"""Hostile values and faults get a named error or a row with its status, never a traceback, a
hang or a silent infinity (issue 21): one regression test per class that an attack found, and
the generators that found them kept as bounded property tests."""

import math
import re
import socket
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import offshore_crane as oc
from offshore_crane import campaign, cli, tuning
from offshore_crane.config import load_scenario
from offshore_crane.envs import ShipCraneEnv
from offshore_crane.envs.episodes import EpisodeRanges
from offshore_crane.envs.vector import ShipCraneVectorEnv
from offshore_crane.hardware import Hardware

# The stores under test run short campaigns (seconds), which end before the planned arrival:
# the bits and the files matter here, not the metrics after it.
pytestmark = pytest.mark.filterwarnings("ignore:.*before the planned arrival:UserWarning")

BASE = """
title = "hostile"
duration = 4.0
dt = 0.01
[move]
start = [0.0, 0.0, 10.0]
target = [2.0, 3.0, 9.0]
duration = 3.0
[[run]]
label = "TP-SMC"
controller = { kind = "tp-smc" }
"""


def write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# --- counts and sizes ----------------------------------------------------------------------


@pytest.mark.parametrize("steps", [2**63, 2**70, -1, 0])
def test_a_simulator_of_absurd_length_is_named(steps):
    with pytest.raises(
        oc.InvalidInputError, match=f"steps = {steps} is not allowed: must be an integer from 1 to 2"
    ):
        oc.Simulator(oc.CraneParams(), 0.01, steps)


def test_a_delay_that_overflows_the_samples_is_named():
    with pytest.raises(oc.InvalidInputError, match=r"hardware.measurement_delay = 1e\+308 s is not allowed"):
        Hardware(measurement_delay=1e308).spec(0.01)


def test_a_vector_environment_too_large_is_named():
    with pytest.raises(
        oc.InvalidInputError,
        match=r"num_envs = 4611686018427387904 is not allowed: must be an integer from 1 to 1048576",
    ):
        ShipCraneVectorEnv(num_envs=2**62)


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["robustness", "--seeds", "1000000000"],
            "argument --seeds: '1000000000' is not allowed: must be an integer from 1 to 100000",
        ),
        (["reproduce", "--seeds", "0"], "argument --seeds: '0' is not allowed"),
        (
            ["campaign", "lift_limits", "--workers", "100000"],
            "argument --threads/--workers: '100000' is not allowed: must be an integer from 1 to 4096",
        ),
    ],
)
def test_every_count_a_command_takes_is_bounded(capsys, argv, message):
    with pytest.raises(SystemExit):
        cli.main(argv)
    assert message in capsys.readouterr().err


# --- files that fight back -------------------------------------------------------------------


def test_a_deeply_nested_toml_is_named(tmp_path):
    path = write(tmp_path, "a = " + "[" * 100_000 + "]" * 100_000 + "\n" + BASE)
    with pytest.raises(oc.InvalidInputError, match="nested too deeply"):
        load_scenario(path)
    with pytest.raises(oc.InvalidInputError, match="nested too deeply"):
        campaign.load_campaign(path)


def test_a_deeply_nested_manifest_is_named(tmp_path):
    path = write(tmp_path, BASE + "[campaign]\n")
    out = tmp_path / "out"
    campaign.run_campaign(path, out, progress=False)
    (out / "manifest.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(campaign.CampaignError, match="RecursionError"):
        campaign.run_campaign(path, out, resume=True, progress=False)
    with pytest.raises(campaign.CampaignError, match="RecursionError"):
        campaign.read_results(out)


def test_symbolic_link_loops_are_named(tmp_path):
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop)
    with pytest.raises(oc.InvalidInputError, match="a symbolic link that leads nowhere"):
        load_scenario(loop)
    text = BASE + '[ship]\nkind = "measured"\nfile = "loop.toml"\n[campaign]\n'
    with pytest.raises(oc.InvalidInputError, match=r"ship.file = .*loop.toml'"):
        campaign.load_campaign(write(tmp_path, text))
    scatter = tmp_path / "scatter.csv"
    scatter.symlink_to(scatter)
    text = (
        BASE
        + '[campaign]\nscatter = "scatter.csv"\nlimits = { rmse_x = 1.0 }\n[campaign.grid]\n"ship.hs" = [1.0]\n"ship.tp" = [8.0]\n'
    )
    with pytest.raises(oc.InvalidInputError, match=re.escape("scatter.csv")):
        campaign.load_campaign(
            write(
                tmp_path,
                text.replace("[[run]]", '[ship]\nkind = "jonswap"\nhs = 1.0\ntp = 8.0\n\n[[run]]'),
                "s.toml",
            )
        )


def test_an_axis_through_a_value_is_named(tmp_path):
    text = BASE + '[campaign]\n[campaign.grid]\n"move.duration.x" = [1.0, 2.0]\n'
    with pytest.raises(
        oc.InvalidInputError, match=r"'move.duration.x': duration is a value \(3.0\), not a table"
    ):
        campaign.load_campaign(write(tmp_path, text))


def test_a_scatter_whose_occurrences_overflow_is_named(tmp_path):
    from offshore_crane.campaign.limits import read_scatter

    path = tmp_path / "scatter.csv"
    path.write_text("hs,6.0,9.0\n1.0,1e308,1e308\n2.0,1e308,1e308\n")
    with pytest.raises(
        oc.InvalidInputError, match="the occurrences add up to inf: their total must be finite"
    ):
        read_scatter(path)


# --- values that pass their own checks but cannot run ----------------------------------------


def test_a_campaign_value_that_cannot_start_is_a_row_not_an_abort(tmp_path):
    text = BASE + '[campaign]\n[campaign.grid]\n"plant.payload_mass" = [20000.0, 1e300]\n'
    path = write(tmp_path, text)
    done = campaign.run_campaign(path, tmp_path / "out", progress=False)
    rows = done.results()
    assert list(rows["status"]) == ["completed", "invalid"]
    assert (
        rows["stop_reason"][1].startswith("cannot start: ")
        and "not positive definite" in rows["stop_reason"][1]
    )
    again = campaign.run_campaign(path, tmp_path / "out", resume=True, progress=False)
    assert (again.computed, again.resumed) == (0, 2)


def test_ranges_whose_first_step_is_not_finite_are_refused():
    # Ranges that slipped past their bounds (set after validation here) are caught again when
    # the environment checks its lowest and highest episodes.
    from offshore_crane.envs.episodes import ActionSettings, RewardWeights, check_ranges, default_scenario

    ranges = EpisodeRanges()
    object.__setattr__(ranges, "start_rope", (1e200, 1e200))
    with pytest.raises(
        oc.InvalidInputError, match=r"ranges.start_rope = \(1e\+200, 1e\+200\) is not allowed"
    ):
        check_ranges(default_scenario(), ranges, ActionSettings(), RewardWeights(), 1.0)


@pytest.mark.parametrize(
    "ranges, corner",
    [
        (dict(start_rope=(1e200, 1e200)), r"ranges.start_rope = \(1e\+200, 1e\+200\) is not allowed"),
        (dict(target_rope=(1e200, 1e200)), r"ranges.target_rope = \(1e\+200, 1e\+200\) is not allowed"),
        (
            dict(payload_mass=(1e300, 1e300)),
            r"ranges.payload_mass = \(1e\+300, 1e\+300\) is not allowed: .*high <= 1e\+06",
        ),
    ],
)
def test_an_environment_with_absurd_ranges_is_refused_when_made(ranges, corner):
    with pytest.raises(oc.InvalidInputError, match=corner):
        ShipCraneEnv(ranges=EpisodeRanges(**ranges))
    with pytest.raises(oc.InvalidInputError, match=corner):
        ShipCraneVectorEnv(num_envs=2, ranges=EpisodeRanges(**ranges))


# --- tuning ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def still_water():
    return oc.Scenario(
        controller=oc.TPSMC(),
        move=oc.Move(start=(0, 0, 10), target=(2, 3, 9), duration=3),
        duration=2,
        dt=0.01,
    )


def test_tune_bounds_with_invalid_gains_name_the_gain(still_water):
    with pytest.raises(
        oc.InvalidInputError,
        match=r"gains\['boundary_layer'\] = \(-1.0, 1.0\) is not allowed: boundary_layer = -1.0",
    ):
        tuning.tune(
            oc.TPSMC(),
            [still_water],
            gains={"boundary_layer": (-1.0, 1.0)},
            maxiter=1,
            popsize=2,
            progress=False,
        )


def test_tiny_force_limits_are_named(still_water):
    with pytest.raises(oc.InvalidInputError, match=r"each a finite force >= 1 N or 'initial'"):
        tuning.tune(
            oc.TPSMC(), [still_water], force_limits=[1e-300, 1e4, 1e5], maxiter=1, popsize=2, progress=False
        )


def test_enormous_bounds_give_a_gain_inside_them_and_never_worse(still_water):
    r = tuning.tune(
        oc.TPSMC(), [still_water], gains={"k1": (1e-300, 1e300)}, maxiter=2, popsize=3, progress=False
    )
    assert 1e-300 <= r.gains["k1"] <= 1e300
    assert r.train_tuned <= r.train_initial


def test_an_overflowing_objective_is_never_preferred(still_water):
    done = oc.simulate(still_water.replace(record_every=0))
    finite = tuning.objective_of([done], {"rmse_x": 1.0})
    overflowing = tuning.objective_of([done], {"max_fl": 1e308})  # 2e5 N times 1e308: inf
    assert finite < tuning.PENALTY and overflowing == tuning.PENALTY
    # Weights on forces (N) give sums far past 1000: the penalty grows with them, so that a
    # failed or overflowing run still ranks below the runs that work.
    forces = {"max_fl": 1.0}
    penalty = tuning.failure_penalty([done], forces)
    assert penalty == tuning.PENALTY * done.metrics().max_fl
    works = tuning.objective_of([done], forces, penalty=penalty)
    assert works == done.metrics().max_fl < tuning.objective_of([done], {"max_fl": 1e308}, penalty=penalty)


# --- a scheduler that never answers ----------------------------------------------------------


def test_a_scheduler_address_that_never_answers_fails_in_time(tmp_path, capsys, monkeypatch):
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    accepted = []

    def accept():
        for _ in range(4):
            try:
                accepted.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    monkeypatch.setattr(cli.campaign, "SCHEDULER_TIMEOUT", 1.0)
    started = time.perf_counter()
    try:
        code = cli.main(
            [
                "campaign",
                str(write(tmp_path, BASE + "[campaign]\n")),
                "--out",
                str(tmp_path / "out"),
                "--scheduler",
                f"tcp://127.0.0.1:{server.getsockname()[1]}",
            ]
        )
    finally:
        server.close()
        for c in accepted:
            c.close()
    assert code == 1 and time.perf_counter() - started < 20  # 1 s and the 5 s grace, with room
    assert "cannot connect to a Dask scheduler there" in capsys.readouterr().err


# --- a full disk while a chunk is stored -----------------------------------------------------


def test_a_full_disk_while_storing_a_chunk_names_the_file(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    path = write(
        tmp_path,
        BASE + '[campaign]\nchunk_size = 1\n[campaign.grid]\n"plant.payload_mass" = [15000.0, 20000.0]\n',
    )

    def full(table, where, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full)
    with pytest.raises(
        campaign.CampaignError,
        # Either chunk: on local threads a chunk each, the first to end is the first stored.
        match=r"chunk-00000[01].parquet: cannot be written \(No space left on device\); 0 of 2",
    ):
        campaign.run_campaign(path, tmp_path / "out", progress=False)
    assert not [p for p in (tmp_path / "out" / "chunks").iterdir()]


# --- the generators, kept as bounded property tests ------------------------------------------

extreme = st.one_of(
    st.floats(min_value=5e-324, max_value=1e308, allow_nan=False, allow_infinity=False),
    st.sampled_from([5e-324, 1e-300, 1e-12, 1.0, 2e4, 1e12, 1e300, 1e308]),
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mass=extreme)
def test_any_payload_mass_a_campaign_accepts_is_a_row(tmp_path_factory, mass):
    folder = tmp_path_factory.mktemp("mass")
    text = BASE + f'[campaign]\n[campaign.grid]\n"plant.payload_mass" = [{mass!r}]\n'
    rows = campaign.run_campaign(write(folder, text), folder / "out", progress=False).results()
    assert rows["status"][0] in ("completed", "diverged", "invalid")
    assert rows["status"][0] != "completed" or math.isfinite(rows["rmse_x"][0])


@settings(max_examples=25, deadline=None)
@given(mass=extreme, rope=extreme)
def test_any_range_an_environment_accepts_steps_finitely(mass, rope):
    try:
        env = ShipCraneEnv(
            ranges=EpisodeRanges(payload_mass=(mass, mass), start_rope=(rope, rope), target_rope=(rope, rope))
        )
    except oc.InvalidInputError as e:
        assert str(e).startswith("ranges")
        return
    try:
        obs, _ = env.reset(seed=1)
    except oc.InvalidInputError as e:  # another sea than the corners' makes it singular: named
        assert str(e).startswith("ranges: the episode drawn")
        return
    obs, reward, _, _, _ = env.step(np.zeros(3))
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)


def test_losing_the_dask_cluster_mid_campaign_ends_as_ctrl_c_does(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    text = BASE.replace("duration = 4.0", "duration = 20.0").replace("dt = 0.01", "dt = 0.002")
    path = write(
        tmp_path,
        text
        + '[campaign]\nchunk_size = 1\n[campaign.grid]\n"plant.payload_mass" = '
        + str([15000.0 + 100.0 * i for i in range(40)])
        + "\n",
    )
    out = tmp_path / "out"
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    )

    def close_after_a_chunk():
        deadline = time.time() + 60
        while time.time() < deadline and not list((out / "chunks").glob("chunk-*.parquet")):
            time.sleep(0.01)
        cluster.close()

    closer = threading.Thread(target=close_after_a_chunk, daemon=True)
    closer.start()
    code = cli.main(
        ["campaign", str(path), "--out", str(out), "--scheduler", cluster.scheduler_address, "--no-plots"]
    )
    closer.join(60)
    err = capsys.readouterr().err
    assert code == 1, err
    assert "the Dask cluster at " in err and "of 40 runs are stored" in err and "add --resume" in err, err
    assert "Traceback" not in err
    done = campaign.run_campaign(path, out, resume=True, progress=False)
    assert done.resumed >= 1 and done.resumed + done.computed == 40
