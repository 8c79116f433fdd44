"""A run is the same bits on every CPU: the numbers that decide it come from the core's libm
(offshore_crane.portable), not from numpy's CPU-dispatched kernels.

The proof runs the regression pin (``reproduce --quick``) and a script that builds every other
kind of run input in subprocesses under three of numpy's dispatch levels: everything this CPU
has, AVX-512 disabled (numpy's X86_V4 group), and AVX2 with FMA disabled too (X86_V3, leaving
the SSE4.2 baseline), and requires identical bits. Before offshore_crane.portable, the pin's
metrics differed between them by up to 1.1e-13 relative.
"""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.linalg import solveh_banded

from campaign_files import campaign_text
from offshore_crane import _core, portable

# numpy's names for its dispatch groups (numpy >= 2.4): X86_V4 is AVX-512 (F, CD, VL, BW, DQ),
# X86_V3 AVX2 with FMA3; the baseline X86_V2 cannot be disabled.
DISPATCH_LEVELS = {"all": None, "no AVX-512": "X86_V4", "no AVX2, no AVX-512": "X86_V3 X86_V4"}


def _environment(disabled):
    env = dict(os.environ)
    env.pop("NPY_DISABLE_CPU_FEATURES", None)
    if disabled is not None:
        env["NPY_DISABLE_CPU_FEATURES"] = disabled
    return env


def _folder(level):
    return level.replace(",", "").replace(" ", "_")


