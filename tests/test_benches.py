"""The benchmarks' flop counter (benches/flops.py): which x86-64 instructions are floating-point
arithmetic and how many flops one does, and how callgrind's output is read. The plant step's
ratio to the CPU's floor rests on it (benches/results.md)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import flops


@pytest.mark.parametrize(
    "mnemonic, operands, expected",
    [
        ("addsd", "xmm0,xmm1", ("add_mul", 1)),
        ("subsd", "xmm0,QWORD PTR [rip+0x10]", ("add_mul", 1)),
        ("mulpd", "xmm2,xmm3", ("add_mul", 2)),
        ("vmulpd", "ymm0,ymm1,ymm2", ("add_mul", 4)),
        ("vaddpd", "zmm0,zmm1,zmm2", ("add_mul", 8)),
        ("addps", "xmm0,xmm1", ("add_mul", 4)),
        ("addsubpd", "xmm0,xmm1", ("add_mul", 2)),
        ("haddpd", "xmm0,xmm1", ("add_mul", 2)),
        ("divsd", "xmm0,xmm1", ("div_sqrt", 1)),
        ("sqrtpd", "xmm0,xmm1", ("div_sqrt", 2)),
        ("vfmadd231sd", "xmm0,xmm1,xmm2", ("fused", 2)),
        ("vfnmsub213pd", "ymm0,ymm1,ymm2", ("fused", 8)),
        ("vfmaddsub132pd", "xmm0,xmm1,xmm2", ("fused", 4)),
        ("fmulp", "st(1),st", ("add_mul", 1)),
        ("fdivr", "st,st(1)", ("div_sqrt", 1)),
    ],
)
def test_arithmetic_is_counted_by_its_lanes(mnemonic, operands, expected):
    assert flops.flop_width(mnemonic, operands) == expected


@pytest.mark.parametrize(
    "mnemonic",
    [
        "movsd", "movapd", "xorpd", "andpd", "unpcklpd", "shufpd", "ucomisd", "minsd", "maxsd",
        "cvtsi2sd", "cmpltsd", "add", "sub", "imul", "paddq", "fld", "fstp",
    ],
)  # fmt: skip
def test_moves_shuffles_compares_and_integer_arithmetic_are_not_flops(mnemonic):
    # Sign flips (xorpd), absolute values (andpd), min and max are not counted: the floor
    # measures adds and multiplies.
    assert flops.flop_width(mnemonic, "xmm0,xmm1") is None


def test_self_costs_skip_the_inclusive_cost_of_calls_and_other_objects():
    # The shape of callgrind's file with --dump-instr=yes --compress-pos=no (positions
    # "instr line"): a call's inclusive cost follows its calls= line and is not the caller's.
    text = """\
ob=/bin/prog
fl=???
fn=main
0x1000 0 5
0x1004 0 7
cob=/lib/libm.so
cfn=sin
calls=3 0x2000
0x1008 0 900
0x1008 0 2
ob=/lib/libm.so
fn=sin
0x2000 0 300
ob=/bin/prog
fn=main
0x1000 0 1
"""
    # Lines as a file gives them, with their newlines.
    costs, elsewhere = flops.self_costs(text.splitlines(keepends=True), "/bin/prog")
    assert costs == {0x1000: 6, 0x1004: 7, 0x1008: 2}
    assert elsewhere == 300
