"""The crane drawing and the animation of a recorded run."""

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.animation import CraneDrawing, animate, ship_rotation
from offshore_crane.cli import main


def test_the_ship_rotation_is_r_y_of_pitch_times_r_x_of_roll():
    roll, pitch = 0.1, -0.05
    rx = np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)], [0, np.sin(roll), np.cos(roll)]])
    ry = np.array([[np.cos(pitch), 0, np.sin(pitch)], [0, 1, 0], [-np.sin(pitch), 0, np.cos(pitch)]])
    np.testing.assert_allclose(ship_rotation(roll, pitch), ry @ rx, atol=1e-15)


def test_a_drawing_moves_with_the_crane_and_the_deck():
    d = CraneDrawing(oc.Scenario())
    still = d.rgb(0.0, [0.0, 0.0, 10.0, 0.0, 0.0], None)
    moved = d.rgb(0.0, [3.0, 4.0, 9.0, 0.1, -0.1], None)
    rolled = d.rgb(0.0, [0.0, 0.0, 10.0, 0.0, 0.0], [0.5, 0, 0, 0.05, 0, 0, 0.02, 0, 0])
    assert still.shape == moved.shape == rolled.shape and still.dtype == np.uint8
    assert (still != moved).any(axis=2).mean() > 0.01
    assert (still != rolled).any(axis=2).mean() > 0.01
    with pytest.raises(oc.InvalidInputError, match="q of 5"):
        d.rgb(0.0, [0.0, 0.0, 10.0], None)


def test_simulate_animates_each_run_into_a_gif(tmp_path, capsys):
    from PIL import Image

    f = tmp_path / "short.toml"
    f.write_text(
        "duration = 1.0\ndt = 0.01\n[move]\nduration = 0.8\n"
        '[[run]]\nlabel = "TP-SMC"\ncontroller = { kind = "tp-smc" }\n'
        '[[run]]\nlabel = "TP-PD"\ncontroller = { kind = "tp-pd" }\n'
    )
    gif = tmp_path / "run.gif"
    assert main(["simulate", str(f), "--out", str(tmp_path / "out"), "--animate", str(gif)]) == 0
    files = sorted(p.name for p in tmp_path.glob("run-*.gif"))
    assert files == ["run-TP-PD.gif", "run-TP-SMC.gif"]
    with Image.open(tmp_path / "run-TP-SMC.gif") as im:
        assert im.n_frames == 26  # 1 s at 25 frames a second, and the final state
    capsys.readouterr()
    assert (
        main(["simulate", str(f), "--out", str(tmp_path / "out2"), "--animate", str(tmp_path / "run.avi")])
        != 0
    )
    assert (
        "--animate" in (err := capsys.readouterr().err) and "the animation is written as .gif or .mp4" in err
    )
    assert not (tmp_path / "out2").exists()  # refused before anything ran


def test_animate_refuses_a_run_without_a_trajectory(tmp_path):
    r = oc.simulate(oc.Scenario(duration=0.5, dt=0.01, move=oc.Move(duration=0.4), record_every=0))
    with pytest.raises(oc.InvalidInputError, match="record its trajectory"):
        animate(r, tmp_path / "a.gif")
