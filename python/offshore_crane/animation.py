"""Drawings of the crane on its ship: a side view (across the ship, where roll tilts the deck)
and a top view, with the rail, trolley, rope and container. One drawing serves the
environment's ``render()`` (an RGB array) and the animation of any recorded run
(:func:`animate`, ``offshore-crane simulate FILE --animate run.gif``).

Geometry (``docs/model.md``): a point ``r`` of the ship frame is at ``z e_z + R r`` with
``R = R_y(psi) R_x(phi)``; the rail is at height ``h`` above the deck, the trolley at
``r = [x, y, h]`` and the payload ``l n(delta, theta)`` below it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ._core import InvalidInputError
from .model import payload_position

__all__ = ["CraneDrawing", "animate", "check_animation_path", "frame_indices", "ship_rotation"]

# The container's drawn size (a 20 ft box: 6.1 m long, 2.44 m wide, 2.59 m high).
_BOX = (6.1, 2.44, 2.59)


def ship_rotation(roll: float, pitch: float) -> np.ndarray:
    """R = R_y(pitch) R_x(roll): the ship's axes in the inertial frame (columns)."""
    sr, cr, sp, cp = np.sin(roll), np.cos(roll), np.sin(pitch), np.cos(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


class CraneDrawing:
    """A figure of the crane for one scenario; :meth:`rgb` draws a state into an RGB array.

    Parameters
    ----------
    scenario : Scenario
        Sets the crane's height and the extent of the views (the move's start and target).
    size : (float, float)
        Figure size, inches (at 80 dpi).
    """

    def __init__(self, scenario: Any, size: tuple[float, float] = (9.0, 4.0)) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.scenario = scenario
        self.figure = Figure(figsize=size, dpi=80)
        self._canvas = FigureCanvasAgg(self.figure)
        self.side, self.top = self.figure.subplots(1, 2)
        self._artists: dict[str, Any] | None = None

    def _extent(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.scenario.move
        lo = np.minimum(m.start, m.target)[:2] - 4.0
        hi = np.maximum(m.start, m.target)[:2] + 4.0
        return lo, hi

    def _make_artists(self) -> dict[str, Any]:
        """The lines and boxes, made once; each frame moves them (re-plotting is slow)."""
        lo, hi = self._extent()
        h = self.scenario.plant.height
        target = np.asarray(self.scenario.move.target, dtype=float)
        side, top = self.side, self.top
        a = {
            "deck": side.plot([], [], color="0.3", lw=4)[0],
            "bridge": side.plot([], [], color="tab:blue", lw=3)[0],
            "legs": [side.plot([], [], color="tab:blue", lw=3)[0] for _ in range(2)],
            "rope": side.plot([], [], color="k", lw=1)[0],
            "trolley": side.plot([], [], "s", color="tab:orange", ms=9)[0],
            "box": side.add_patch(_box(0.0, 0.0, _BOX[1], _BOX[2])),
            "rail": top.plot([], [], color="tab:blue", lw=3)[0],
            "rope_top": top.plot([], [], color="k", lw=1)[0],
            "trolley_top": top.plot([], [], "s", color="tab:orange", ms=9)[0],
            "box_top": top.add_patch(_box(0.0, 0.0, _BOX[0], _BOX[1])),
        }
        top.plot(target[0], target[1], "x", color="tab:red", ms=10)
        side.set_xlim(lo[1], hi[1])
        side.set_ylim(-3.0, h + 2.0)
        side.set_aspect("equal")
        side.set_xlabel("y (m)")
        side.set_ylabel("z (m)")
        top.set_xlim(lo[0] - 2.0, hi[0] + 2.0)
        top.set_ylim(lo[1], hi[1])
        top.set_aspect("equal")
        top.set_xlabel("x (m)")
        top.set_ylabel("y (m)")
        side.set_title("side, t = 0.00 s, roll +0.0 deg")
        top.set_title("top, pitch +0.0 deg, heave +0.00 m")
        self.figure.tight_layout()
        return a

    def draw(self, time: float, q: Any, ship: Any) -> None:
        """Draws the crane at state ``q`` on a ship in motion ``ship`` (9 values) at ``time``."""
        q = np.asarray(q, dtype=float)
        ship = np.zeros(9) if ship is None else np.asarray(ship, dtype=float)
        if (
            q.shape != (5,)
            or ship.shape != (9,)
            or not (np.all(np.isfinite(q)) and np.all(np.isfinite(ship)))
        ):
            raise InvalidInputError(
                f"a drawing needs q of 5 and ship of 9 finite values; got {q.shape} and {ship.shape}"
            )
        if self._artists is None:
            self._artists = self._make_artists()
        a = self._artists
        params = self.scenario.plant
        h = params.height
        z, roll, pitch = ship[0], ship[3], ship[6]
        rot = ship_rotation(roll, pitch)

        def world(p: np.ndarray) -> np.ndarray:
            point: np.ndarray = z * np.array([0.0, 0.0, 1.0]) + rot @ p
            return point

        x = q[0]
        trolley = world(np.array([x, q[1], h]))
        load = payload_position(params, q, ship)
        lo, hi = self._extent()
        # Side view: across the ship (y horizontal, z up), through the gantry at x.
        deck = np.array([world(np.array([x, yy, 0.0])) for yy in (lo[1], hi[1])])
        bridge = np.array([world(np.array([x, yy, h])) for yy in (lo[1], hi[1])])
        a["deck"].set_data(deck[:, 1], deck[:, 2])
        a["bridge"].set_data(bridge[:, 1], bridge[:, 2])
        for leg, d, b in zip(a["legs"], deck, bridge, strict=True):
            leg.set_data([d[1], b[1]], [d[2], b[2]])
        a["rope"].set_data([trolley[1], load[1]], [trolley[2], load[2]])
        a["trolley"].set_data([trolley[1]], [trolley[2]])
        a["box"].set_xy((load[1] - _BOX[1] / 2, load[2] - _BOX[2] / 2))
        self.side.set_title(f"side, t = {time:.2f} s, roll {np.degrees(roll):+.1f} deg")
        # Top view: x and y, the gantry's rail as a line across the ship at x.
        a["rail"].set_data([trolley[0], trolley[0]], [lo[1], hi[1]])
        a["rope_top"].set_data([trolley[0], load[0]], [trolley[1], load[1]])
        a["trolley_top"].set_data([trolley[0]], [trolley[1]])
        a["box_top"].set_xy((load[0] - _BOX[0] / 2, load[1] - _BOX[1] / 2))
        self.top.set_title(f"top, pitch {np.degrees(pitch):+.1f} deg, heave {z:+.2f} m")

    def rgb(self, time: float, q: Any, ship: Any) -> np.ndarray:
        """The drawing as an (H, W, 3) uint8 array."""
        self.draw(time, q, ship)
        self._canvas.draw()
        pixels: np.ndarray = np.asarray(self._canvas.buffer_rgba())[..., :3].copy()
        return pixels

    def close(self) -> None:
        self.figure.clear()


def _box(x: float, y: float, w: float, h: float) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, facecolor="tab:green", edgecolor="k", alpha=0.8)


def check_animation_path(path: str | Path) -> Path:
    """The animation's file, checked before anything runs: a .gif, or an .mp4 where ffmpeg is
    installed, in a folder that exists."""
    from matplotlib import animation

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InvalidInputError(
            f"{path}: the animation is written as .gif or .mp4, not {suffix or 'no suffix'!r}"
        )
    if suffix == ".mp4" and not animation.FFMpegWriter.isAvailable():
        raise InvalidInputError(f"{path}: writing MP4 needs ffmpeg on the PATH; write a .gif instead")
    if not path.parent.is_dir():
        raise InvalidInputError(f"{path}: the folder {str(path.parent)!r} does not exist")
    return path


def frame_indices(t: np.ndarray, fps: float, speed: float) -> np.ndarray:
    """The recorded samples drawn: for each frame time ``t0 + k speed / fps`` the first sample
    at or after it, and the last sample (the final state) as the last frame."""
    frames = np.arange(t[0], t[-1], speed / fps)
    index = np.minimum(np.searchsorted(t, frames), len(t) - 1)
    return np.append(index, len(t) - 1) if index[-1] != len(t) - 1 else index


def animate(
    result: Any,
    path: str | Path,
    fps: float = 25.0,
    speed: float = 1.0,
    drawing: CraneDrawing | None = None,
) -> Path:
    """Animates a recorded run (a :class:`~offshore_crane.SimulationResult`) into ``path``:
    GIF through Pillow, MP4 through ffmpeg (where it is installed). Written under a temporary
    name and renamed, so a failed write leaves no half file.

    ``speed`` is simulated seconds per second of animation; frames are drawn at
    :func:`frame_indices`. The ship's motion is the scenario's, sampled at the frame times.
    """
    import os

    from matplotlib import animation

    path = check_animation_path(path)
    if not (np.isfinite(fps) and fps > 0 and np.isfinite(speed) and speed > 0):
        raise InvalidInputError(f"fps = {fps!r} and speed = {speed!r}: both must be finite and > 0")
    t = np.asarray(result.t, dtype=float)
    if len(t) < 2:
        raise InvalidInputError(
            "the run recorded fewer than 2 samples: record its trajectory (record_every >= 1)"
        )
    index = frame_indices(t, fps, speed)
    s = result.scenario
    ship = np.zeros((len(index), 9))
    if s.ship is not None:
        source = s.ship
        ship = np.asarray(
            source.sample(t[index]) if hasattr(source, "sample") else source(t[index]), dtype=float
        )
        ship = np.broadcast_to(ship, (len(index), 9))
    writer: Any = (
        # matplotlib's stubs say fps: int; its writers take any rate (a frame every 1000/fps ms).
        animation.PillowWriter(fps=fps)  # type: ignore[arg-type]
        if path.suffix.lower() == ".gif"
        else animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]
    )
    d = drawing or CraneDrawing(s)
    partial = path.with_name(f".{path.name}.partial{path.suffix}")
    try:
        with writer.saving(d.figure, str(partial), dpi=80):
            for k, i in enumerate(index):
                d.draw(float(t[i]), result.q[i], ship[k])
                writer.grab_frame()
        os.replace(partial, path)
    finally:
        if partial.exists():
            partial.unlink()
    return path
