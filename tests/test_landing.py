"""A landing watched inside the run (a scenario's ``transfer``): the run ends at touchdown or
holds and finds a bounce, the same instants as the watch over the recorded track, the
``[transfer]`` section of scenario files, both vessels measured on one clock, and landing
campaigns."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane import _core
from offshore_crane.config import ScenarioError, load_scenario
from offshore_crane.landing import Compensation, LandingReport, MotionSensing, Transfer
from offshore_crane.scenario import signal_values
from offshore_crane.sea import (
    LandingPoint,
    MeasuredLandingPoint,
    SecondVessel,
    read_ship_motion_csv,
    sea_state,
    sea_state_waves,
    vessel_pair,
)
from offshore_crane.transfer import find_touchdown

SCENARIOS = Path(oc.__file__).parent / "scenarios"
CAMPAIGNS = Path(oc.__file__).parent / "campaigns"


def barge_landing(seed: int = 1, target_below_deck: float = 0.3) -> tuple[oc.Scenario, LandingPoint]:
    """TP-SMC lowering a box from l = 3 m onto a barge alongside in the Fig. 5 sea (the shipped
    ship-to-ship scenario's geometry), the move ending ``target_below_deck`` m under the deck."""
    w = sea_state_waves(sea_state(3), seed=seed, heading_deg=100.0)
    second = SecondVessel(position=(5.0, 30.0), level=-1.2)
    crane, barge = vessel_pair(w, second)
    point = LandingPoint(barge, second, x=0.0, y=-20.0)
    rope = oc.CraneParams().height - (-1.2 + 2.591 - target_below_deck)
    s = oc.Scenario(move=oc.Move(start=(5, 10, 3), target=(5, 10, rope)), ship=crane, duration=25.0)
    return s, point


def test_a_run_ends_at_the_touchdown_the_recorded_track_gives() -> None:
    """The core's watch inside the run and the same watch over the full run's recorded track
    find the same touchdown to the bit (the same states and ship motion, the same search); the
    run ends in the step that holds it, with status "landed"."""
    s, point = barge_landing()
    full = oc.simulate(s)
    after = find_touchdown(full, point)
    landed = oc.simulate(s.replace(transfer=Transfer(point)))
    assert landed.status == "landed" and landed.finished and not landed.complete
    assert landed.landing is not None and after is not None
    assert landed.landing.touchdown == after
    step = int(np.ceil((after.time - s.t0) / s.dt))
    assert landed.final_time == pytest.approx(step * s.dt, abs=1e-12)
    assert len(landed.t) == step + 1
    # Up to its end the landed run is the full run, step for step.
    assert np.array_equal(landed.q, full.q[: step + 1])
    assert landed.stop_summary == f"landed at {after.time:.3f} s"
    assert np.isfinite(landed.measures()["touchdown_speed"])
    # Nothing after the touchdown was looked at: no bounce claimed either way.
    assert np.isnan(landed.measures()["bounce"]) and np.isnan(landed.measures()["relift_time"])
    # A scenario with a transfer pickles (for processes and Dask) and runs the same.
    import pickle

    again = oc.simulate(pickle.loads(pickle.dumps(landed.scenario)))
    assert again.landing == landed.landing


def test_a_held_landing_finds_the_relift_and_the_recontact_of_a_short_slack() -> None:
    """With only 0.3 m of rope below the deck's mean level, the barge (its landing point 20 m
    off its roll centre) falls away from the box after touchdown and comes back: a bounce. The
    held run goes on to its end; its re-lift and re-contact come in order, the re-contact
    closing, and the watch over the full run's track finds the same three instants. With 3 m
    of slack the same sea gives no bounce."""
    s, point = barge_landing()
    held = oc.simulate(s.replace(transfer=Transfer(point, on_touchdown="hold")))
    assert held.status == "completed" and held.landing is not None
    report = held.landing
    assert report.touchdown is not None and report.relift_time is not None and report.recontact is not None
    assert report.touchdown.time < report.relift_time < report.recontact.time <= s.duration
    assert report.recontact.relative_velocity < 0 and report.bounced
    track = _core.watch_landing(
        Transfer(point, on_touchdown="hold").core(),
        s.plant,
        s.t0,
        s.dt,
        held.q,
        held.qd,
        signal_values(s.ship, held.t),
    )
    assert LandingReport.from_core(track, held=True) == report
    assert report.metrics()["relift_time"] == report.relift_time and report.metrics()["bounce"] == 1.0
    slack = oc.simulate(
        barge_landing(target_below_deck=3.0)[0].replace(transfer=Transfer(point, on_touchdown="hold"))
    )
    assert slack.landing is not None and slack.landing.touchdown is not None
    assert not slack.landing.bounced and slack.landing.relift_time is None


def test_compensation_from_the_transfer_is_the_reference_simulate_takes() -> None:
    """A transfer's compensation is ``compensated_reference`` handed to ``simulate``: the
    same run to the bit."""
    from offshore_crane.transfer import compensated_reference

    s, point = barge_landing()
    by_scenario = oc.simulate(s.replace(transfer=Transfer(point, compensation=Compensation(7.5))))
    by_hand = oc.simulate(s, reference=compensated_reference(s, point, 7.5))
    assert by_scenario.landing is not None and by_scenario.landing.touchdown is not None
    touch = by_scenario.landing.touchdown
    k = len(by_scenario.t)
    assert np.array_equal(by_scenario.q, by_hand.q[:k])
    assert find_touchdown(by_hand, point) == touch
    with pytest.raises(oc.InvalidInputError, match="regulates to the move's target"):
        s.replace(controller=oc.ASMC(), transfer=Transfer(point, compensation=Compensation(7.5)))


def test_a_container_that_starts_on_or_under_the_deck_is_refused() -> None:
    """When the scenario is made, naming what to change; and by the core's watch itself."""
    s, point = barge_landing()
    # Its bottom 0.9 m below the deck's mean level at the start (the deck 0.45 m under it then).
    low = s.replace(move=oc.Move(start=(5, 10, 9.6), target=(5, 10, 9.7)))
    with pytest.raises(oc.InvalidInputError, match=r"below the deck it lands on.*container_height"):
        low.replace(transfer=Transfer(point))
    q = np.tile([5.0, 10.0, 9.6, 0.0, 0.0], (3, 1))
    with pytest.raises(oc.InvalidInputError, match="above the deck at the start"):
        _core.watch_landing(Transfer(point).core(), s.plant, 0.0, 1e-3, q, np.zeros_like(q))


def test_an_environment_refuses_a_transfer() -> None:
    from offshore_crane.envs import ShipCraneEnv, default_scenario

    _, point = barge_landing()
    deep = LandingPoint(point.motion, SecondVessel(position=(5.0, 30.0), level=-8.0), y=-20.0)
    with pytest.raises(oc.InvalidInputError, match=r"base\.transfer is not allowed"):
        ShipCraneEnv(base=default_scenario().replace(transfer=Transfer(deep)))


def test_transfer_checks_its_fields() -> None:
    _, point = barge_landing()
    with pytest.raises(oc.InvalidInputError, match="on_touchdown"):
        Transfer(point, on_touchdown="bounce")
    with pytest.raises(oc.InvalidInputError, match="container_height"):
        Transfer(point, container_height=0.0)
    with pytest.raises(oc.InvalidInputError, match=r"transfer\.point"):
        Transfer("deck")  # type: ignore[arg-type]
    with pytest.raises(oc.InvalidInputError, match=r"compensation\.ramp"):
        Compensation(7.5, ramp=-1.0)
    with pytest.raises(oc.InvalidInputError, match="a ShipRecord deck needs lever"):
        _core.Landing(
            mean=[0.0, 0.0, 0.0], container_height=2.0, deck=_core.ShipRecord([0.0, 1.0], np.zeros((2, 9)))
        )


def test_the_shipped_ship_to_ship_scenario_lands_softer_with_compensation() -> None:
    """The shipped scenario's two runs on the Fig. 5 sea: both end at touchdown; with the hoist
    compensating, the box meets the deck at about the planned descent rate (0.21 m/s measured)
    against 0.99 m/s without."""
    e = load_scenario(SCENARIOS / "ship_to_ship_sea_state_3.toml")
    results = dict(
        zip([label for label, _ in e.runs], oc.simulate_batch([s for _, s in e.runs]), strict=True)
    )
    plain, compensated = results["TP-SMC"].landing, results["TP-SMC compensated"].landing
    assert plain is not None and compensated is not None
    assert plain.touchdown is not None and compensated.touchdown is not None
    assert all(r.status == "landed" for r in results.values())
    assert compensated.touchdown.closing_speed < 0.25 < 0.5 < plain.touchdown.closing_speed


def test_a_transfer_section_reports_every_problem_at_once(tmp_path: Path) -> None:
    text = (SCENARIOS / "ship_to_ship_sea_state_3.toml").read_text()
    bad = text.replace('on_touchdown = "end"', 'on_touchdown = "crash"\nwidth = 3.0').replace(
        "[transfer.landing_point]\nx = 0.0", "[transfer.landing_point]\nx = 'port'"
    )
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    message = str(e.value)
    assert "transfer.on_touchdown = 'crash'" in message
    assert "unknown key 'transfer.width'" in message
    assert "transfer.landing_point.x = 'port'" in message
    # A measured second vessel needs a measured crane ship (one clock).
    path.write_text(text.replace("level = -1.2", "level = -1.2\nfile = 'barge.csv'"))
    with pytest.raises(ScenarioError, match="needs a measured crane ship"):
        load_scenario(path)
    # A run's compensation needs a [transfer].
    plain = text[: text.index("[transfer]")] + text[text.index("[[run]]") :]
    path.write_text(plain)
    with pytest.raises(ScenarioError, match=r"compensation needs a \[transfer\] section"):
        load_scenario(path)


def _write_record(path: Path, motion: object, t: np.ndarray) -> None:
    m = motion.sample(t)  # type: ignore[attr-defined]
    rows = np.column_stack([t, m[:, 0], np.rad2deg(m[:, 3]), np.rad2deg(m[:, 6])])
    np.savetxt(path, rows, delimiter=",", header="time,heave,roll,pitch", comments="", fmt="%.10f")


def test_both_vessels_measured_on_one_clock_land_as_their_waves_do(tmp_path: Path) -> None:
    """The crane ship's and the barge's motion in the Fig. 5 sea written as two 20 Hz records
    (from 100 s before the run, as a logger would have started), read back as measured motion
    on one clock (``ship.start_time`` = 100 s): the landing, watched through the measured
    barge, comes where the waves' own landing does. Tolerances: the records' splines (the
    reader's 1 Hz low-pass and smoothing) follow the deck point to 3.8e-4 m and 5.7e-4 m/s^2
    here; they move the touchdown by 8.6e-5 s and 4.7e-4 m/s (measured): 1e-3 s, 5e-3 m/s and
    5e-3 are about ten times that."""
    text = (
        (SCENARIOS / "ship_to_ship_sea_state_3.toml")
        .read_text()
        .replace("duration = 25.0", "duration = 20.0")
    )
    (tmp_path / "waves.toml").write_text(text)
    _, s = load_scenario(tmp_path / "waves.toml").runs[0]
    assert s.transfer is not None and isinstance(s.transfer.point, LandingPoint)
    point = s.transfer.point
    waves_run = oc.simulate(s)
    t = np.arange(0.0, 140.0, 0.05)
    _write_record(tmp_path / "crane.csv", s.ship, t - 100.0)
    _write_record(tmp_path / "barge.csv", point.motion, t - 100.0)
    text = text.replace(
        '[ship]\nkind = "sea-state"\ncode = 3\nheading_deg = 100.0\nseed = 1',
        '[ship]\nkind = "measured"\nfile = "crane.csv"\nstart_time = 100.0',
    ).replace("level = -1.2", "level = -1.2\nfile = 'barge.csv'")
    (tmp_path / "measured.toml").write_text(text)
    _, measured = load_scenario(tmp_path / "measured.toml").runs[0]
    assert isinstance(measured.transfer.point, MeasuredLandingPoint)  # type: ignore[union-attr]
    run = oc.simulate(measured)
    assert run.status == "landed" and run.landing is not None and run.landing.touchdown is not None
    assert waves_run.landing is not None and waves_run.landing.touchdown is not None
    a, b = waves_run.landing.touchdown, run.landing.touchdown
    assert abs(a.time - b.time) < 1e-3
    assert abs(a.relative_velocity - b.relative_velocity) < 5e-3
    # The measured point's displacement is its lever map of the record.
    record = read_ship_motion_csv(tmp_path / "barge.csv")
    direct = MeasuredLandingPoint(record, point.second, y=-20.0, start_time=100.0)
    times = np.linspace(1.0, 19.0, 50)
    assert np.abs(direct.sample(times) - point.sample(times)).max() < 5e-3


def test_a_landing_campaign_over_heading_and_separation(tmp_path: Path) -> None:
    """The shipped landing campaign, cut to 2 Hs x 2 headings x 2 barge positions x 2 seas:
    every run lands; the compensated landing's touchdown speed is lower than the plain one's
    on most pairs (every pair measured), and its limit diagrams, one per heading and barge
    position, come from the campaign's store."""
    from offshore_crane.campaign import load_campaign, read_results, run_campaign
    from offshore_crane.campaign.limits import limit_diagram

    text = (CAMPAIGNS / "ship_to_ship_landing_limits.toml").read_text()
    head = text[: text.index("[campaign.grid]")].replace("repetitions = 8", "repetitions = 2")
    grid = (
        '[campaign.grid]\n"ship.hs" = [0.5, 1.5]\n"ship.tp" = [7.5]\n'
        '"ship.heading_deg" = [100.0, 150.0]\n"transfer.second_vessel.y" = [30.0, 40.0]\n'
    )
    (tmp_path / "small.toml").write_text(head + grid)
    campaign = load_campaign(tmp_path / "small.toml")
    run_campaign(campaign, tmp_path / "out", workers=1, progress=False)
    table = read_results(tmp_path / "out")
    assert len(table) == 2 * 2 * 2 * 2 * 2 and (table["status"] == "landed").all()
    pairs = table.pivot_table(index=["cell", "repetition"], columns="label", values="touchdown_speed")
    assert (pairs["TP-SMC compensated"] < pairs["TP-SMC"]).mean() >= 0.75
    others = ["ship.heading_deg", "transfer.second_vessel.y"]
    diagrams = limit_diagram(table, {"touchdown_speed": 0.5}, 0.1, by=others)
    assert len(diagrams) == 2 * 2 * 2
    assert {(d.label, d.heading, dict(d.where)["transfer.second_vessel.y"]) for d in diagrams} == {
        (label, heading, y)
        for label in ("TP-SMC", "TP-SMC compensated")
        for heading in (100.0, 150.0)
        for y in (30.0, 40.0)
    }
    # Each diagram's cells hold their own runs: 2 seas each.
    assert all((d.runs == 2).all() for d in diagrams)


def _shipped_compensated(seed: int = 1) -> oc.Scenario:
    from offshore_crane.config import load_document, read_toml

    path = SCENARIOS / "ship_to_ship_sea_state_3.toml"
    data = read_toml(path, "scenario")
    data["ship"]["seed"] = seed
    return dict(load_document(data, str(path), path.parent, path.stem).runs)["TP-SMC compensated"]


def _sensed(s: oc.Scenario, sensing: MotionSensing) -> oc.Scenario:
    assert s.transfer is not None and s.transfer.compensation is not None
    compensation = dataclasses.replace(s.transfer.compensation, sensing=sensing)
    return s.replace(transfer=dataclasses.replace(s.transfer, compensation=compensation))


def test_exact_motion_units_read_at_every_sample_are_the_ideal_compensation() -> None:
    """Exact units, no delay, read at every controller sample: the reference the controller
    reads at its samples is the ideal one's but for rounding (the deck's displacement summed
    from the vessel's motion rather than generated from its own sums: measured 0 in the
    touchdown's time and 6e-17 m/s in its speed; the test allows 1e-9)."""
    s = _shipped_compensated()
    ideal = oc.simulate(s).landing
    exact = oc.simulate(_sensed(s, MotionSensing())).landing
    assert ideal is not None and exact is not None and ideal.touchdown and exact.touchdown
    assert abs(exact.touchdown.time - ideal.touchdown.time) < 1e-9
    assert abs(exact.touchdown.relative_velocity - ideal.touchdown.relative_velocity) < 1e-9


def test_a_late_compensation_lands_off_its_plan_and_a_predictor_brings_it_back() -> None:
    """The units read at 100 Hz and 0.2 s late (a radio link's latency). Held, the hoist follows
    the deck 0.2 s behind, so the box meets it faster or slower than the planned descent (the
    ideal compensation's 0.21 m/s) by whatever relative heave the lag leaves: 0.04 to 0.15 m/s
    off on seeds 1-6 (measured). Extrapolating each reading by its own rate and acceleration to
    now keeps it within 0.005 to 0.036 m/s: closer on every seed."""
    for seed in range(1, 7):
        s = _shipped_compensated(seed)
        speeds = {}
        for name, sensing in [
            ("ideal", None),
            ("held", MotionSensing(delay=0.2, period=0.01)),
            ("predicted", MotionSensing(delay=0.2, period=0.01, predict=True)),
        ]:
            run = oc.simulate(s if sensing is None else _sensed(s, sensing))
            assert run.landing is not None and run.landing.touchdown is not None
            speeds[name] = run.landing.touchdown.closing_speed
        held, predicted = (abs(speeds[k] - speeds["ideal"]) for k in ("held", "predicted"))
        assert predicted < held, seed
        assert held > 0.03, seed  # the lag shows on every sea


def test_the_motion_units_are_the_hardwares_sensor_model() -> None:
    """The core's readout of the two units: each channel's noise has its standard deviation
    (20 000 readings: the sample std within 3 % of it, six standard errors), a bias shifts its
    mean, a resolution rounds to its multiples, the same seed reads the same, another seed
    other noise."""
    n = 20_000
    truth = np.tile([0.1, 0.2, 0.3, 0.01, 0.02, 0.03, 0.004, 0.005, 0.006], (n, 1))
    crane = np.zeros((9, 3))
    crane[0] = (0.05, 0.0, 0.0)  # heave noise
    crane[3] = (0.0, 0.002, 0.0)  # roll bias
    second = np.zeros((9, 3))
    second[0] = (0.0, 0.0, 0.25)  # heave resolution
    a, b = _core.read_motion_units(crane, second, 11, truth, truth)
    assert abs(np.std(a[:, 0] - 0.1) / 0.05 - 1) < 0.03
    assert np.all(a[:, 3] == 0.01 + 0.002)
    assert np.all(b[:, 0] == 0.0) and np.all(b[:, 1:] == truth[:, 1:])
    again, _ = _core.read_motion_units(crane, second, 11, truth, truth)
    other, _ = _core.read_motion_units(crane, second, 12, truth, truth)
    assert np.array_equal(a, again) and not np.array_equal(a, other)
    with pytest.raises(oc.InvalidInputError, match="noise"):
        _core.read_motion_units(-crane, second, 0, truth[:2], truth[:2])


def test_sensing_checks_its_schedule() -> None:
    s = _shipped_compensated()
    with pytest.raises(oc.InvalidInputError, match="whole multiple of its period"):
        _sensed(s, MotionSensing(delay=0.015, period=0.01))
    with pytest.raises(oc.InvalidInputError, match="whole multiple of the control period"):
        _sensed(s.replace(control_period=0.01), MotionSensing(period=0.001))
    with pytest.raises(oc.InvalidInputError, match="control_mode = 'sampled'"):
        _sensed(s.replace(control_mode="continuous"), MotionSensing())
    with pytest.raises(oc.InvalidInputError, match=r"sensing\.predict"):
        MotionSensing(predict=1)  # type: ignore[arg-type]


def test_a_compensation_table_with_unit_keys_measures_the_vessels(tmp_path: Path) -> None:
    text = (SCENARIOS / "ship_to_ship_sea_state_3.toml").read_text()
    noisy = "[0.05, 0.02, 0.02, 0.0003, 0.0009, 0.0017, 0.0003, 0.0009, 0.0017]"
    text = text.replace(
        "compensation = { start = 7.5, ramp = 3.0 }",
        f"compensation = {{ start = 7.5, ramp = 3.0, delay = 0.1, period = 0.01, predict = true, "
        f"second_noise_std = {noisy}, seed = 4 }}",
    )
    (tmp_path / "sensed.toml").write_text(text)
    _, s = load_scenario(tmp_path / "sensed.toml").runs[1]
    assert s.transfer is not None and s.transfer.compensation is not None
    sensing = s.transfer.compensation.sensing
    assert sensing is not None and sensing.delay == 0.1 and sensing.predict and sensing.seed == 4
    assert sensing.second[0].noise_std == 0.05 and sensing.crane[0].noise_std == 0.0
    run = oc.simulate(s)
    assert run.status == "landed"
    (tmp_path / "bad.toml").write_text(text.replace("delay = 0.1", "delay = -0.1"))
    with pytest.raises(ScenarioError, match=r"delay = -0\.1"):
        load_scenario(tmp_path / "bad.toml")


def test_a_broken_transfer_section_is_reported_once_and_the_runs_own_problems_too(tmp_path: Path) -> None:
    text = (SCENARIOS / "ship_to_ship_sea_state_3.toml").read_text()
    bad = text.replace("container_height = 2.591", "container_hieght = 2.591").replace(
        "compensation = { start = 7.5, ramp = 3.0 }", "compensation = { start = 7.5, ramp = -3.0 }"
    )
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(ScenarioError) as e:
        load_scenario(tmp_path / "bad.toml")
    message = str(e.value)
    assert "unknown key 'transfer.container_hieght'" in message
    assert "run[1].compensation.ramp = -3.0" in message
    assert "needs a [transfer] section" not in message


def test_the_second_vessel_must_share_the_crane_ships_sea_and_cover_the_run(tmp_path: Path) -> None:
    s, point = barge_landing()
    other = sea_state_waves(sea_state(3), seed=7, heading_deg=100.0)
    crane, _ = vessel_pair(other, point.second)
    with pytest.raises(oc.InvalidInputError, match="other waves than the crane ship"):
        s.replace(ship=crane, transfer=Transfer(point))
    # A fixed crane (no ship motion) landing on a barge in waves is a quay's or platform's crane.
    assert s.replace(ship=None, transfer=Transfer(point)).transfer is not None
    t = np.arange(0.0, 110.0, 0.05)
    _write_record(tmp_path / "short.csv", point.motion, t - 100.0)
    short = MeasuredLandingPoint(
        read_ship_motion_csv(tmp_path / "short.csv"), point.second, y=-20.0, start_time=100.0
    )
    with pytest.raises(oc.InvalidInputError, match="generated waves"):
        s.replace(transfer=Transfer(short))
    with pytest.raises(oc.InvalidInputError, match="the run needs 100 to 125 s of it"):
        s.replace(ship=None, transfer=Transfer(short))


def test_a_compensation_stays_inside_the_run_and_the_rope(tmp_path: Path) -> None:
    s = _shipped_compensated()
    assert s.transfer is not None
    with pytest.raises(oc.InvalidInputError, match="at or after the run's start"):
        s.replace(transfer=dataclasses.replace(s.transfer, compensation=Compensation(-1.0)))
    with pytest.raises(oc.InvalidInputError, match="at least one step"):
        s.replace(transfer=dataclasses.replace(s.transfer, compensation=Compensation(7.5, ramp=1e-6)))
    with pytest.raises(oc.InvalidInputError, match=r"reference is not allowed with transfer\.compensation"):
        oc.simulate(s, reference=s.planned.generator)
    # A reading 5 s late extrapolated over 5 s of sea drives the rope's reference through zero.
    with pytest.raises(oc.InvalidInputError, match="compensated rope-length reference reaches"):
        oc.simulate(_sensed(s, MotionSensing(period=0.01, delay=5.0, predict=True)))
    # Before its first reading arrives the compensation does nothing.
    from offshore_crane.transfer import compensated_reference

    early = dataclasses.replace(
        s, transfer=dataclasses.replace(s.transfer, compensation=Compensation(0.0, 0.5))
    )
    plain = compensated_reference(early, s.transfer.point, 0.0, 0.5, MotionSensing(period=0.01, delay=2.0))
    move = s.planned.generator.sample(np.arange(0, 2 * s.steps + 1) * (0.5 * s.dt))
    first = int(2.0 / (0.5 * s.dt))  # the half step at which the first reading arrives
    assert np.array_equal(plain[0][:first, 2], np.asarray(move[0])[:first, 2])
    assert not np.array_equal(plain[0][first:, 2], np.asarray(move[0])[first:, 2])


def test_the_core_watch_refuses_what_it_cannot_watch(tmp_path: Path) -> None:
    s, point = barge_landing()
    landing = Transfer(point).core()
    q = np.tile([5.0, 10.0, 3.0, 0.0, 0.0], (4, 1))
    with pytest.raises(oc.InvalidInputError, match="rope length"):
        _core.watch_landing(landing, s.plant, 0.0, 1e-3, q * [1, 1, -1, 1, 1], np.zeros_like(q))
    with pytest.raises(oc.InvalidInputError, match="must stay finite"):
        _core.watch_landing(landing, s.plant, 0.0, 1e308, q, np.zeros_like(q))
    bad_ship = np.zeros((4, 9))
    bad_ship[2, 0] = np.inf
    with pytest.raises(oc.InvalidInputError, match="row 2"):
        _core.watch_landing(landing, s.plant, 0.0, 1e-3, q, np.zeros_like(q), bad_ship)
    with pytest.raises(oc.InvalidInputError, match=r"lever\[1\]\[2\]"):
        lever = np.eye(3)
        lever[1, 2] = np.nan
        _core.Landing(
            mean=[0, 0, 0],
            container_height=2.0,
            deck=_core.ShipRecord([0.0, 1.0], np.zeros((2, 9))),
            lever=lever,
        )
    record = _core.ShipRecord([0.0, 1.0], np.zeros((2, 9)))
    short = _core.Landing(mean=[0, 0, -5.0], container_height=2.0, deck=record, lever=np.eye(3))
    with pytest.raises(oc.InvalidInputError, match="record"):
        _core.watch_landing(short, s.plant, 0.5, 1.0, q, np.zeros_like(q))


def test_the_python_walkthrough_of_docs_transfer_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """docs/transfer.md's "From Python, start to finish" block, run as written: four landings,
    the held one bouncing, the compensated ones softer than the plain one."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "transfer.md").read_text()
    section = text[text.index("## From Python, start to finish") :]
    code = section[
        section.index("```python") + len("```python") : section.index("```", section.index("```python") + 9)
    ]
    exec(compile(code, "docs/transfer.md", "exec"), {})
    rows = [line.split() for line in capsys.readouterr().out.strip().splitlines()]
    assert [r[0] for r in rows] == ["landed", "completed", "landed", "landed"]
    plain, _, ideal, late = (float(r[2]) for r in rows)
    assert ideal < plain and late < plain
    assert rows[1][4] == "True"  # the held run bounced