def _run_everywhere(argv, cwd):
    """Starts the command ``argv(level)`` under each dispatch level at once (CI has 2 cores);
    returns what each printed."""
    for level in DISPATCH_LEVELS:
        (cwd / _folder(level)).mkdir(exist_ok=True)
    processes = {
        level: subprocess.Popen(
            argv(level),
            cwd=cwd,
            env=_environment(disabled),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for level, disabled in DISPATCH_LEVELS.items()
    }
    out = {}
    for level, p in processes.items():
        stdout, stderr = p.communicate(timeout=900)
        assert p.returncode == 0, (level, stderr[-3000:])
        out[level] = stdout
    return out


def test_numpy_dispatch_is_really_changed_by_the_environment():
    # Without this the comparisons below could pass by comparing one configuration with itself.
    probe = "from numpy._core._multiarray_umath import __cpu_features__ as f; print(f['X86_V3'], f['X86_V4'])"
    got = {
        level: subprocess.run(
            [sys.executable, "-c", probe], env=_environment(d), capture_output=True, text=True, check=True
        ).stdout.split()
        for level, d in DISPATCH_LEVELS.items()
    }
    assert got["all"][0] == "True", (
        "this CPU has no AVX2: the comparison below would compare the baseline with itself"
    )
    assert got["no AVX2, no AVX-512"] == ["False", "False"]
    assert got["no AVX-512"][1] == "False"


def test_the_pin_is_the_same_bits_under_every_numpy_dispatch(tmp_path):
    _run_everywhere(
        lambda level: [
            sys.executable,
            "-m",
            "offshore_crane.cli",
            "reproduce",
            "--quick",
            "--out",
            str(tmp_path / _folder(level)),
        ],
        tmp_path,
    )

    def runs(level):
        # Every experiment's runs (metrics, status, final time and state), without the seconds.
        metrics = json.loads((tmp_path / _folder(level) / "metrics.json").read_text())
        return {name: e["runs"] for name, e in metrics.items()}

    reference = runs("all")
    assert sum(len(r) for r in reference.values()) == 19
    for level in DISPATCH_LEVELS:
        # JSON keeps a float's shortest repr, which reads back to the same bits: == is bitwise.
        assert runs(level) == reference, level


# Every other kind of input that decides a run, hashed: spread seas, an RAO table read from a
# file, a ship at speed, wind gusts, a damped shaper, a log-uniform campaign design, a measured
# record's splines; then the runs they feed.
INPUTS_SCRIPT = textwrap.dedent(
    """
    import hashlib, json, sys
    from pathlib import Path
    import numpy as np
    import offshore_crane as oc
    from offshore_crane import campaign, forces, sea, trajectory

    def h(*arrays):
        d = hashlib.sha256()
        for a in arrays:
            d.update(np.ascontiguousarray(np.asarray(a)).tobytes())
        return d.hexdigest()[:16]

    folder = Path(sys.argv[1])
    out = {}
    spread = sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=3, heading_deg=100, spreading=4)
    out["spread waves"] = h(spread.omega, spread.amplitude, spread.phase, spread.direction)
    moving = sea.ship_motion(spread, forward_speed=2.5)
    out["ship at speed"] = h(moving.encounter_frequency, moving.coefficients)
    omega = np.linspace(0.3, 2.5, 12)
    rows = ["frequency,heading,heave_amplitude,heave_phase,roll_amplitude,roll_phase,pitch_amplitude,pitch_phase"]
    for w in omega:
        for hd in (0.0, 90.0, 180.0, 270.0):
            rows.append(f"{w},{hd},{1 / (1 + w)},{10 * w + hd / 7},{0.5 * w},{20 - w},{0.3 / w},{hd / 3}")
    (folder / "rao.csv").write_text("\\n".join(rows) + "\\n")
    table = sea.RAOTable.from_csv(folder / "rao.csv")
    pm = sea.irregular_waves(lambda w: sea.pierson_moskowitz_spectrum(w, 1.5, 8.0), 0.4, 2.4, seed=9, heading_deg=33)
    tabled = sea.ship_motion(pm, table)
    out["RAO table"] = h(tabled.coefficients)
    wind = forces.WindForce(mean_speed=12.0, direction_deg=30.0, seed=4)  # read by run 0
    damped = trajectory.zvd(0.9, 0.08)
    out["damped shaper"] = h(damped.amplitudes, damped.times)
    (folder / "c.toml").write_text('''
    title = "c"
    duration = 2.0
    dt = 0.002
    [ship]
    kind = "jonswap"
    hs = 1.0
    tp = 8.0
    seed = 1
    [[run]]
    label = "TP-SMC"
    controller = { kind = "tp-smc" }
    [campaign]
    seed = 5
    [campaign.random]
    samples = 8
    axes = { "ship.tp" = { low = 5.0, high = 12.0, distribution = "log-uniform" }, "ship.hs" = { low = 0.5, high = 3.0, distribution = "log-uniform" } }
    ''')
    design = campaign.load_campaign(folder / "c.toml")
    out["log-uniform design"] = h(design.random_points)
    measured = sea.read_ship_motion_csv(sea.EXAMPLE_FILE, heave="heave_cm", roll="roll_deg", pitch="pitch_deg", length_unit="cm")
    out["measured record"] = h(measured.sample(np.linspace(1.0, 20.0, 401)))
    move = oc.Move(start=(0, 0, 10), target=(4, 6, 8), duration=8, shaper="zvd")
    runs = [
        oc.Scenario(controller=oc.TPSMC(), move=move, ship=moving, payload_force=wind, duration=10, dt=0.002),
        oc.Scenario(controller=oc.ASMC(), move=move, ship=tabled, duration=10, dt=0.002),
        oc.Scenario(controller=oc.TPPD(), move=move, ship=measured, duration=10, dt=0.002),
        design.scenario(3, record_every=0),
    ]
    for i, r in enumerate(oc.simulate_batch(runs)):
        out[f"run {i}"] = h(r.final_q, r.final_qd, np.array(list(r.metrics().as_dict().values()), dtype=float))
    print(json.dumps(out))
    """
)


def test_every_input_of_a_run_is_the_same_bits_under_every_numpy_dispatch(tmp_path):
    script = tmp_path / "inputs.py"
    script.write_text(INPUTS_SCRIPT)
    hashes = {}
    for level, stdout in _run_everywhere(
        lambda level: [sys.executable, str(script), str(tmp_path / _folder(level))], tmp_path
    ).items():
        hashes[level] = json.loads(stdout)
    assert len(hashes["all"]) == 10
    for level in DISPATCH_LEVELS:
        assert hashes[level] == hashes["all"], level


# --- the functions themselves ------------------------------------------------------------


def test_portable_functions_agree_with_numpy_to_rounding():
    x = np.linspace(-20.0, 20.0, 2001)
    pos = np.linspace(1e-3, 50.0, 2001)
    # libm and numpy are both within an ulp or two of the exact value: 4 ulp apart at most
    # (the worst seen is 1), relative to the larger of the value and 1 for the bounded ones.
    ulp = np.finfo(float).eps
    for ours, theirs, arg in [
        (portable.sin, np.sin, x),
        (portable.cos, np.cos, x),
        (portable.tanh, np.tanh, x),
    ]:
        assert np.max(np.abs(ours(arg) - theirs(arg))) <= 4 * ulp
    for ours, theirs, arg in [(portable.exp, np.exp, x), (portable.log, np.log, pos)]:
        got, want = ours(arg), theirs(arg)
        assert np.max(np.abs(got - want) / np.maximum(np.abs(want), 1.0)) <= 4 * ulp
    got, want = portable.power(pos, -5.0 / 3.0), pos ** (-5.0 / 3.0)
    assert np.max(np.abs(got / want - 1)) <= 4 * ulp


def test_portable_shapes_scalars_and_broadcasting():
    assert isinstance(portable.exp(1.0), float) and portable.exp(0.0) == 1.0
    assert portable.power(2.0, 10.0) == 1024.0
    grid = portable.power(np.array([[1.0], [2.0]]), np.array([1.0, 2.0, 3.0]))
    assert grid.shape == (2, 3) and np.array_equal(grid, [[1, 1, 1], [2, 4, 8]])
    assert portable.sin(np.zeros((2, 0))).shape == (2, 0)
    assert portable.cos(np.asarray(np.pi)) == -1.0
    z = portable.cis([0.0, np.pi / 2])
    assert z.dtype == complex and z[0] == 1.0 and abs(z[1] - 1j) < 1e-16
    a, b = np.array([1 + 2j, -3.5 + 0.25j]), np.array([0.5 - 1j, 2 + 4j])
    assert np.array_equal(portable.complex_multiply(a, b), a * b)  # small exact products
    assert np.allclose(portable.complex_reciprocal(b), 1 / b, rtol=1e-15, atol=0)
    assert np.isnan(portable.log(-1.0)) and portable.log(0.0) == -np.inf
    with pytest.raises(ValueError, match="shape"):
        _core.portable_pow(np.ones(2), np.ones(3))


def test_five_band_solver_agrees_with_lapack():
    rng = np.random.default_rng(7)
    m = 500
    bands = np.zeros((3, m))
    bands[0, 2:] = rng.uniform(-1, 1, m - 2)
    bands[1, 1:] = rng.uniform(-1, 1, m - 1)
    bands[2] = 5.0 + rng.uniform(0, 1, m)  # diagonally dominant: positive definite
    b = rng.normal(size=m)
    ours = _core.solve_symmetric_five_band(bands, b)
    # A well-conditioned system: both are within 1e-15 of each other; 1e-13 is ten times more.
    assert np.max(np.abs(ours - solveh_banded(bands, b))) < 1e-13
    bands[2, 10] = -1.0
    with pytest.raises(ValueError, match="positive definite"):
        _core.solve_symmetric_five_band(bands, b)
    with pytest.raises(ValueError, match=r"shape \(3, m\)"):
        _core.solve_symmetric_five_band(bands[:2], b)
    with pytest.raises(ValueError, match=r"b must have shape \(500,\)"):
        _core.solve_symmetric_five_band(bands, b[:-1])


MIXED_CAMPAIGN = campaign_text(
    """
[campaign]
seed = 21
chunk_size = 2

[campaign.random]
samples = 4
axes = { "ship.hs" = { low = 0.5, high = 2.5, distribution = "log-uniform" }, "ship.tp" = { low = 5.0, high = 11.0 } }
""",
    title="mixed CPUs",
    duration=6.0,
    dt=0.005,
    n_components=60,
    second="asmc",
    ship="heading_deg = 135.0\nspreading = 3.0",
)


# Its short runs end before the arrival (the bits matter here, not the metrics after it).
@pytest.mark.filterwarnings("ignore:.*before the planned arrival:UserWarning")
def test_a_campaign_resumed_under_another_dispatch_stores_the_rows_of_an_uninterrupted_run(tmp_path):
    # Half the chunks computed by a process whose numpy runs on the SSE baseline, the rest by
    # this one (everything the CPU has): the rows equal an uninterrupted run's, bit for bit.
    import pandas as pd

    from offshore_crane import campaign

    path = tmp_path / "mixed.toml"
    path.write_text(MIXED_CAMPAIGN)
    mixed = tmp_path / "mixed"
    cmd = [
        sys.executable,
        "-m",
        "offshore_crane.cli",
        "campaign",
        str(path),
        "--out",
        str(mixed),
        "--workers",
        "1",
        "--no-plots",
    ]
    done = subprocess.run(
        cmd,
        env=_environment(DISPATCH_LEVELS["no AVX2, no AVX-512"]),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    chunks = sorted((mixed / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 4
    for chunk in chunks[::2]:
        chunk.unlink()
    resumed = campaign.run_campaign(path, mixed, resume=True, progress=False)
    assert (resumed.resumed, resumed.computed) == (4, 4)
    whole = campaign.run_campaign(path, tmp_path / "whole", progress=False).results()
    pd.testing.assert_frame_equal(resumed.results(), whole, check_exact=True)
