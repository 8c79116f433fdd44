"""The command line and the scenario files: reproduce end to end, simulate, validation."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.io import loadmat

import offshore_crane as oc
from offshore_crane import cli
from offshore_crane.config import ScenarioError, load_scenario, paper_scenarios, shipped_scenarios

MINIMAL = """
title = "test"
duration = 2.0
dt = 0.002

[[run]]
label = "TP-SMC"
controller = { kind = "tp-smc" }
"""


PIN = Path(__file__).resolve().parent / "data" / "reproduce_quick_metrics.json"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One ``offshore-crane reproduce --quick`` for the tests of this module: its folder and
    what it printed."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("reproduce") / "out"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 0
    return out, printed.getvalue()


def test_reproduce_quick_writes_everything(quick):
    out, printed = quick
    # Table 3 beside the paper's numbers, and every experiment's table.
    assert "Fig. 5 and Table 3: Sea State III" in printed and "TP-SMC (paper)" in printed
    assert "0.1004" in printed and "2.0514e+05" in printed
    experiments = [load_scenario(p) for p in paper_scenarios()]
    for e in experiments:
        assert e.title in printed
        assert (out / f"{e.figure}.png").stat().st_size > 10_000
        for _ in e.runs:
            assert any(p.name.startswith(e.name + "__") for p in (out / "runs").iterdir())
    assert (out / "fig4_ship_motion_sea_state_3.png").exists()
    mat = loadmat(out / "reproduction.mat", simplify_cells=True)
    run = mat["fig5_sea_state_3"]["TP_SMC"]
    assert run["label"] == "TP-SMC" and run["t"][-1] == pytest.approx(12.0)
    assert run["x"].shape == run["t"].shape and np.all(np.isfinite(run["theta"]))
    assert mat["fig7b_condition_2_model_mismatch"]["TP_SMC"]["complete"] in (0, False)
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {e.name for e in experiments}
    assert metrics["fig5_sea_state_3"]["paper"]["TP-SMC"]["rmse_x"] == 0.1004
    assert metrics["fig5_sea_state_3"]["runs"]["ASMC"]["complete"] is True


# The pin's tolerance: a run is the same bits on every x86-64 CPU (tests/test_portable.py runs
# the pin under three of numpy's CPU dispatch levels and requires identical bits), so here any
# difference is a change of the code. Before the numbers that feed a run were computed with the
# core's libm, CPUs moved the metrics by up to 1.1e-13 relative (AVX-512 against AVX2 numpy
# kernels); 1e-12 is ten times that, room for another platform's or compiler's last bits, and a
# thousand times below what any change of the model, a gain or the sea moves. The final state
# also gets an absolute 1e-12 (m, rad and per second): some of its rates end near zero, where a
# relative tolerance alone would ask for the same bits.
PIN_RELATIVE_TOLERANCE = 1e-12
PIN_STATE_ABSOLUTE_TOLERANCE = 1e-12


def _pinned_numbers(run: dict) -> dict:
    """A run's numbers as the pin holds them: the metrics, the final time and state."""
    out = {f"metrics.{k}": v for k, v in run["metrics"].items()}
    out["final_time"] = run["final_time"]
    out.update({f"final_q[{i}]": v for i, v in enumerate(run["final_q"])})
    out.update({f"final_qd[{i}]": v for i, v in enumerate(run["final_qd"])})
    return out


