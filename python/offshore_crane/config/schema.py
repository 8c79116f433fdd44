"""The one validator of the package's TOML files (scenario, campaign and tuning files).

A file is read against a schema: a table of key -> check, where a check takes the value as the
file holds it and returns it converted, or raises :class:`Invalid` saying what is allowed. A
:class:`Reader` checks every table of one file and collects every problem, so that a file's
problems are reported at once, each line naming its key, its value and what is allowed; the
loader raises them together (:class:`~offshore_crane.errors.ScenarioError` or a subclass)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from .._core import InvalidInputError
from ..errors import ScenarioError

__all__ = ["Invalid", "Check", "Reader", "number", "integer", "text", "boolean", "numbers"]


class Invalid(Exception):
    """A value a check refuses; its message says what is allowed."""


Check = Callable[[Any], Any]
"""A key's check: its value as read from the file, or Invalid."""


def number(
    lo: float | None = None, hi: float | None = None, *, strict_lo: bool = False, unit: str = ""
) -> Callable[[Any], float]:
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise Invalid(f"must be a finite number{(' in ' + unit) if unit else ''}")
        x = float(v)
        if (lo is not None and (x < lo or (strict_lo and x == lo))) or (hi is not None and x > hi):
            parts = ([f"{'>' if strict_lo else '>='} {lo:g}"] if lo is not None else []) + (
                [f"<= {hi:g}"] if hi is not None else []
            )
            raise Invalid(f"must be {' and '.join(parts)}{(' ' + unit) if unit else ''}")
        return x

    return check


def integer(lo: int, hi: int | None = None) -> Callable[[Any], int]:
    def check(v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise Invalid("must be an integer")
        if v < lo or (hi is not None and v > hi):
            raise Invalid(f"must be an integer from {lo}" + (f" to {hi}" if hi is not None else " up"))
        return v

    return check


def text(choices: tuple[str, ...] | None = None) -> Callable[[Any], str]:
    def check(v: Any) -> str:
        if not isinstance(v, str):
            raise Invalid(
                "must be a string"
                + ("" if choices is None else f", one of {', '.join(repr(c) for c in choices)}")
            )
        if choices is not None and v not in choices:
            raise Invalid(f"must be one of {', '.join(repr(c) for c in choices)}")
        return v

    return check


def boolean(v: Any) -> bool:
    if not isinstance(v, bool):
        raise Invalid("must be true or false")
    return v


def numbers(
    n: int, unit: str = "", lo: float | None = None, strict_lo: bool = False, what: str = ""
) -> Callable[[Any], tuple[float, ...]]:
    """A list of n finite numbers, each >= lo (> lo if strict_lo)."""
    bound = "" if lo is None else f", each {'>' if strict_lo else '>='} {lo:g}"
    text = f"must be a list of {n} finite numbers{(' ' + what) if what else ''}{(' in ' + unit) if unit else ''}{bound}"

    def check(v: Any) -> tuple[float, ...]:
        if (
            not isinstance(v, list)
            or len(v) != n
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in v)
        ):
            raise Invalid(text)
        if lo is not None and any(x < lo or (strict_lo and x == lo) for x in v):
            raise Invalid(text)
        return tuple(float(x) for x in v)

    return check


class Reader:
    """Checks the tables of one file against their schemas and collects every problem."""

    def __init__(self, source: str, unlisted: frozenset[str] = frozenset()):
        self.source = source
        self.problems: list[str] = []
        # Keys that exist but are not offered in an unknown key's "allowed here" list: a
        # campaign's axes may not vary them (``campaign.design.FORBIDDEN_AXES``).
        self.unlisted = unlisted

    def fields(
        self,
        where: str,
        table: Any,
        schema: Mapping[str, Check | None],
        required: tuple[str, ...] = (),
    ) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if not isinstance(table, dict):
            self.problems.append(f"[{where}] must be a table")
            return out
        for key, value in table.items():
            path = f"{where}.{key}" if where else key
            if key not in schema:
                allowed = ", ".join(
                    sorted(k for k in schema if (f"{where}.{k}" if where else k) not in self.unlisted)
                )
                self.problems.append(f"unknown key {path!r}; allowed here: {allowed}")
                continue
            check = schema[key]
            if check is None:
                out[key] = value
                continue
            try:
                out[key] = check(value)
            except Invalid as e:
                self.problems.append(f"{path} = {value!r}: {e}")
        for key in required:
            if key not in table:
                self.problems.append(f"{(where + '.') if where else ''}{key} is required")
        return out

    def build(self, where: str, make: Callable[[], Any]) -> Any:
        """Calls a constructor (or a check) and turns its InvalidInputError into a problem at
        ``where``; an arithmetic failure or a lack of memory is one too, named by its kind."""
        try:
            return make()
        except InvalidInputError as e:
            self.problems.append(f"{where}: {e}")
        except (ArithmeticError, MemoryError) as e:
            self.problems.append(f"{where}: the values cannot be used ({type(e).__name__}: {e})")
        return None

    def add(self, problem: str) -> None:
        """A problem a schema cannot express (a relation between keys, a missing table)."""
        self.problems.append(problem)

    def value(self, where: str, table: Mapping[str, Any], key: str, check: Check, default: Any) -> Any:
        """One key of a table, checked (its default if absent, or after a problem)."""
        if key not in table:
            return default
        try:
            return check(table[key])
        except Invalid as e:
            self.problems.append(f"{where}.{key} = {table[key]!r}: {e}")
            return default

    def raise_problems(self, error: type[ScenarioError] = ScenarioError) -> None:
        """Raises every problem found so far at once (nothing if there is none)."""
        if self.problems:
            raise error(self.source, self.problems)
