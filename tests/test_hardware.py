"""Drives, friction, delays and sensors from Python: the Scenario, the TOML keys, and what the
core returns (the physics is tested in rust/core/tests/hardware.rs)."""

import math

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.config import ScenarioError, load_scenario
from offshore_crane.hardware import Drive, Friction, Hardware, SensorChannel, Sensors


def scenario(**kw):
    return oc.Scenario(duration=25.0, dt=1e-3, control_period=2e-3, **kw)


def test_exact_sensors_with_a_seed_are_still_the_ideal_crane():
    assert Hardware(sensors=Sensors(seed=3)).ideal and Hardware(friction=Friction(smoothing_speed=0.5)).ideal


def test_the_ideal_crane_applies_the_command_and_is_unchanged():
    a = oc.simulate(scenario())
    assert np.array_equal(a.applied, a.u)
    b = oc.simulate(scenario(hardware=Hardware()))
    assert np.array_equal(a.q, b.q) and a.metrics() == b.metrics()


def test_an_actuation_delay_shifts_the_applied_force_by_whole_controller_samples():
    d, every = 9, 2
    r = oc.simulate(scenario(hardware=Hardware(actuation_delay=d * 2e-3)))
    u, applied = r.u, r.applied
    k = np.arange(len(u))
    sample = k // every
    source = np.where(sample >= d, (sample - d) * every, 0)
    assert np.array_equal(applied, u[source])


def test_drive_limits_hold_in_the_applied_force_and_the_command_is_recorded_beside_it():
    hw = Hardware(drives=(Drive(3000.0, 5e4, 0.02), Drive(3000.0, 5e4, 0.0), Drive()))
    r = oc.simulate(scenario(hardware=hw))
    assert np.abs(r.applied[:, :2]).max() <= 3000.0
    assert np.abs(r.u[:, 1]).max() > 3000.0  # the command asked for more
    step = np.abs(np.diff(r.applied[:, :2], axis=0)).max()
    assert step <= 5e4 * 1e-3 * (1 + 1e-12)


def test_sway_noise_changes_the_run_and_its_seed_repeats_it():
    noisy = scenario(hardware=Hardware(sensors=Sensors.sway_noise(0.005, seed=4)))
    a, b = oc.simulate(noisy), oc.simulate(noisy)
    c = oc.simulate(noisy.replace(hardware=Hardware(sensors=Sensors.sway_noise(0.005, seed=5))))
    assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)
    assert a.metrics().max_fx > oc.simulate(scenario()).metrics().max_fx  # the noise reaches the drives