def test_reproduce_quick_metrics_are_pinned(quick):
    """Every metric, the final time and the final state of every run of ``offshore-crane
    reproduce --quick`` equal the stored ones to PIN_RELATIVE_TOLERANCE; the status exactly
    (the stop reason's words are for a reader and not compared). A change of these numbers must
    be intended: then regenerate the pin with ``python tools/pin_reproduce_quick.py`` (from the
    repository root) and commit it with the change, saying why the numbers moved."""
    import math

    out, _ = quick
    pinned = json.loads(PIN.read_text())
    assert pinned["overrides"] == {"duration": 12.0, "dt": 0.002}
    written = json.loads((out / "metrics.json").read_text())
    assert set(written) == set(pinned["experiments"])
    checked = 0
    for name, runs in pinned["experiments"].items():
        got_runs = written[name]["runs"]
        assert set(got_runs) == set(runs), name
        for label, want in runs.items():
            got = got_runs[label]
            assert (got["complete"], got["status"]) == (want["complete"], want["status"]), (name, label)
            got_numbers, want_numbers = _pinned_numbers(got), _pinned_numbers(want)
            assert set(got_numbers) == set(want_numbers), (name, label)
            for key, value in want_numbers.items():
                other = got_numbers[key]
                if value is None:
                    assert other is None, (name, label, key, other)
                else:
                    absolute = PIN_STATE_ABSOLUTE_TOLERANCE if key.startswith("final_") else 0.0
                    assert other is not None and math.isclose(
                        other, value, rel_tol=PIN_RELATIVE_TOLERANCE, abs_tol=absolute
                    ), (name, label, key, other, value)
                    checked += 1
    # 133 finite metrics and 19 x 11 final times and states in the pin today: not empty.
    assert checked > 300


def test_every_shipped_scenario_loads_and_runs():
    for path in shipped_scenarios():
        e = load_scenario(path, {"duration": 1.0, "dt": 0.002})
        assert e.runs
        for r in oc.simulate_batch([s for _, s in e.runs]):
            assert r.t[-1] == pytest.approx(1.0)


def test_simulate_runs_a_user_file_and_plots(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(MINIMAL)
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "res"), "--plot"]) == 0
    assert "RMSE (x)" in capsys.readouterr().out
    assert (tmp_path / "res" / "mine.png").exists() and (
        tmp_path / "res" / "runs" / "mine__TP_SMC.csv"
    ).exists()
    csv = np.loadtxt(tmp_path / "res" / "runs" / "mine__TP_SMC.csv", delimiter=",", skiprows=1)
    assert csv.shape[1] == 35 and csv[-1, 0] == pytest.approx(2.0)


def test_animation_options_without_an_animation_are_refused(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(MINIMAL)
    for option in (["--fps", "10"], ["--max-frames", "50"]):
        assert cli.main(["simulate", str(path), "--out", str(tmp_path / "res"), *option]) == 1
        assert f"{option[0]} sets the animation: give --animate FILE too" in capsys.readouterr().err
    assert not (tmp_path / "res").exists()  # refused before anything ran


def test_simulate_exits_2_when_a_run_stops_early(tmp_path):
    # A controller believing 20 t reels in a 5 t load until the rope length reaches zero.
    path = tmp_path / "mismatch.toml"
    text = MINIMAL.replace("duration = 2.0", "duration = 4.0")
    text = text.replace('{ kind = "tp-smc" }', '{ kind = "tp-smc", model = { payload_mass = 20000.0 } }')
    path.write_text(text + "\n[plant]\npayload_mass = 5000.0\n")
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "res")]) == 2


