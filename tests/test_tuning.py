"""The gain tuner: a known optimum, an improvement on real seas, held-out seas apart, and named
errors."""

import json
import math

import numpy as np
import pandas as pd
import pytest

import offshore_crane as oc
from offshore_crane import sea, tuning
from offshore_crane.cli import main
from offshore_crane.config import ScenarioError, load_scenario


def test_the_optimizer_finds_a_known_optimum():
    # A shifted quadratic bowl in 3 dimensions: the minimum is at (1.5, -2, 0.25).
    target = np.array([[1.5], [-2.0], [0.25]])
    best, value, history, population, stopped = tuning.minimize(
        lambda x: ((x - target) ** 2).sum(axis=0), [(-5, 5)] * 3, maxiter=80, popsize=10, progress=False
    )
    np.testing.assert_allclose(best, target[:, 0], atol=1e-6)  # DE gets to ~1e-9 here
    assert value < 1e-10 and len(history) == 80 and history == sorted(history, reverse=True)
    assert population == 30 and stopped == ""


def test_a_search_that_converges_early_says_so():
    # A flat objective: every candidate scores the same, and differential evolution stops at
    # its first generation; one gain at popsize 2 is still 5 candidates (scipy's least).
    m = tuning.minimize(lambda x: np.zeros(x.shape[1]), [(0.0, 1.0)], maxiter=50, popsize=2, progress=False)
    assert len(m.history) == 1 and m.population == 5
    assert m.stopped.startswith("every candidate of generation 1 scored the same"), m.stopped


def seas(seeds):
    return [
        oc.Scenario(
            duration=20.0,
            dt=2e-3,
            move=oc.Move(duration=8.0),
            ship=sea.ship_motion(
                sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=s, heading_deg=100, n_components=40)
            ),
        )
        for s in seeds
    ]


def test_tuning_improves_the_training_objective_and_reports_held_out_seas_apart():
    bounds = {"k1": (1.0, 60.0), "k2": (-60.0, -1.0), "boundary_layer": (0.002, 0.2)}
    r = tuning.tune(
        oc.TPSMC(),
        seas([1, 2, 3]),
        held_out=seas([11, 12]),
        gains=bounds,
        maxiter=4,
        popsize=4,
        progress=False,
    )
    assert r.train_tuned <= r.train_initial  # the initial gains are in the first population
    assert r.train_tuned == pytest.approx(r.history[-1], rel=1e-12)
    assert math.isfinite(r.held_out_initial) and math.isfinite(r.held_out_tuned)
    assert all(bounds[k][0] <= v <= bounds[k][1] for k, v in r.gains.items())
    assert r.controller.k1 == r.gains["k1"] and r.controller.switching_gain == oc.TPSMC().switching_gain
    # The objective is the documented weighted mean: recompute it for the tuned controller.
    results = oc.simulate_batch([s.replace(controller=r.controller, record_every=0) for s in seas([1, 2, 3])])
    assert tuning.objective_of(results, tuning.DEFAULT_WEIGHTS) == pytest.approx(r.train_tuned, rel=1e-12)


def test_initial_force_limits_hold_the_tuned_peaks_to_the_initial_ones_sea_by_sea():
    bounds = {"k1": (1.0, 60.0), "k2": (-60.0, -1.0), "boundary_layer": (0.002, 0.2)}
    train = seas([1, 2, 3])
    r = tuning.tune(
        oc.TPSMC(),
        train,
        gains=bounds,
        force_limits="initial",
        force_tolerance=0.01,
        maxiter=3,
        popsize=4,
        progress=False,
    )
    initial = [x.metrics() for x in oc.simulate_batch([s.replace(record_every=0) for s in train])]
    limits = [(m.max_fx * 1.01, m.max_fy * 1.01, m.max_fl * 1.01) for m in initial]
    tuned = oc.simulate_batch([s.replace(controller=r.controller, record_every=0) for s in train])
    # The reported objective is the one with these per-sea limits (so a violation would show).
    assert tuning.objective_of(tuned, tuning.DEFAULT_WEIGHTS, limits) == pytest.approx(
        r.train_tuned, rel=1e-12
    )
    assert r.train_tuned <= r.train_initial
    # A move without x travel in still water: the initial controller's peak fx is 0 N, a limit
    # any force exceeds (and not a division by zero).
    still = [oc.Scenario(duration=4.0, dt=2e-3, move=oc.Move(target=(0.0, 3.0, 9.0), duration=3.0))]
    r0 = tuning.tune(
        oc.TPSMC(), still, gains=bounds, force_limits="initial", maxiter=1, popsize=2, progress=False
    )
    assert math.isfinite(r0.train_tuned)
    with pytest.raises(oc.InvalidInputError, match="force_tolerance is given without force_limits"):
        tuning.tune(oc.TPSMC(), train, force_tolerance=0.1, maxiter=1, popsize=2, progress=False)
    with pytest.raises(oc.InvalidInputError, match="force_limits = 'peak'"):
        tuning.tune(oc.TPSMC(), train, force_limits="peak", maxiter=1, popsize=2, progress=False)
    with pytest.raises(oc.InvalidInputError, match="force_tolerance = -1"):
        tuning.tune(
            oc.TPSMC(),
            train,
            force_limits="initial",
            force_tolerance=-1,
            maxiter=1,
            popsize=2,
            progress=False,
        )


