"""One progress report for everything that runs long: reproduce, simulate, campaign, tune,
robustness, ``simulate_batch(progress=True)`` and animations.

On a terminal it is a tqdm bar on stderr. Off a terminal (a log file, CI, a pipe) it is quiet
unless asked (``enabled=True``, what the commands ask): then it writes one line every
``interval`` seconds and one at the end, ``what: done/total units, rate, time left``, so that a
log shows that the work moves without a bar's carriage returns.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import IO, Any

__all__ = ["Progress", "LINE_INTERVAL"]

LINE_INTERVAL = 5.0
"""Seconds between two lines off a terminal."""


class Progress:
    """A progress report of ``total`` units (see the module documentation).

    ``enabled``: None shows a bar on a terminal and nothing elsewhere; True also reports off a
    terminal, in lines; False shows nothing. ``initial`` units are done already (a resumed
    campaign)."""

    def __init__(
        self,
        total: int,
        unit: str,
        what: str,
        enabled: bool | None = None,
        *,
        initial: int = 0,
        stream: IO[str] | None = None,
        interval: float = LINE_INTERVAL,
    ):
        self.stream = stream if stream is not None else sys.stderr
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.mode = (
            "off" if enabled is False or (enabled is None and not tty) else ("bar" if tty else "lines")
        )
        self.total, self.done, self.unit, self.what = total, initial, unit, what
        self.interval, self.note = interval, ""
        self.started = self.last = time.monotonic()
        self.start_done = initial
        self.bar: Any = None
        if self.mode == "bar":
            from tqdm.auto import tqdm

            self.bar = tqdm(
                total=total, initial=initial, unit=unit, desc=what, file=self.stream, dynamic_ncols=True
            )

    def update(self, n: int = 1, note: str = "") -> None:
        """``n`` more units are done; ``note`` (the best objective, an experiment's name) is shown."""
        self.done += n
        self.note = note or self.note
        if self.bar is not None:
            if note:
                self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(n)
        elif self.mode == "lines" and time.monotonic() - self.last >= self.interval:
            self._line()

    def _line(self) -> None:
        self.last = now = time.monotonic()
        elapsed = max(now - self.started, 1e-9)
        rate = (self.done - self.start_done) / elapsed
        left = (
            f", about {(self.total - self.done) / rate:.0f} s left"
            if rate > 0 and self.done < self.total
            else ""
        )
        note = f" ({self.note})" if self.note else ""
        self.stream.write(
            f"{self.what}: {self.done}/{self.total} {self.unit}s, {rate:.3g} {self.unit}s/s{left}{note}\n"
        )
        self.stream.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.mode == "lines":
            self._line()
            self.mode = "off"

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()