@pytest.mark.parametrize(
    "content, pattern",
    [
        ("speed = 3\n" + MINIMAL, r"unknown key 'speed'; allowed here: control_mode, control_period"),
        (
            MINIMAL.replace("duration = 2.0", 'duration = "long"'),
            r"duration = 'long': must be a finite number in s",
        ),
        (MINIMAL.replace("dt = 0.002", "dt = -0.002"), r"dt = -0.002: must be >= 1e-06 and <= 1 s"),
        (
            "control_period = 0.003\n" + MINIMAL,
            r"control_period = 0.003 s is not allowed: must be a whole multiple of dt = 0.002 s",
        ),
        (
            MINIMAL + '\n[ship]\nkind = "measured"\nfile = "nowhere.csv"\n',
            r"ship.file = '.*nowhere.csv': the file does not exist",
        ),
        (MINIMAL + "\n[plant]\npayload_mass = -1.0\n", r"plant.payload_mass = -1.0: must be > 0 kg"),
        (
            MINIMAL + "\n[move]\nstart = [0, 0]\n",
            r"move.start = \[0, 0\]: must be a list of 3 finite numbers \[x, y, l\] in m with the rope length l > 0",
        ),
        (MINIMAL + '\n[move]\nshaper = "zvx"\n', r"move.shaper = 'zvx': must be one of 'none', 'zv'"),
        (
            MINIMAL.replace('kind = "tp-smc"', 'kind = "lqr"'),
            r"run\[0\].controller.kind = 'lqr': must be one of",
        ),
        (
            MINIMAL.replace('kind = "tp-smc" }', 'kind = "tp-smc", k3 = 1.0 }'),
            r"unknown key 'run\[0\].controller.k3'",
        ),
        (
            MINIMAL.replace('kind = "tp-smc" }', 'kind = "tp-smc", boundary_layer = 0.0 }'),
            r"run\[0\].controller.boundary_layer = 0.0: must be > 0 m/s",
        ),
        ('title = "no runs"\n', r"at least one \[\[run\]\] is required"),
        ("title = = 3", r"not valid TOML"),
        (
            MINIMAL + '\n[ship]\nkind = "sea-state"\ncode = 9\n',
            r"ship.code = 9: must be an integer from 1 to 6",
        ),
        (
            MINIMAL + '\n[[payload_force]]\nkind = "impact"\ntime = 1.0\nduration = 0.0\nforce = [1, 0, 0]\n',
            r"payload_force\[0\].duration = 0.0: must be > 0 s",
        ),
        (MINIMAL + MINIMAL[MINIMAL.index("[[run]]") :], r"run\[1\].label = 'TP-SMC': labels must be unique"),
        # Values that used to fail only when run, or with a traceback (issue 13, item 7).
        (
            MINIMAL + "\n[move]\nduration = 1e-300\n",
            r"run\[0\]: move.duration = 1e-300 s is not allowed: must be at least one step dt = 0.002 s .*\(run 'TP-SMC'\)",
        ),
        (MINIMAL.replace("dt = 0.002", "dt = 1e-300"), r"dt = 1e-300: must be >= 1e-06 and <= 1 s"),
        (
            MINIMAL.replace('kind = "tp-smc" }', 'kind = "tp-smc", lambda = [-1.8, 1.8, 0.8] }'),
            r"run\[0\].controller.lambda = \[-1.8, 1.8, 0.8\]: must be a list of 3 finite numbers in 1/s, each > 0 \(run 'TP-SMC'\)",
        ),
        (
            MINIMAL.replace('kind = "tp-smc" }', 'kind = "tp-pd", kp = [-1e5, 1e5, 2e7] }'),
            r"run\[0\].controller.kp = \[-100000.0, 100000.0, 20000000.0\]: must be a list of 3 finite numbers in N/m, each >= 0",
        ),
        (
            MINIMAL + "\n[move]\nstart = [0, 0, 0]\n",
            r"move.start = \[0, 0, 0\]: .* with the rope length l > 0",
        ),
        (
            'control_mode = "continuous"\ncontrol_period = 0.004\n' + MINIMAL,
            r"run\[0\]: control_period = 0.004 s is not allowed with control_mode = 'continuous' .*: remove one of them \(run 'TP-SMC'\)",
        ),
        (
            "control_period = 0.004\n" + MINIMAL.replace('kind = "tp-smc"', 'kind = "open-loop"'),
            r"run\[0\]: control_period = 0.004 is not allowed for an open-loop run",
        ),
        (
            MINIMAL.replace('label = "TP-SMC"', 'label = "TP-SMC"\ninitial_sway = [2.0, 0.0]'),
            r"run\[0\].initial_sway = \[2.0, 0.0\]: must be a list of 2 finite angles \[delta, theta\] in rad, each strictly between",
        ),
        ('figure = "../escaped_fig"\n' + MINIMAL, r"figure = '../escaped_fig': must be a plain file name"),
        ('ship_figure = "/tmp/x"\n' + MINIMAL, r"ship_figure = '/tmp/x': must be a plain file name"),
        (MINIMAL + "\n[ship]\nkind = [1]\n", r"ship.kind = \[1\]: must be one of 'none'"),
        (
            MINIMAL.replace('kind = "tp-smc"', "kind = [1]"),
            r"run\[0\].controller.kind = \[1\]: must be one of",
        ),
        (
            MINIMAL + "\n[[payload_force]]\nkind = {a = 1}\n",
            r"payload_force\[0\].kind = \{'a': 1\}: must be one of",
        ),
        (
            MINIMAL.replace('label = "TP-SMC"', 'label = ""'),
            r"run\[0\].label = '': must be a non-empty string",
        ),
        (
            MINIMAL.replace("dt = 0.002", "dt = 0.75"),
            r"run\[0\]: duration = 2.0 s is not a whole number of steps dt = 0.75 s",
        ),
        # Keys that used to be read and dropped (a new user's trial).
        (
            MINIMAL + '\n[ship]\nkind = "jonswap"\nhs = 1.0\ntp = 8.0\nrao_frequency_unit = "Hz"\n',
            r"ship.rao_frequency_unit = 'Hz' has no effect: it reads an rao_file, and this table has none",
        ),
        (
            MINIMAL + "\n[paper.NOPE]\nrmse_x = 0.1\n",
            r"paper.NOPE: no \[\[run\]\] has this label \(the runs: 'TP-SMC'\)",
        ),
    ],
)
def test_each_kind_of_bad_file_gives_its_message(tmp_path, content, pattern):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    with pytest.raises(ScenarioError, match=pattern) as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_move_keys_no_run_s_shaper_reads_are_warned_of(tmp_path):
    path = tmp_path / "unread.toml"
    path.write_text(MINIMAL + '\n[move]\nshaper = "zvd"\nei_tolerance = 0.1\n')
    with pytest.warns(
        UserWarning, match=r"move.ei_tolerance = 0.1 has no effect with shaper = 'zvd': only 'ei'"
    ):
        load_scenario(path)
    # The paper's Fig. 3 shares its damping and frequency between an unshaped run and a ZVD one.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_scenario(next(p for p in shipped_scenarios() if p.stem == "fig3_open_loop"))


