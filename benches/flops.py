"""Floating-point work a program executes, counted: callgrind's cost of every instruction
(``--dump-instr=yes``) joined with ``objdump``'s disassembly of the same binary. For the plant
step's floor in ``benches/run_all.py``.

Each x86-64 instruction that does floating-point arithmetic counts once as an instruction and
its lanes as flops (two for a packed SSE2 ``mulpd``, four for an AVX ``vmulpd`` on ymm, twice
that when fused); moves, shuffles, compares, sign masks and conversions count as neither.
"""

from __future__ import annotations

import re
import subprocess
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

KINDS = ("add_mul", "div_sqrt", "fused")
"""Adds, subtracts and multiplies (what the floor kernel measures); divisions and square roots
(one flop each here, though each costs several adds); fused multiply-adds (two flops a lane)."""

_SSE = re.compile(
    r"^v?(?:(?P<fused>fn?m(?:add|sub|addsub|subadd)(?:132|213|231))|(?P<op>addsub|hadd|hsub|add|sub|mul|div|sqrt))"
    r"(?P<suffix>sd|pd|ss|ps)$"
)
_X87 = re.compile(r"^fi?(?P<op>add|sub|subr|mul|div|divr|sqrt)p?$")


def flop_width(mnemonic: str, operands: str) -> tuple[str, int] | None:
    """An x86-64 instruction's floating-point arithmetic: its kind (one of :data:`KINDS`) and the
    flops one execution does, or None when it does none."""
    x87 = _X87.match(mnemonic)
    if x87 is not None:
        return ("div_sqrt" if x87.group("op").startswith(("div", "sqrt")) else "add_mul"), 1
    found = _SSE.match(mnemonic)
    if found is None:
        return None
    lanes = 1
    if found.group("suffix") in ("pd", "ps"):
        register = 64 if "zmm" in operands else 32 if "ymm" in operands else 16
        lanes = register // (8 if found.group("suffix") == "pd" else 4)
    if found.group("fused"):
        return "fused", 2 * lanes
    return ("div_sqrt" if found.group("op") in ("div", "sqrt") else "add_mul"), lanes


def self_costs(lines: Iterable[str], binary: str) -> tuple[dict[int, int], int]:
    """From a callgrind output file written with ``--dump-instr=yes --compress-pos=no
    --compress-strings=no`` (positions ``instr line``, one event): the self cost of every
    instruction address of ``binary`` (file-relative, as objdump prints them), and the
    instructions executed in every other object. The cost line after a ``calls=`` line is the
    call's inclusive cost, already counted where it was spent: it is skipped."""
    costs: dict[int, int] = {}
    elsewhere = 0
    obj, after_call = "", False
    for raw in lines:
        line = raw.rstrip("\n")
        if line.startswith("ob="):
            obj = line[3:]
        elif line.startswith("calls="):
            after_call = True
        elif line.startswith("0x"):
            if after_call:
                after_call = False
                continue
            address, _, cost = line.split()
            if obj == binary:
                costs[int(address, 16)] = costs.get(int(address, 16), 0) + int(cost)
            else:
                elsewhere += int(cost)
    return costs, elsewhere


@dataclass(frozen=True)
class Counts:
    """What a run executed: flops and arithmetic instructions by kind (:data:`KINDS`), and the
    instructions outside the binary (shared libraries, where flops are not counted)."""

    flops: dict[str, float]
    instructions: dict[str, float]
    elsewhere: float


def per_unit(binary: Path, args: Callable[[int], list[str]], low: int, high: int) -> Counts:
    """The counts of one unit of work (a step, a round): ``binary args(high)`` minus ``binary
    args(low)``, over ``high - low``, so that start-up and setup cancel."""
    a, b = count(binary, args(low)), count(binary, args(high))
    n = high - low
    return Counts(
        {k: (b.flops[k] - a.flops[k]) / n for k in KINDS},
        {k: (b.instructions[k] - a.instructions[k]) / n for k in KINDS},
        (b.elsewhere - a.elsewhere) / n,
    )


def count(binary: Path, args: list[str]) -> Counts:
    """Runs ``binary args`` under callgrind and counts its floating-point work."""
    listing = subprocess.run(
        ["objdump", "-d", "-M", "intel", "--no-show-raw-insn", str(binary)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    width: dict[int, tuple[str, int]] = {}
    for line in listing.splitlines():
        parts = re.match(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if parts is not None and (op := flop_width(parts.group(2), parts.group(3))) is not None:
            width[int(parts.group(1), 16)] = op
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "callgrind.out"
        subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--dump-instr=yes",
                "--compress-pos=no",
                "--compress-strings=no",
                f"--callgrind-out-file={out}",
                str(binary),
                *args,
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        with out.open() as f:
            costs, elsewhere = self_costs(f, str(binary))
    flops, instructions = dict.fromkeys(KINDS, 0.0), dict.fromkeys(KINDS, 0.0)
    for address, cost in costs.items():
        if (op := width.get(address)) is not None:
            flops[op[0]] += op[1] * cost
            instructions[op[0]] += cost
    return Counts(flops, instructions, elsewhere)