def test_force_limits_mix_the_initial_peaks_and_fixed_forces():
    bounds = {"switching_gain[2]": (500.0, 20000.0), "boundary_layer": (0.002, 0.2)}
    train = seas([1, 2])
    hoist = 2.5e5
    r = tuning.tune(
        oc.TPSMC(),
        train,
        gains=bounds,
        force_limits=["initial", "initial", hoist],
        maxiter=2,
        popsize=3,
        progress=False,
    )
    initial = [x.metrics() for x in oc.simulate_batch([s.replace(record_every=0) for s in train])]
    limits = [(m.max_fx, m.max_fy, hoist) for m in initial]
    tuned = oc.simulate_batch([s.replace(controller=r.controller, record_every=0) for s in train])
    assert tuning.objective_of(tuned, tuning.DEFAULT_WEIGHTS, limits) == pytest.approx(
        r.train_tuned, rel=1e-12
    )
    # And not the objective with the hoist held to its initial peak (which the default move's
    # hoist cannot hold to within 1 %: a test that could tell the two apart).
    own = [(m.max_fx, m.max_fy, m.max_fl * 0.99) for m in initial]
    assert tuning.objective_of(tuned, tuning.DEFAULT_WEIGHTS, own) != pytest.approx(r.train_tuned, rel=1e-6)
    for bad in (["initial", "peak", 1e5], [1e5, 1e5], ["initial", 0.5, 1e5]):
        with pytest.raises(
            oc.InvalidInputError, match=r"force_limits = .* is not allowed: must be 'initial'"
        ):
            tuning.tune(oc.TPSMC(), train, force_limits=bad, maxiter=1, popsize=2, progress=False)


def test_bounds_may_be_numpy_numbers():
    r = tuning.tune(
        oc.TPSMC(), seas([1]), gains={"k1": np.array([10.0, 30.0])}, maxiter=1, popsize=2, progress=False
    )
    assert 10.0 <= r.gains["k1"] <= 30.0 and r.population == 5


def test_gains_of_lists_are_set_by_index():
    c = tuning.with_gains(oc.TPSMC(), {"switching_gain[1]": 7000.0, "k1": 10.0})
    assert c.switching_gain == (5000.0, 7000.0, 3000.0) and c.k1 == 10.0