def test_a_move_or_a_force_after_the_run_s_end_is_warned_of(tmp_path):
    path = tmp_path / "late.toml"
    path.write_text(
        MINIMAL
        + '\n[move]\nstart_time = 100.0\n\n[[payload_force]]\nkind = "step"\ntime = 2.0\nforce = [1, 0, 0]\n'
    )
    with pytest.warns(UserWarning) as caught:
        load_scenario(path)
    said = [str(w.message) for w in caught]
    assert any("the move starts at 100 s, at or after the run's end at 2 s" in m for m in said), said
    assert any(
        "the payload force's StepForce starts at 2 s, at or after the run's end at 2 s" in m for m in said
    )


def test_all_problems_are_reported_at_once(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("speed = 1\n" + MINIMAL.replace("dt = 0.002", "dt = 0") + "\n[plant]\nheight = -3.0\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert len(info.value.problems) == 3


def test_every_problem_names_the_file_key_value_and_run_at_once(tmp_path):
    # Item 7 of issue 13: four problems that used to pass loading, each on its own line.
    path = tmp_path / "bad.toml"
    path.write_text(
        'control_mode = "continuous"\ncontrol_period = 0.004\n'
        + MINIMAL.replace('kind = "tp-smc" }', 'kind = "tp-smc", lambda = [1.8, -1.8, 0.8] }')
        + '\n[[run]]\nlabel = "PD"\ncontroller = { kind = "tp-pd", kp = [1e5, -1e5, 2e7] }\n'
        + "\n[move]\nstart = [0, 0, 0]\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    problems = info.value.problems
    expected = [
        "run[0].controller.lambda = [1.8, -1.8, 0.8]",
        "run[1].controller.kp = [100000.0, -100000.0, 20000000.0]",
        "move.start = [0, 0, 0]",
        "run[0]: control_period = 0.004 s is not allowed with control_mode = 'continuous'",
    ]
    for text in expected:
        assert sum(text in p for p in problems) == 1, (text, problems)
    assert any("(run 'PD')" in p for p in problems) and any("(run 'TP-SMC')" in p for p in problems)
    assert all(line.startswith(f"  {path}: ") for line in str(info.value).splitlines()[1:])


def test_the_loader_reports_what_the_scenario_refuses_with_the_file_and_the_run(tmp_path, monkeypatch):
    # Scenario validates its own settings (duration, dt, steps, control) when built and raises
    # InvalidInputError: the loader must turn that into a problem naming the file and the run.
    import dataclasses

    from offshore_crane import config

    @dataclasses.dataclass(frozen=True)
    class Refusing(config.Scenario):
        def __post_init__(self):
            if self.duration > 100:
                raise oc.InvalidInputError(f"duration = {self.duration!r} s is too long (test)")

    monkeypatch.setattr(config, "Scenario", Refusing)
    path = tmp_path / "long.toml"
    path.write_text(MINIMAL.replace("duration = 2.0", "duration = 1e12").replace("dt = 0.002", "dt = 0.001"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == ["run[0]: duration = 1000000000000.0 s is too long (test) (run 'TP-SMC')"]
    assert f"{path}: run[0]: duration = 1000000000000.0 s is too long" in str(info.value)


def test_a_measured_record_too_short_for_the_run_is_found_while_loading(tmp_path):
    from offshore_crane import sea

    (tmp_path / "motion.csv").write_text(sea.EXAMPLE_FILE.read_text())
    path = tmp_path / "measured.toml"
    path.write_text(
        MINIMAL.replace("duration = 2.0", "duration = 118.0")
        + """
[ship]
kind = "measured"
file = "motion.csv"
heave = "heave_cm"
roll = "roll_deg"
pitch = "pitch_deg"
start_time = 5.0
"""
    )
    with pytest.raises(
        ScenarioError,
        match=r"run\[0\]: the measured record .* covers 0 to 120 s; asked for 5 to 123 s \(run 'TP-SMC'\)",
    ):
        load_scenario(path)


def test_sentinels_and_smoothing_of_a_measured_record_are_set_in_the_file(tmp_path):
    rows = "".join(f"{9990 + 0.1 * i:.1f},{-999.0 if i == 50 else 0.1},0.2,0.3\n" for i in range(200))
    (tmp_path / "motion.csv").write_text("time,heave,roll,pitch\n" + rows)
    path = tmp_path / "measured.toml"
    base = MINIMAL + '\n[ship]\nkind = "measured"\nfile = "motion.csv"\n'
    path.write_text(base)
    with pytest.raises(ScenarioError, match=r"line 52, column 'heave': -999.0 is a missing-data sentinel"):
        load_scenario(path)
    path.write_text(base + "sentinels = [-9999.0]\nsmoothing = 0.01\nmin_samples = 100\n")
    assert load_scenario(path).runs
    path.write_text(base + 'sentinels = "none"\nsmoothing = -1\nmin_samples = 2\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert [p.split(":")[0] for p in info.value.problems] == [
        "ship.sentinels = 'none'",
        "ship.smoothing = -1",
        "ship.min_samples = 2",
    ]


def test_missing_scenario_file_is_reported_by_the_cli(tmp_path, capsys):
    assert cli.main(["simulate", str(tmp_path / "nothing.toml")]) == 1
    assert "the scenario file does not exist" in capsys.readouterr().err


def test_a_measured_ship_motion_file_in_a_scenario(tmp_path):
    from offshore_crane import sea

    target = tmp_path / "motion.csv"
    target.write_text(sea.EXAMPLE_FILE.read_text())
    path = tmp_path / "measured.toml"
    path.write_text(
        MINIMAL
        + """
[ship]
kind = "measured"
file = "motion.csv"
heave = "heave_cm"
roll = "roll_deg"
pitch = "pitch_deg"
length_unit = "cm"
roll_positive = "port-down"
start_time = 5.0
"""
    )
    e = load_scenario(path)
    r = oc.simulate(e.runs[0][1])
    assert r.complete


@pytest.mark.parametrize(
    "command", ["swing", "reproduce", "simulate", "campaign", "robustness", "leaderboard", "tune"]
)
def test_help_says_what_each_command_does_with_an_example(command):
    result = subprocess.run(
        [sys.executable, "-m", "offshore_crane.cli", command, "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0
    assert (
        "example:" in result.stdout or "examples:" in result.stdout
    ) and "offshore-crane " + command in result.stdout


def test_swing_compares_the_periods_with_theory(capsys):
    assert cli.main(["swing", "--duration", "20", "--sway-deg", "2"]) == 0
    out = capsys.readouterr().out
    assert (
        "small-angle theory 6.3437 s" in out and "theory 2 pi sqrt(m_t l / (g (m_t + m_p))) = 3.0474 s" in out
    )
    periods = [
        float(line.split("period ")[1].split(" s")[0]) for line in out.splitlines() if "period " in line
    ]
    assert abs(periods[0] - 6.3437 * (1 + (2 * np.pi / 180) ** 2 / 16)) < 1e-3
    assert abs(periods[1] - 3.0474) < 2e-3


def test_ctrl_c_during_a_run_shows_what_was_computed_and_exits_130(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    toml = tmp_path / "long.toml"
    toml.write_text(
        'title = "long"\nduration = 30000.0\ndt = 0.001\n[[run]]\nlabel = "A"\ncontroller = { kind = "tp-smc" }\n'
    )
    code = (
        "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "from offshore_crane.cli import main\n"
        f"raise SystemExit(main(['simulate', {str(toml)!r}, '--out', {str(tmp_path / 'out')!r}]))"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(2.0)  # the run takes about 15 s
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert (
        "Traceback" not in err
        and "interrupted: 0 of the 1 runs shown had finished; no output was written" in err
    )
    assert "stopped at" in out and "RMSE (x), m" in out
    assert not list((tmp_path / "out").rglob("*.csv")) and not list((tmp_path / "out").rglob("*.mat"))


def test_simulate_takes_a_shipped_scenarios_name(tmp_path, capsys, monkeypatch):
    # As campaign NAME does: a name without a path or suffix is a shipped scenario, unless a
    # file of that name is in the working folder.
    monkeypatch.chdir(tmp_path)
    assert cli.main(["simulate", "tp_pd_printed_gains", "--out", str(tmp_path / "out")]) in (0, 2)
    assert (tmp_path / "out" / "tp_pd_printed_gains_metrics.json").is_file()
    capsys.readouterr()
    assert cli.main(["simulate", "no_such_scenario", "--out", str(tmp_path / "out2")]) != 0
    assert "no_such_scenario" in capsys.readouterr().err


def test_simulate_names_the_shipped_scenarios_and_a_campaign_files_command(tmp_path, capsys):
    assert cli.main(["simulate", "no_such_scenario", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert (
        "'no_such_scenario' is neither a file nor a shipped one; the shipped ones are fig3_open_loop" in err
    )
    campaign_file = tmp_path / "c.toml"
    campaign_file.write_text(MINIMAL + "[campaign]\nrepetitions = 1\n")
    assert cli.main(["simulate", str(campaign_file), "--out", str(tmp_path / "o")]) == 1
    assert (
        "this is a campaign file (it has a [campaign] table): run it with `offshore-crane campaign FILE`"
        in (capsys.readouterr().err)
    )
