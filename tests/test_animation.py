"""The crane drawing and the animation of a recorded run."""

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.cli import main
from offshore_crane.viz.animation import CraneDrawing, animate, ship_rotation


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


def test_a_long_run_is_capped_streamed_and_starts_on_the_deck(tmp_path):
    """The frame cap speeds a run up to fit, the GIF is written frame by frame with one palette
    (each frame a full-size image, the loop set), and at t = 0 the container rests on the deck:
    the drawing's deck line lies under the box's bottom edge."""
    from PIL import Image

    from offshore_crane.viz.animation import frame_indices

    r = oc.simulate(oc.Scenario(duration=10.0, dt=0.01))
    gif = animate(r, tmp_path / "a.gif", fps=25.0, max_frames=51)
    with Image.open(gif) as im:
        assert (im.n_frames, im.info["loop"], im.info["duration"]) == (51, 0, 40)
        im.seek(50)
        assert im.size == (720, 320)
    assert len(frame_indices(r.t, 25.0, 10.0 * 25.0 / 50)) == 51
    d = CraneDrawing(r.scenario)
    d.rgb(0.0, r.q[0], None)
    deck = d._artists["deck"].get_ydata()
    box_bottom = d._artists["box"].get_y()
    np.testing.assert_allclose(deck, box_bottom, atol=1e-12)
    with pytest.raises(oc.InvalidInputError, match="max_frames = 1 is not allowed"):
        animate(r, tmp_path / "b.gif", max_frames=1)


def test_a_blitted_frame_is_the_fully_redrawn_one():
    """Drawing only the moving artists over the saved background gives the pixels of a full
    redraw (the environment's render() and the GIF use the fast path)."""
    q, ship = [2.0, 3.0, 9.0, 0.05, -0.04], [0.3, 0, 0, 0.04, 0, 0, -0.02, 0, 0]
    fast = CraneDrawing(oc.Scenario())
    fast.rgb(0.0, [0.0, 0.0, 10.0, 0.0, 0.0], None)  # the background is made on the first frame
    slow = CraneDrawing(oc.Scenario(), blit=False)
    np.testing.assert_array_equal(fast.rgb(1.5, q, ship), slow.rgb(1.5, q, ship))


def test_an_animation_is_not_written_through_a_link_out_of_its_folder(tmp_path):
    # The guard every writer shares (offshore_crane.files): a link planted as the GIF's name
    # that leads out of its folder is refused, and what it points to is left alone.
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "run.gif").symlink_to(outside)
    r = oc.simulate(oc.Scenario(duration=0.2, dt=0.01))
    with pytest.raises(oc.OutputError, match="outside the output folder"):
        animate(r, folder / "run.gif")
    assert outside.read_text() == "keep"
    assert sorted(p.name for p in folder.iterdir()) == ["run.gif"]  # no temporary file left
    animate(r, folder / "fresh.gif")
    assert (folder / "fresh.gif").stat().st_size > 0