# Some cases give a wrong type on purpose (type: ignore[arg-type]): the checks refuse it.
@pytest.mark.parametrize(
    "make, pattern",
    [
        (lambda: Drive(force_limit=-1.0), "force_limit = -1.0 is not allowed: must be > 0"),
        (lambda: Drive(rate_limit=math.nan), "rate_limit = nan"),
        (lambda: Drive(time_constant=math.inf), "time_constant = inf"),
        (lambda: Friction(coulomb=(1.0, -2.0, 0.0)), r"friction.coulomb\[1\] = -2.0"),
        (lambda: Friction(smoothing_speed=0.0), "smoothing_speed = 0.0"),
        (lambda: SensorChannel(noise_std=-0.1), "noise_std = -0.1"),
        (lambda: Sensors(seed=-1), "sensors.seed = -1"),
        (lambda: Hardware(measurement_delay=-0.01), "hardware.measurement_delay = -0.01"),
        (lambda: Hardware(drives=(Drive(),)), "hardware.drives"),  # type: ignore[arg-type]
        (
            lambda: scenario(hardware=Hardware(measurement_delay=0.003)),
            "whole multiple of the control period 0.002",
        ),
        (lambda: scenario(hardware=Hardware(actuation_delay=1.1)), "at most 511 of them"),
        (
            lambda: oc.simulate(scenario(hardware=Hardware(friction=Friction(viscous=(1e8, 0, 0))))),
            "viscous friction c = 100000000.0",
        ),
        (lambda: Sensors(position=5), "sensors.position = 5 is not allowed"),  # type: ignore[arg-type]
        (lambda: Hardware(drives=None), "hardware.drives = None is not allowed"),  # type: ignore[arg-type]
        (lambda: SensorChannel(resolution=1e-300), "at least 1e-12"),
        (
            lambda: oc.Scenario(
                motion_reference_unit=False,
                hardware=Hardware(sensors=Sensors(ship=(SensorChannel(noise_std=0.1),) * 9)),
            ),
            "motion_reference_unit = False",
        ),
        (
            lambda: oc.simulate(oc.Scenario(controller=oc.ASMC(), duration=1.0, control_period=0.12)),
            "ASMC control period = 0.12",
        ),
        (
            lambda: oc.Scenario(control_mode="continuous", hardware=Hardware(actuation_delay=0.001)),
            "needs control_mode = 'sampled'",
        ),
        (
            lambda: oc.Scenario(controller=lambda *a: [0, 0, 0], hardware=Hardware(actuation_delay=0.001)),
            "needs one of the core's controllers",
        ),
        (
            lambda: oc.simulate(
                scenario(hardware=Hardware(friction=Friction(coulomb=(0, 5e4, 0), smoothing_speed=1e-6)))
            ),
            "friction smoothing speed.*needs \\(c \\+ F_c / v_s\\) dt / m <= 1",
        ),
    ],
)
def test_bad_hardware_is_named(make, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        make()


HARDWARE_FILE = """
title = "hardware"
duration = 20.0
dt = 0.001
control_period = 0.002

[hardware]
measurement_delay = 0.01
actuation_delay = 0.004
force_limit = [2e4, 2e4, inf]
rate_limit = [1e5, 1e5, inf]
time_constant = [0.05, 0.05, 0.0]
viscous = [100.0, 100.0, 0.0]
coulomb = [500.0, 500.0, 0.0]
position_noise_std = [0.0, 0.0, 0.0, 0.002, 0.002]
position_resolution = [0.001, 0.001, 0.001, 0.0, 0.0]
seed = 7

[[run]]
label = "A"
controller = { kind = "tp-smc" }
"""


def test_the_hardware_table_of_a_scenario_file(tmp_path):
    path = tmp_path / "hw.toml"
    path.write_text(HARDWARE_FILE)
    ((_, s),) = load_scenario(path).runs
    hw = s.hardware
    assert hw.measurement_delay == 0.01 and hw.drives[0] == Drive(2e4, 1e5, 0.05) and hw.drives[2] == Drive()
    assert hw.friction == Friction((100.0, 100.0, 0.0), (500.0, 500.0, 0.0))
    assert (
        hw.sensors.position[3] == SensorChannel(noise_std=0.002)
        and hw.sensors.position[0].resolution == 0.001
    )
    assert hw.sensors.seed == 7 and hw.spec(0.002)["measurement_delay_samples"] == 5
    assert oc.simulate(s).complete


@pytest.mark.parametrize(
    "line, pattern",
    [
        (
            "force_limit = [0.0, 1.0, 1.0]",
            r"hardware.force_limit = \[0.0, 1.0, 1.0\]: must be a list of 3 numbers > 0 in N \(inf: no limit\)",
        ),
        ("time_constant = [0.1, -0.1, 0.0]", "hardware.time_constant"),
        ("seed = -3", "hardware.seed = -3"),
        ("delay = 0.01", "unknown key 'hardware.delay'"),
        ("position_noise_std = [0.1, 0.1]", "hardware.position_noise_std"),
        ("measurement_delay = 0.003", "whole multiple of the control period"),
        # Found while loading, with the file's name: too steep a friction for dt = 1 ms.
        (
            "coulomb = [0.0, 1e6, 0.0]",
            "friction smoothing speed = 0.001 is not allowed: too small for the step",
        ),
    ],
)
def test_bad_hardware_keys_are_named_with_the_file(tmp_path, line, pattern):
    path = tmp_path / "bad.toml"
    key = line.split(" = ")[0]
    lines = HARDWARE_FILE.splitlines()
    # The bad line replaces the file's line of the same key, or joins the [hardware] table.
    if any(l.startswith(key + " = ") for l in lines):
        lines = [line if l.startswith(key + " = ") else l for l in lines]
    else:
        lines.insert(lines.index("[hardware]") + 1, line)
    path.write_text("\n".join(lines))
    with pytest.raises(ScenarioError, match=pattern) as e:
        load_scenario(path)
    assert str(path) in str(e.value)


def test_a_campaign_varies_the_hardware(tmp_path):
    from offshore_crane import campaign

    path = tmp_path / "c.toml"
    path.write_text(
        HARDWARE_FILE + '\n[campaign]\n[campaign.grid]\n"hardware.actuation_delay" = [0.0, 0.02]\n'
        '"hardware.position_noise_std[3]" = [0.0, 0.004]\n'
    )
    c = campaign.load_campaign(path)
    s = c.scenario(3, record_every=0)
    assert s.hardware.actuation_delay == 0.02 and s.hardware.sensors.position[3].noise_std == 0.004
    assert (
        c.scenario(0, record_every=0).hardware.sensors.position[4].noise_std == 0.002
    )  # the other angle's stays