@pytest.mark.parametrize(
    "kw, pattern",
    [
        ({"gains": {"kp[0]": (1.0, 2.0)}}, r"TPSMC has no such gain; its gains are lambda_gains\[0\], "),
        (
            {"gains": {"kp[0]": (1.0, 2.0)}},
            r"boundary_layer \(lambda_gains is a scenario file's lambda: either is read\)$",
        ),
        ({"gains": {"switching_gain": (1.0, 2.0)}}, "name one, e.g. switching_gain\\[0\\]"),
        ({"gains": {"k1": (30.0, 10.0)}}, "low < high"),
        ({"gains": {"k1": (30.0, 40.0)}}, "k1 = 24.0 lies outside its bounds"),
        ({"gains": {"k1": (0.5,)}}, r"gains\['k1'\] = \(0.5,\) is not allowed: must be \(low, high\)"),
        (
            {"gains": {"k1": ("1", 30.0)}},
            r"gains\['k1'\] = \('1', 30.0\) is not allowed: must be \(low, high\)",
        ),
        # The [tune] table's ranges, from Python too.
        ({"maxiter": -1}, "maxiter = -1 is not allowed: must be an integer from 1 to 10000"),
        ({"maxiter": 1.5}, "maxiter = 1.5 is not allowed: must be an integer"),
        ({"popsize": 1}, "popsize = 1 is not allowed: must be an integer from 2 to 1000"),
        ({"seed": -3}, "seed = -3 is not allowed: must be an integer from 0"),
    ],
)
def test_bad_tuning_requests_are_named(kw, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        tuning.tune(oc.TPSMC(), seas([1]), **({"maxiter": 1, "popsize": 2, "progress": False} | kw))


TUNING = """
duration = 20.0
dt = 0.002
[move]
duration = 8.0
[ship]
kind = "sea-state"
code = 3
n_components = 40
[[run]]
label = "TP-SMC"
controller = { kind = "tp-smc" }
[tune]
seed = 3
train_seeds = 2
held_out_seeds = 1
maxiter = 2
popsize = 3
gains = { k1 = [1.0, 60.0], boundary_layer = [0.002, 0.2] }
"""


def test_the_tune_command(tmp_path, capsys):
    path = tmp_path / "t.toml"
    path.write_text(TUNING)
    t = tuning.load_tuning(path)
    assert len(t.train) == 2 and len(t.held_out) == 1
    assert t.train[0].ship.coefficients.tolist() != t.held_out[0].ship.coefficients.tolist()  # other seas
    assert main(["tune", str(path)]) == 0
    out = capsys.readouterr().out
    assert "absolute objective on the training seas" in out
    assert "held-out seas" in out
    assert "k1 = " in out
    # The file's objective reaches the search: the relative one starts at 0 on every set.
    path.write_text(TUNING.replace("[tune]", '[tune]\nobjective = "relative"'))
    assert main(["tune", str(path)]) == 0
    out = capsys.readouterr().out
    assert "relative objective on the training seas: 0 -> " in out
    assert "objective on the held-out seas: 0 -> " in out


ENVELOPE = """
held_out_conditions = 3
[tune.conditions]
"ship.heading_deg" = { low = 90.0, high = 180.0 }
"move.target[2]" = { low = 4.0, high = 16.0 }
"plant.height" = [10.0, 12.0]
"plant.trolley_mass" = [6000.0, 6500.0, 7000.0]
"""


def with_target(text):
    """A tuning file whose move names its target (an axis sets its rope length)."""
    return text.replace("[move]\n", "[move]\ntarget = [5.0, 10.0, 8.0]\n")


def test_tuning_over_an_envelope_draws_training_and_held_out_conditions_apart(tmp_path, capsys):
    path = tmp_path / "t.toml"
    path.write_text(with_target(TUNING.replace("held_out_seeds = 1", "held_out_seeds = 3")) + ENVELOPE)
    t = tuning.load_tuning(path)
    assert (len(t.train), len(t.held_out), len(t.held_out_conditions)) == (2, 3, 3)

    def condition(s):
        (heading,) = np.unique(np.degrees(s.ship.waves.direction))  # a long-crested sea
        return (float(heading), s.move.target[2])

    # A list is a choice, each taken in turn on its own.
    assert [s.plant.height for s in t.train] == [10.0, 12.0]
    assert [s.plant.height for s in t.held_out_conditions] == [10.0, 12.0, 10.0]
    assert [s.plant.trolley_mass for s in t.held_out_conditions] == [6000.0, 6500.0, 7000.0]
    train = [condition(s) for s in t.train]
    # A Latin hypercube of 2 points: one in each half of every range.
    assert sorted(h > 135.0 for h, _ in train) == [False, True]
    assert sorted(r > 10.0 for _, r in train) == [False, True]
    # Held-out seas in the training conditions (j mod 2), on other seas.
    assert [condition(s) for s in t.held_out] == [train[0], train[1], train[0]]
    seas = [s.ship.waves.phase.tobytes() for s in (*t.train, *t.held_out, *t.held_out_conditions)]
    assert len(set(seas)) == len(seas)
    unseen = [condition(s) for s in t.held_out_conditions]
    assert not set(unseen) & set(train)
    assert all(90.0 <= h <= 180.0 and 4.0 <= r <= 16.0 for h, r in unseen)
    assert main(["tune", str(path), "--out", str(tmp_path / "o")]) == 0
    assert "objective in the held-out conditions" in capsys.readouterr().out
    objective = json.loads((tmp_path / "o" / "result.json").read_text())["objective"]
    assert math.isfinite(objective["held_out_conditions_initial"])
    assert math.isfinite(objective["held_out_conditions_tuned"])


@pytest.mark.parametrize(
    "change, pattern",
    [
        (
            ("", '"ship.hz" = { low = 1.0, high = 2.0 }'),
            "tune.conditions.'ship.hz'",
        ),
        (("held_out_conditions = 3", "held_out_conditions = -1"), "tune.held_out_conditions = -1"),
        (
            ("", '"controller.model.payload_mass" = { low = 19000.0, high = 21000.0 }'),
            r"tune.conditions.'controller.model.payload_mass': the search gives every run its candidate",
        ),
        (
            (
                '"move.target[2]" = { low = 4.0, high = 16.0 }',
                '"move.target[2]" = { low = 16.0, high = 4.0 }',
            ),
            "must be finite numbers with low < high",
        ),
        (
            (
                '"move.target[2]" = { low = 4.0, high = 16.0 }',
                '"move.target[2]" = { low = -4.0, high = 16.0 }',
            ),
            r"tune.conditions.'move.target\[2\]'.low = -4.0: ",
        ),
    ],
)
def test_bad_envelopes_are_named(tmp_path, change, pattern):
    path = tmp_path / "t.toml"
    envelope = ENVELOPE + change[1] + "\n" if change[0] == "" else ENVELOPE.replace(*change)
    path.write_text(with_target(TUNING) + envelope)
    with pytest.raises(ScenarioError, match=pattern) as e:
        tuning.load_tuning(path)
    assert str(path) in str(e.value)


def test_held_out_conditions_need_ranges(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text(TUNING + "held_out_conditions = 2\n")
    with pytest.raises(ScenarioError, match=r"needs a \[tune\.conditions\] table"):
        tuning.load_tuning(path)


@pytest.mark.parametrize(
    "change, pattern",
    [
        (("maxiter = 2", "maxiter = 0"), "tune.maxiter = 0: must be an integer from 1"),
        (("seed = 3", "sed = 3"), "unknown key 'tune.sed'"),
        (('kind = "sea-state"', 'kind = "none"'), "needs a random sea"),
        (
            ("gains = { k1 = [1.0, 60.0], boundary_layer = [0.002, 0.2] }", "gains = { k1 = [30.0, 60.0] }"),
            "must be a range low < high that holds the controller.s k1 = 24.0",
        ),
        (("[tune]", "[tune]\nweights = { rmse = 1.0 }"), "unknown key 'tune.weights.rmse'; allowed here: "),
        (("[tune]", "[tune]\nweights = { rmse_x = -1.0 }"), r"tune.weights.rmse_x = -1.0: must be >= 0"),
        (
            ('kind = "sea-state"', 'kind = "sea-state"\nseed = 5'),
            r"ship.seed = 5: a tuning file's seas are drawn",
        ),
        (("[tune]", "[tune]\nweights = { rmse_x = 0.0 }"), "every weight is 0, so every candidate scores 0"),
    ],
)
def test_bad_tuning_files_are_named(tmp_path, change, pattern):
    path = tmp_path / "t.toml"
    path.write_text(TUNING.replace(*change))
    with pytest.raises(ScenarioError, match=pattern) as e:
        tuning.load_tuning(path)
    assert str(path) in str(e.value)


def test_tune_out_writes_the_snippet_and_history_and_resumes_to_the_bit(tmp_path, capsys, monkeypatch):
    import offshore_crane.io.files as files

    path = tmp_path / "t.toml"
    path.write_text(TUNING)
    assert main(["tune", str(path), "--out", str(tmp_path / "whole")]) == 0
    whole = json.loads((tmp_path / "whole" / "result.json").read_text())
    history = (tmp_path / "whole" / "history.csv").read_text().splitlines()
    assert history[0] == "generation,best_objective" and len(history) == 1 + 2  # maxiter = 2
    # The snippet's keys are the scenario file's own, and it loads as a [[run]] of one.
    snippet = (tmp_path / "whole" / "tuned.toml").read_text()
    assert "lambda = [" in snippet and "lambda_gains" not in snippet
    base = TUNING[: TUNING.index("[[run]]")]
    (tmp_path / "tuned_run.toml").write_text(base + snippet)
    tuned = load_scenario(tmp_path / "tuned_run.toml").runs[0][1].controller
    assert tuned.k1 == whole["gains"]["k1"] and tuned.boundary_layer == whole["gains"]["boundary_layer"]

    # Interrupted after its first generation's checkpoint, then resumed: the same result, to the bit.
    real = files.write_atomic

    def interrupt_after_checkpoint(root, name, write, context=""):
        out = real(root, name, write, context)
        if name == "checkpoint.json":
            raise KeyboardInterrupt
        return out

    monkeypatch.setattr(files, "write_atomic", interrupt_after_checkpoint)
    assert main(["tune", str(path), "--out", str(tmp_path / "cut")]) == 130
    monkeypatch.setattr(files, "write_atomic", real)
    assert json.loads((tmp_path / "cut" / "checkpoint.json").read_text())["generation"] == 1
    capsys.readouterr()
    assert main(["tune", str(path), "--out", str(tmp_path / "cut"), "--resume"]) == 0
    assert "from generation 1 stored in" in capsys.readouterr().out
    resumed = json.loads((tmp_path / "cut" / "result.json").read_text())
    assert resumed["gains"] == whole["gains"]
    # The first generation was replayed from the checkpoint, not run again.
    assert resumed["runs"] < whole["runs"]
    assert (tmp_path / "cut" / "tuned.toml").read_text() == snippet


def test_tune_resume_says_what_is_missing(tmp_path, capsys):
    path = tmp_path / "t.toml"
    path.write_text(TUNING)
    assert main(["tune", str(path), "--resume"]) == 1
    assert "--resume continues the search stored in --out DIR" in capsys.readouterr().err
    assert main(["tune", str(path), "--out", str(tmp_path / "none"), "--resume"]) == 1
    assert "checkpoint.json does not exist" in capsys.readouterr().err
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "checkpoint.json").write_text(
        json.dumps({"tuning_file_sha256": "0", "generation": 1, "evaluations": [], "history": []})
    )
    assert main(["tune", str(path), "--out", str(tmp_path / "other"), "--resume"]) == 1
    assert "the search of another tuning file" in capsys.readouterr().err


def test_a_tuning_file_reports_every_problem_at_once(tmp_path):
    # The [tune] table is read by the same schema reader as scenario and campaign files: every
    # bad key is listed, each with its value and what is allowed, and nothing runs.
    path = tmp_path / "t.toml"
    bad = TUNING.replace("maxiter = 2", "maxiter = 0\nforce_tolerance = -1\nforce_limits = [1.0, 2.0]")
    path.write_text(bad.replace("k1 = [1.0, 60.0]", "k1 = 5").replace("seed = 3", "sed = 3"))
    with pytest.raises(ScenarioError) as e:
        tuning.load_tuning(path)
    problems = e.value.problems
    assert len(problems) == 5, problems
    for expected in (
        "tune.maxiter = 0: must be an integer from 1 to 10000",
        "tune.force_tolerance = -1: must be >= 0",
        "tune.force_limits = [1.0, 2.0]: must be 'initial' (the initial controller's peaks, sea by sea), or 3 limits",
        "tune.gains.k1 = 5: must be [low, high]",
        "unknown key 'tune.sed'",
    ):
        assert any(p.startswith(expected) for p in problems), (expected, problems)


def test_the_shipped_sea_state_4_tuning_file_reads_and_contains_the_preset():

    t = tuning.load_tuning(tuning.TUNING_DIR / "tune_sea_state_4.toml")
    assert (len(t.train), len(t.held_out)) == (12, 16)
    preset = oc.TPSMC.sea_state_4()
    for key, (lo, hi) in t.options["gains"].items():
        assert lo <= tuning._get(preset, key) <= hi, key
    # Training and held-out seas are 28 different seas.
    seeds = [s.ship.waves.phase[0] for s in t.train + t.held_out]
    assert len(set(seeds)) == 28


def test_the_shipped_envelope_tuning_file_reads_and_contains_the_preset():
    t = tuning.load_tuning(tuning.TUNING_DIR / "tune_envelope.toml")
    assert (len(t.train), len(t.held_out), len(t.held_out_conditions)) == (24, 24, 24)
    preset = oc.TPSMC.preset("envelope")
    for key, (lo, hi) in t.options["gains"].items():
        assert lo <= tuning._get(preset, key) <= hi, key
    # The search starts from Table 2 with the hoist's K above the weight a 5 % belief misses.
    assert t.controller.switching_gain == (5000.0, 9000.0, 12000.0)
    assert t.options["gains"]["switching_gain[2]"][0] > (21053.0 - 20000.0) * 9.81
    # The conditions span the leaderboard's payload beliefs as plants off the law's 20 t model.
    masses = [s.plant.payload_mass for s in t.train + t.held_out_conditions]
    assert min(masses) >= 19048.0
    assert max(masses) <= 21053.0
    assert {s.controller.model.payload_mass for s in t.train} == {20000.0}


def test_the_shipped_second_envelope_search_refines_the_first_ones_result_on_the_same_seas():
    first = tuning.load_tuning(tuning.TUNING_DIR / "tune_envelope.toml")
    second = tuning.load_tuning(tuning.TUNING_DIR / "tune_envelope_relative.toml")
    assert second.options["objective"] == "relative"
    assert second.options["force_tolerance"] == 0.05
    # Its start is the first search's rounded result; the hoist's gains and mu are not searched
    # and stay the preset's.
    start, preset = second.controller, oc.TPSMC.preset("envelope")
    assert (start.lambda_gains, start.k1, start.k2) == ((0.891, 0.628, 2.91), 15.2, -19.3)
    assert (start.lambda_gains[2], start.switching_gain, start.boundary_layer) == (
        preset.lambda_gains[2],
        preset.switching_gain,
        preset.boundary_layer,
    )
    assert set(second.options["gains"]) == {"lambda_gains[0]", "lambda_gains[1]", "k1", "k2"}
    for key, (lo, hi) in second.options["gains"].items():
        assert lo <= tuning._get(preset, key) <= hi, key
    # The same conditions and seas as the first search's.
    for a, b in zip(
        first.train + first.held_out + first.held_out_conditions,
        second.train + second.held_out + second.held_out_conditions,
        strict=True,
    ):
        assert a.ship.waves.phase.tolist() == b.ship.waves.phase.tolist()
        assert a.plant == b.plant


def test_tune_reads_the_scenario_files_gain_keys_and_checks_both_ends_first(tmp_path, capsys):
    path = tmp_path / "t.toml"
    # lambda[0] is the scenario file's key (lambda_gains[0] the dataclass's): both are read.
    path.write_text(TUNING.replace("boundary_layer = [0.002, 0.2]", "'lambda[0]' = [0.5, 2.0]"))
    t = tuning.load_tuning(path)
    assert set(t.options["gains"]) == {"k1", "lambda[0]"}
    # A range whose end the law refuses is named before anything runs, with the file.
    path.write_text(TUNING.replace("boundary_layer = [0.002, 0.2]", "boundary_layer = [0.0, 0.2]"))
    with pytest.raises(
        ScenarioError, match=r"tune.gains.boundary_layer = \[0, 0.2\]: boundary_layer = 0 is not a valid"
    ):
        tuning.load_tuning(path)


def test_tune_refuses_a_folder_with_a_search_unless_resumed_and_resumes_with_more_generations(
    tmp_path, capsys
):
    path = tmp_path / "t.toml"
    path.write_text(TUNING)
    out = tmp_path / "out"
    assert main(["tune", str(path), "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["tune", str(path), "--out", str(out)]) == 1
    assert "holds a search already (checkpoint.json): add --resume" in capsys.readouterr().err
    # More generations: the stored two are replayed, the third computed.
    path.write_text(TUNING.replace("maxiter = 2", "maxiter = 3"))
    assert main(["tune", str(path), "--out", str(out), "--resume"]) == 0
    assert json.loads((out / "checkpoint.json").read_text())["generation"] == 3
    # Fewer generations than were run would hand back an earlier best as this search's: refused.
    capsys.readouterr()
    path.write_text(TUNING.replace("maxiter = 2", "maxiter = 1"))
    assert main(["tune", str(path), "--out", str(out), "--resume"]) == 1
    assert "has run 3 generations and maxiter = 1 asks for fewer" in capsys.readouterr().err
    # The file gives no weights: result.json names those it was scored with.
    result = json.loads((out / "result.json").read_text())
    written = result["options"]["weights"]
    assert written == tuning.effective_weights(None, "absolute") == tuning.DEFAULT_WEIGHTS
    # How long the search ran and how wide it was, not only what it was asked for.
    assert result["generations"] == len(pd.read_csv(out / "history.csv")) and result["population"] >= 5


def test_the_mpc_is_tuned_within_its_ranges():
    """The MPC's cost weights have search ranges; one short search keeps every gain inside them and
    the training objective no worse than the preset's (the preset is in the first population)."""
    bounds = tuning.DEFAULT_BOUNDS[oc.MPC]
    r = tuning.tune(oc.MPC(), seas([1]), maxiter=2, popsize=2, progress=False)
    assert r.train_tuned <= r.train_initial
    assert set(r.gains) == set(bounds)
    assert all(bounds[k][0] <= v <= bounds[k][1] for k, v in r.gains.items())


class _Metrics:
    def __init__(self, **values):
        self.__dict__.update({"max_fx": 0.0, "max_fy": 0.0, "max_fl": 0.0} | values)


class _Run:
    """A stand-in for a run result: whether it completed, and its metrics."""

    def __init__(self, complete=True, **values):
        self.complete = complete
        self._metrics = _Metrics(**values)

    def metrics(self):
        return self._metrics


def test_the_relative_objective_counts_a_mild_sea_as_much_as_a_rough_one():
    w = {"rmse_after_arrival_y": 1.0, "residual_lateral_sway": 1.0}
    start = [
        _Run(rmse_after_arrival_y=0.01, residual_lateral_sway=0.001),  # a mild sea
        _Run(rmse_after_arrival_y=1.0, residual_lateral_sway=0.1),
    ]  # a rough one
    # A candidate twice as bad in the mild sea and half as bad in the rough one, on both metrics.
    mixed = [
        _Run(rmse_after_arrival_y=0.02, residual_lateral_sway=0.002),
        _Run(rmse_after_arrival_y=0.5, residual_lateral_sway=0.05),
    ]
    assert tuning.relative_objective_of(mixed, start, w) == pytest.approx(0.0, abs=1e-15)
    # The absolute objective calls it half as bad, (0.022 + 0.55) / 2 against (0.011 + 1.1) / 2:
    # the rough sea's metres lead it.
    assert tuning.objective_of(mixed, w) == pytest.approx(0.286, rel=1e-14)
    assert tuning.objective_of(start, w) == pytest.approx(0.5555, rel=1e-14)
    # Every metric twice the start's in every sea: the weighted mean of the logs, log 2, whatever
    # the weights' scale.
    worse = [
        _Run(
            rmse_after_arrival_y=2 * r.metrics().rmse_after_arrival_y,
            residual_lateral_sway=2 * r.metrics().residual_lateral_sway,
        )
        for r in start
    ]
    assert tuning.relative_objective_of(worse, start, w) == pytest.approx(math.log(2), rel=1e-14)
    heavy = {"rmse_after_arrival_y": 3.0, "residual_lateral_sway": 1.0}
    assert tuning.relative_objective_of(worse, start, heavy) == pytest.approx(math.log(2), rel=1e-14)
    # Worse in y alone: 3/4 of log 2 with y weighted 3 to 1.
    y_worse = [
        _Run(
            rmse_after_arrival_y=2 * r.metrics().rmse_after_arrival_y,
            residual_lateral_sway=r.metrics().residual_lateral_sway,
        )
        for r in start
    ]
    assert tuning.relative_objective_of(y_worse, start, heavy) == pytest.approx(0.75 * math.log(2), rel=1e-14)
    assert tuning.relative_objective_of(start, start, w) == 0.0


def test_the_relative_objective_floors_metrics_near_zero_and_prices_failures():
    w = {"rmse_after_arrival_l": 1.0}
    # The median of the start's is 1e-2: its floor is 1e-4, under which nothing is a ratio.
    start = [
        _Run(rmse_after_arrival_l=1e-9),
        _Run(rmse_after_arrival_l=1e-2),
        _Run(rmse_after_arrival_l=3e-2),
    ]
    tiny = [
        _Run(rmse_after_arrival_l=1e-12),
        _Run(rmse_after_arrival_l=1e-2),
        _Run(rmse_after_arrival_l=3e-2),
    ]
    assert tuning.relative_objective_of(tiny, start, w) == 0.0  # both under the floor
    grown = [
        _Run(rmse_after_arrival_l=1e-3),
        _Run(rmse_after_arrival_l=1e-2),
        _Run(rmse_after_arrival_l=3e-2),
    ]
    assert tuning.relative_objective_of(grown, start, w) == pytest.approx(math.log(10) / 3, rel=1e-14)
    # A run that fails, or has a NaN metric, costs PENALTY whatever the weights' scale; where the
    # start failed, its median stands in.
    failed = [_Run(complete=False), *start[1:]]
    assert tuning.relative_objective_of(failed, start, w) == pytest.approx(tuning.PENALTY / 3, rel=1e-14)
    doubled = {"rmse_after_arrival_l": 2.0}
    assert tuning.relative_objective_of(failed, start, doubled) == pytest.approx(
        tuning.PENALTY / 3, rel=1e-14
    )
    not_a_number = [_Run(rmse_after_arrival_l=math.nan), *start[1:]]
    assert tuning.relative_objective_of(not_a_number, start, w) == pytest.approx(
        tuning.PENALTY / 3, rel=1e-14
    )
    # A NaN in the start's own run: its median stands in, as for a failed one.
    start_nan = [_Run(rmse_after_arrival_l=math.nan), *start[1:]]
    assert tuning.relative_objective_of([_Run(rmse_after_arrival_l=2e-2), *start[1:]], start_nan, w) == 0.0
    start_failed = [_Run(complete=False), *start[1:]]
    at_median = [_Run(rmse_after_arrival_l=2e-2), *start[1:]]  # the median of the two that completed
    assert tuning.relative_objective_of(at_median, start_failed, w) == pytest.approx(0.0, abs=1e-15)
    # The peak force beyond a limit is priced as the absolute objective prices it.
    limits = [(1.0, 1.0, 1.0)] * 3
    pushing = [_Run(rmse_after_arrival_l=1e-2, max_fx=1.5), *start[1:]]
    assert tuning.relative_objective_of(pushing, start, w, limits) == pytest.approx(
        (math.log(1e-2 / 1e-4) + tuning.PENALTY * 0.5) / 3, rel=1e-14
    )
    assert tuning.relative_objective_of(pushing, start, doubled, limits) == pytest.approx(
        (math.log(1e-2 / 1e-4) + tuning.PENALTY * 0.5) / 3, rel=1e-14
    )


def test_the_relative_objective_refuses_what_it_cannot_weigh():
    start = [_Run(rmse_after_arrival_l=0.0), _Run(rmse_after_arrival_l=0.0)]
    with pytest.raises(
        oc.InvalidInputError, match="cannot weigh rmse_after_arrival_l: the initial controller's median"
    ):
        tuning.relative_objective_of(start, start, {"rmse_after_arrival_l": 1.0})
    with pytest.raises(oc.InvalidInputError, match="1 runs against 2 initial ones: must be paired"):
        tuning.relative_objective_of(start[:1], start, {"rmse_after_arrival_l": 1.0})
    with pytest.raises(oc.InvalidInputError, match="objective = 'best' is not allowed: must be one of"):
        tuning.tune(oc.TPSMC(), seas([1]), maxiter=1, popsize=2, progress=False, objective="best")
    done = [_Run(rmse_after_arrival_l=1.0)]
    for weights, pattern in [
        (
            {"rmse_after_arrival_l": -1.0},
            r"weights\['rmse_after_arrival_l'\] = -1.0 is not allowed .* above 0",
        ),
        ({"rmse_after_arrival_l": 0.0}, r"weights\['rmse_after_arrival_l'\] = 0.0 is not allowed"),
        ({}, "give at least one metric"),
    ]:
        with pytest.raises(oc.InvalidInputError, match=pattern):
            tuning.relative_objective_of(done, done, weights)
    with pytest.raises(oc.InvalidInputError, match="completed none of its 1 runs"):
        tuning.relative_objective_of(done, [_Run(complete=False)], {"rmse_after_arrival_l": 1.0})


def test_a_relative_search_refuses_a_set_it_cannot_weigh_before_it_starts(monkeypatch):
    # The held-out sea is shorter than the move: no metric after arrival, its median NaN. The
    # refusal names the set and comes before any candidate runs.
    short = [s.replace(duration=5.0) for s in seas([11])]
    calls = []
    monkeypatch.setattr(tuning, "minimize", lambda *a, **k: calls.append(1))
    with pytest.raises(oc.InvalidInputError, match="over the held-out seas is nan"):
        tuning.tune(
            oc.TPSMC(),
            seas([1]),
            held_out=short,
            gains={"k1": (1.0, 60.0)},
            maxiter=1,
            popsize=2,
            progress=False,
            objective="relative",
        )
    assert calls == []


def test_a_relative_search_starts_at_zero_and_its_file_key_is_checked(tmp_path):
    bounds = {"k1": (1.0, 60.0), "boundary_layer": (0.002, 0.2)}
    r = tuning.tune(
        oc.TPSMC(),
        seas([1, 2]),
        held_out=seas([11]),
        gains=bounds,
        maxiter=2,
        popsize=3,
        progress=False,
        objective="relative",
    )
    assert r.train_initial == 0.0  # the start against itself
    assert r.held_out_initial == 0.0
    # The default weights are 1 on each default metric: the tuned result recomputed so.
    results = oc.simulate_batch([s.replace(controller=r.controller, record_every=0) for s in seas([1, 2])])
    start = oc.simulate_batch([s.replace(controller=oc.TPSMC(), record_every=0) for s in seas([1, 2])])
    ones = dict.fromkeys(tuning.DEFAULT_WEIGHTS, 1.0)
    assert tuning.relative_objective_of(results, start, ones) == pytest.approx(
        r.train_tuned, rel=1e-12, abs=1e-12
    )
    path = tmp_path / "t.toml"
    path.write_text(TUNING.replace("[tune]", '[tune]\nobjective = "relative"'))
    assert tuning.load_tuning(path).options["objective"] == "relative"
    path.write_text(TUNING.replace("[tune]", "[tune]\nobjective = 1"))
    with pytest.raises(
        ScenarioError, match=r"tune\.objective = 1: must be a string, one of 'absolute', 'relative'"
    ):
        tuning.load_tuning(path)
    path.write_text(TUNING.replace("[tune]", '[tune]\nobjective = "ratio"'))
    with pytest.raises(
        ScenarioError, match=r"tune\.objective = 'ratio': must be one of 'absolute', 'relative'"
    ):
        tuning.load_tuning(path)


def test_weights_are_checked_before_any_run_and_a_round_off_metric_is_not_a_ratio(tmp_path):
    for weights, pattern in [
        ({"rmse_z": 1.0}, r"weights\['rmse_z'\] is not allowed: not a metric; the metrics are rmse_x, "),
        ({"rmse_x": "1"}, r"weights\['rmse_x'\] = '1' is not allowed: must be a finite number"),
        (
            {"rmse_x": -1.0},
            r"weights\['rmse_x'\] = -1.0 is not allowed: must be >= 0 \(every metric is smaller",
        ),
        ({"rmse_x": 0.0}, r"no weight is above 0, so every candidate scores 0"),
        ({}, r"weights = \{\} is not allowed: no weight is above 0"),
    ]:
        with pytest.raises(oc.InvalidInputError, match=pattern):
            tuning.tune(oc.TPSMC(), seas([1]), maxiter=1, popsize=2, progress=False, weights=weights)
    # numpy's numbers are numbers.
    tuning.check_weights({"rmse_x": np.float32(1.0), "rmse_y": np.int64(2)}, "relative")
    # A force the move never asks for is round-off (1e-12 N), below a force's resolution of 1 mN.
    still = [_Run(max_fx=1.6e-12), _Run(max_fx=1.7e-12)]
    with pytest.raises(
        oc.InvalidInputError, match=r"median of it over the set is 1.65e-12 \(must be above 0.001 N"
    ):
        tuning.relative_reference(still, {"max_fx": 1.0})
    # A file's non-positive relative weight is one of its problems, reported with the others.
    path = tmp_path / "t.toml"
    path.write_text(
        TUNING.replace("[tune]", '[tune]\nobjective = "relative"\nweights = { rmse_x = -1.0 }').replace(
            "maxiter = 2", "maxiter = 0"
        )
    )
    with pytest.raises(ScenarioError, match=r"tune\.weights\.rmse_x = -1\.0: must be above 0") as e:
        tuning.load_tuning(path)
    assert "tune.maxiter = 0" in str(e.value)


def test_a_search_resumes_only_with_the_objective_and_weights_it_was_stored_with():
    def search(**kw):
        return tuning.tune(
            oc.TPSMC(), seas([1]), gains={"k1": (1.0, 60.0)}, maxiter=1, popsize=2, progress=False, **kw
        )

    stored = []
    search(objective="relative", checkpoint=stored.append)
    state = stored[-1]
    assert state["objective"] == "relative"
    assert state["weights"] == dict.fromkeys(tuning.DEFAULT_WEIGHTS, 1.0)
    with pytest.raises(
        oc.InvalidInputError, match="the checkpoint's objective = 'relative' is not this search's 'absolute'"
    ):
        search(resume=state)
    with pytest.raises(oc.InvalidInputError, match="the checkpoint's weights = "):
        search(objective="relative", weights={"rmse_x": 1.0}, resume=state)
    again = search(objective="relative", resume=state)
    assert again.history == tuple(state["history"])
