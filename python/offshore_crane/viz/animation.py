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

from .._core import InvalidInputError
from ..errors import OutputError
from ..io.files import inside, write_atomic
from ..model import payload_position

__all__ = [
    "CraneDrawing",
    "DEFAULT_FPS",
    "MAX_FRAMES",
    "animate",
    "check_animation_path",
    "frame_indices",
    "ship_rotation",
]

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

    def __init__(self, scenario: Any, size: tuple[float, float] = (9.0, 4.0), blit: bool = True) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.scenario = scenario
        self.figure = Figure(figsize=size, dpi=80)
        self._canvas = FigureCanvasAgg(self.figure)
        self.side, self.top = self.figure.subplots(1, 2)
        self._artists: dict[str, Any] | None = None
        # Blitting: the axes, ticks and labels are drawn once into a background, and each frame
        # draws only the moving artists over it (a full redraw took about 0.1 s a frame). A
        # writer that renders the figure itself (matplotlib's ffmpeg writer) needs blit=False.
        self.blit = blit
        self._background: Any = None
        self._labels = ("", "")
        self._font: Any = None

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
        a: dict[str, Any] = {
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
        # The frames of the axes too, which a full redraw draws over the lines that reach them.
        a["frames"] = [spine for ax in (side, top) for spine in ax.spines.values()]
        for artist in _moving(a):
            artist.set_animated(self.blit)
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
        side.set_title("side (across the ship)")
        top.set_title("top")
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
        # Side view: across the ship (y horizontal, z up), through the gantry at x. h is the
        # rail's height above the ship's centre of gravity, not above a deck: the deck is drawn
        # where the container, centred on the payload, rests at the start of the move.
        deck_z = h - self.scenario.move.start[2] - _BOX[2] / 2
        deck = np.array([world(np.array([x, yy, deck_z])) for yy in (lo[1], hi[1])])
        bridge = np.array([world(np.array([x, yy, h])) for yy in (lo[1], hi[1])])
        a["deck"].set_data(deck[:, 1], deck[:, 2])
        a["bridge"].set_data(bridge[:, 1], bridge[:, 2])
        for leg, d, b in zip(a["legs"], deck, bridge, strict=True):
            leg.set_data([d[1], b[1]], [d[2], b[2]])
        a["rope"].set_data([trolley[1], load[1]], [trolley[2], load[2]])
        a["trolley"].set_data([trolley[1]], [trolley[2]])
        a["box"].set_xy((load[1] - _BOX[1] / 2, load[2] - _BOX[2] / 2))
        self._labels = (f"t = {time:.2f} s, roll {np.degrees(roll):+.1f} deg", "")
        # Top view: x and y, the gantry's rail as a line across the ship at x.
        a["rail"].set_data([trolley[0], trolley[0]], [lo[1], hi[1]])
        a["rope_top"].set_data([trolley[0], load[0]], [trolley[1], load[1]])
        a["trolley_top"].set_data([trolley[0]], [trolley[1]])
        a["box_top"].set_xy((load[0] - _BOX[0] / 2, load[1] - _BOX[1] / 2))
        self._labels = (self._labels[0], f"pitch {np.degrees(pitch):+.1f} deg, heave {z:+.2f} m")

    def rgb(self, time: float, q: Any, ship: Any) -> np.ndarray:
        """The drawing as an (H, W, 3) uint8 array."""
        pixels: np.ndarray = np.asarray(self.image(time, q, ship))
        return pixels

    def image(self, time: float, q: Any, ship: Any) -> Any:
        """The drawing as an RGB Pillow image (what a GIF frame is made of)."""
        self.draw(time, q, ship)
        if not self.blit:
            self._canvas.draw()
        else:
            if self._background is None:
                self._canvas.draw()  # everything but the moving artists
                self._background = self._canvas.copy_from_bbox(self.figure.bbox)
            self._canvas.restore_region(self._background)
            assert self._artists is not None
            # In a full redraw's order: by zorder, the box under the trolley's marker, and the
            # axes' frames over the lines that reach them.
            for artist in sorted(_moving(self._artists), key=lambda a: a.get_zorder()):
                artist.axes.draw_artist(artist)
        return self._write_labels(np.asarray(self._canvas.buffer_rgba())[..., :3])

    @property
    def labels(self) -> tuple[str, str]:
        """The two views' status lines of the last state drawn (time and roll; pitch and heave)."""
        return self._labels

    def _write_labels(self, pixels: np.ndarray) -> Any:
        """The time and the ship's motion written into each view's top left corner, by Pillow:
        matplotlib lays a changing text out anew every frame (15 ms of a 27 ms frame)."""
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            self._font = ImageFont.load_default(size=11)
        image = Image.fromarray(pixels)  # a copy: the canvas's buffer is drawn over next frame
        pen = ImageDraw.Draw(image)
        height = pixels.shape[0]
        for ax, text in zip((self.side, self.top), self._labels, strict=True):
            x0, _, _, y1 = ax.bbox.extents  # display pixels, y upwards
            pen.text((x0 + 5, height - y1 + 4), text, fill=(0, 0, 0), font=self._font)
        return image

    def close(self) -> None:
        self.figure.clear()


def _moving(artists: dict[str, Any]) -> list[Any]:
    """The artists a frame moves, flattened (the legs are a list)."""
    out: list[Any] = []
    for value in artists.values():
        out.extend(value if isinstance(value, list) else [value])
    return out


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


DEFAULT_FPS = 25.0
"""The default frame rate of :func:`animate`, frames a second."""

MAX_FRAMES = 3000
"""The default frame cap of :func:`animate` (two minutes at 25 frames a second)."""


def animate(
    result: Any,
    path: str | Path,
    fps: float = DEFAULT_FPS,
    speed: float = 1.0,
    drawing: CraneDrawing | None = None,
    max_frames: int = MAX_FRAMES,
    progress: bool = False,
) -> Path:
    """Animates a recorded run (a :class:`~offshore_crane.SimulationResult`) into ``path``:
    GIF, or MP4 through ffmpeg (where it is installed). Written under a temporary name and
    renamed, so a failed write leaves no half file.

    ``speed`` is simulated seconds per second of animation; frames are drawn at
    :func:`frame_indices`. A run that would take more than ``max_frames`` frames is sped up to
    fit (said on the progress line). The ship's motion is the scenario's, sampled at the frame
    times. A GIF is written frame by frame with one palette (memory independent of the run's
    length, about 15 ms a frame); an MP4 is rendered by matplotlib's ffmpeg writer, a full
    redraw a frame. ``progress`` reports on stderr (:class:`~offshore_crane.io.progress.Progress`:
    a bar on a terminal, lines elsewhere; False: nothing).
    """
    from ..io.progress import Progress

    path = check_animation_path(path)
    if not (np.isfinite(fps) and fps > 0 and np.isfinite(speed) and speed > 0):
        raise InvalidInputError(f"fps = {fps!r} and speed = {speed!r}: both must be finite and > 0")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or not 2 <= max_frames <= 10**6:
        raise InvalidInputError(
            f"max_frames = {max_frames!r} is not allowed: must be a whole number from 2 to 10^6"
        )
    t = np.asarray(result.t, dtype=float)
    if len(t) < 2:
        raise InvalidInputError(
            "the run recorded fewer than 2 samples: record its trajectory (record_every >= 1)"
        )
    span = float(t[-1] - t[0])
    note = ""
    if span / speed * fps + 1 > max_frames:
        speed = span * fps / (max_frames - 1)
        note = f" (sped up to {speed:.3g}x to fit {max_frames} frames)"
    index = frame_indices(t, fps, speed)
    s = result.scenario
    ship = np.zeros((len(index), 9))
    if s.ship is not None:
        source = s.ship
        ship = np.asarray(
            source.sample(t[index]) if hasattr(source, "sample") else source(t[index]), dtype=float
        )
        ship = np.broadcast_to(ship, (len(index), 9))
    gif = path.suffix.lower() == ".gif"
    d = drawing or CraneDrawing(s, blit=gif)
    bar = Progress(len(index), "frame", f"animating {path.name}{note}", progress)

    def frames_reported() -> Any:
        for k, i in enumerate(index):
            yield k, i
            bar.update(1)

    frames = frames_reported()
    try:
        if gif:
            # The package's one writer: atomic, and never through a link out of the folder.
            write_atomic(
                path.parent,
                path.name,
                lambda f: _write_gif(f, (d.image(float(t[i]), result.q[i], ship[k]) for k, i in frames), fps),
            )
        else:
            _write_mp4(path, d, frames, t, result.q, ship, fps)
    finally:
        bar.close()
    return path


def _write_mp4(path: Path, d: CraneDrawing, frames: Any, t: Any, q: Any, ship: Any, fps: float) -> None:
    """matplotlib's ffmpeg writer, which writes to a file name: into a private folder beside
    ``path`` (made by tempfile, so no planted link is followed), renamed into place."""
    import os
    import tempfile

    from matplotlib import animation

    if not inside(path.parent, path.name):
        raise OutputError(f"{path}: would be written outside the folder {path.parent}; refused")
    # matplotlib's stubs say fps: int; its writers take any rate (a frame every 1000/fps ms).
    writer = animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]
    d.blit = False
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=f".{path.name}.") as folder:
        partial = Path(folder) / path.name
        with writer.saving(d.figure, str(partial), dpi=80):
            for k, i in frames:
                d.draw(float(t[i]), q[i], ship[k])
                # matplotlib renders these frames itself: the labels go in the titles.
                for ax, label in zip((d.side, d.top), d.labels, strict=True):
                    ax.set_title(label, fontsize=9)
                writer.grab_frame()
        os.replace(partial, path)


def _write_gif(f: Any, frames: Any, fps: float) -> None:
    """Writes RGB images as a looping GIF as they come: one palette, made from the first frame
    (the drawing's colours do not change), and each frame encoded and written before the next
    is drawn, so that nothing grows with the number of frames."""
    from PIL import GifImagePlugin, Image

    duration = max(20, round(1000.0 / fps / 10) * 10)  # GIF delays are in 1/100 s, 2 at least
    palette = None
    for image in frames:
        if palette is None:
            palette = image.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
            first = image.quantize(palette=palette, dither=Image.Dither.NONE)
            header, _ = GifImagePlugin.getheader(first, info={"loop": 0, "duration": duration})
            for chunk in header:
                f.write(chunk)
        frame = image.quantize(palette=palette, dither=Image.Dither.NONE)
        for chunk in GifImagePlugin.getdata(frame, duration=duration):
            f.write(chunk)
    f.write(b";")
