"""Every exception the package raises, in one place.

Bad input is an :class:`InvalidInputError` (a ``ValueError``) that names the field, the value and
what is allowed; its subclasses say where the input came from. An integration that leaves the
model's domain is a :class:`SimulationDivergedError` (a ``RuntimeError``) with the last good
time and state. The first three are the Rust core's own exceptions.

* :class:`InvalidInputError`: a value outside what is allowed.
* :class:`SingularStateError`: a state where the model is singular (rope length <= 0, sway at
  pi/2), or a result that came out non-finite from finite inputs.
* :class:`SimulationDivergedError`: a run that left the model's domain; ``time``, ``state`` (q
  then qd) and ``partial`` (what was computed up to it) are attached.
* :class:`ScenarioError`: a scenario, campaign or tune file with problems, all listed.
* :class:`MotionFileError`: a measured ship-motion file that cannot be used (file, line, column).
* :class:`OutputError`: an output folder or file that cannot be used or written.
"""

from __future__ import annotations

from ._core import InvalidInputError, SimulationDivergedError, SingularStateError

__all__ = [
    "InvalidInputError",
    "SingularStateError",
    "SimulationDivergedError",
    "ScenarioError",
    "MotionFileError",
    "OutputError",
]


class ScenarioError(InvalidInputError):
    """A scenario file with problems; ``problems`` lists them, one per line of the message."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = problems
        super().__init__(
            f"{source}: {len(problems)} problem(s)\n" + "\n".join(f"  {source}: {p}" for p in problems)
        )


class MotionFileError(InvalidInputError):
    """A measured-motion file that cannot be used; the message names the file, the line (as
    numbered in the file, the first line being 1) and the column."""


class OutputError(InvalidInputError):
    """An output folder or file that cannot be used or written; the message names it and why."""
