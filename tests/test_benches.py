"""The benchmark script's flop count (benches/run_all.py): which x86-64 instructions are
floating-point arithmetic, and how many flops one of them does. The plant step's ratio to the
CPU's floor rests on it (benches/results.md)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import run_all


@pytest.mark.parametrize(
    "mnemonic, operands, expected",
    [
        ("addsd", "xmm0,xmm1", ("add_mul", 1)),
        ("subsd", "xmm0,QWORD PTR [rip+0x10]", ("add_mul", 1)),
        ("mulpd", "xmm2,xmm3", ("add_mul", 2)),
        ("vmulpd", "ymm0,ymm1,ymm2", ("add_mul", 4)),
        ("vaddpd", "zmm0,zmm1,zmm2", ("add_mul", 8)),
        ("addps", "xmm0,xmm1", ("add_mul", 4)),
        ("divsd", "xmm0,xmm1", ("div_sqrt", 1)),
        ("sqrtpd", "xmm0,xmm1", ("div_sqrt", 2)),
        ("vfmadd231sd", "xmm0,xmm1,xmm2", ("fused", 2)),
        ("vfnmsub213pd", "ymm0,ymm1,ymm2", ("fused", 8)),
    ],
)
def test_arithmetic_is_counted_by_its_lanes(mnemonic, operands, expected):
    assert run_all.flop_width(mnemonic, operands) == expected


@pytest.mark.parametrize(
    "mnemonic",
    [
        "movsd",
        "movapd",
        "xorpd",
        "andpd",
        "unpcklpd",
        "shufpd",
        "ucomisd",
        "minsd",
        "maxsd",
        "cvtsi2sd",
        "cmpltsd",
        "add",
        "sub",
        "imul",
        "paddq",
    ],
)
def test_moves_shuffles_compares_and_integer_arithmetic_are_not_flops(mnemonic):
    # Sign flips (xorpd), absolute values (andpd), min and max are not counted: the floor
    # measures adds and multiplies.
    assert run_all.flop_width(mnemonic, "xmm0,xmm1") is None
