"""Every benchmark of the project in one run, written to ``benches/results.md`` with the machine
it ran on: the numbers ``benches/README.md`` quotes, regenerated instead of copied by hand.

    python benches/run_all.py [--quick] [--out benches/results.md] [--skip counts,criterion,python]

1. **Instruction counts** (callgrind; they repeat on a noisy machine, times do not): the closed
   loop's step for each law and timing, in still water and in a 200-component sea, with the
   hardware effects and with a landing watched (``benches/step_instructions.rs``), the firmware
   controller's update (``rust/core/examples/firmware_loop.rs``) and one FMU co-simulation step
   (``rust/fmu/examples/step_cost.rs``). Each count is the difference of two runs' totals over the
   difference of their step counts, so setup and process start cancel.
2. **Criterion times** (``cargo bench --bench model --bench closed_loop``): each benchmark's mean,
   and the plant's RK4 step against the CPU's floor: the flops it executes (callgrind over
   ``benches/plant_flops.rs``, each instruction weighed by its lanes from ``objdump``) at the rate
   of ``benches/floor.rs``'s scalar adds and multiplies, timed in the same criterion run.
3. **From Python** (``benches/envs.py``, ``runs.py``, ``compare.py``, ``campaign.py``): their own
   output, ratios against a baseline run in the same process.

Times name the CPU they were measured on (the first section of the file). ``--quick`` takes
fewer steps and samples (for a smoke run; its times are rougher, its counts the same).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
from pathlib import Path

import flops  # benches/flops.py: the floating-point work a program executes

ROOT = Path(__file__).resolve().parent.parent

# (label, cargo example, package, arguments before the step count, arguments after it)
COUNTS: list[tuple[str, str, str, list[str], list[str]]] = [
    (
        "TP-SMC + RK4, sampled, still water",
        "step_instructions",
        "offshore-crane-benches",
        ["smc", "sampled"],
        [],
    ),
    (
        "ASMC + RK4, sampled, still water",
        "step_instructions",
        "offshore-crane-benches",
        ["asmc", "sampled"],
        [],
    ),
    (
        "TP-PD + RK4, sampled, still water",
        "step_instructions",
        "offshore-crane-benches",
        ["pd", "sampled"],
        [],
    ),
    (
        "TP-SMC + RK4, continuous, still water",
        "step_instructions",
        "offshore-crane-benches",
        ["smc", "continuous"],
        [],
    ),
    (
        "TP-SMC + RK4, sampled, 200-component sea",
        "step_instructions",
        "offshore-crane-benches",
        ["smc", "sampled"],
        ["sea"],
    ),
    (
        "TP-SMC + RK4, sampled, still water, every hardware effect",
        "step_instructions",
        "offshore-crane-benches",
        ["smc", "sampled"],
        ["still", "all"],
    ),
    (
        "TP-SMC + RK4, sampled, still water, a landing watched",
        "step_instructions",
        "offshore-crane-benches",
        ["landing", "sampled"],
        ["still"],
    ),
    (
        "TP-SMC + RK4, sampled, 200-component sea, a landing watched",
        "step_instructions",
        "offshore-crane-benches",
        ["landing", "sampled"],
        ["sea"],
    ),
    ("firmware: plant step alone", "firmware_loop", "offshore-crane-core", ["count", "plant"], []),
    (
        "firmware: plant step and TP-SMC update",
        "firmware_loop",
        "offshore-crane-core",
        ["count", "tp-smc"],
        [],
    ),
    ("FMUs: one co-simulation step, still water", "step_cost", "offshore-crane-fmu", ["count", "fmu"], []),
    (
        "FMUs: one co-simulation step, 200-component sea",
        "step_cost",
        "offshore-crane-fmu",
        ["count", "fmu-sea"],
        [],
    ),
    ("FMUs' problem in the core's sampled loop", "step_cost", "offshore-crane-fmu", ["count", "core"], []),
]

PYTHON_BENCHES = ["envs.py", "runs.py", "compare.py", "campaign.py"]
QUICK_ARGS = {"campaign.py": ["--runs", "100", "--memory-runs", "1000"]}
"""What ``--quick`` passes to a Python benchmark (the others have one size)."""


def run(command: list[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=True, **kwargs)  # type: ignore[call-overload]


def machine() -> list[str]:
    """The CPU and the toolchain, as the file's first lines."""
    model, flags = platform.processor() or "unknown", ""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        text = cpuinfo.read_text()
        found = re.search(r"^model name\s*:\s*(.+)$", text, re.M)
        model = found.group(1).strip() if found else model
        listed = re.search(r"^flags\s*:\s*(.+)$", text, re.M)
        present = set(listed.group(1).split()) if listed else set()
        flags = (
            ", ".join(f for f in ("avx2", "fma", "avx512f") if f in present) or "none of avx2, fma, avx512f"
        )
    rustc = run(["rustc", "--version"]).stdout.strip()
    return [
        f"- CPU: {model} ({os.cpu_count()} logical cores; vector extensions: {flags})",
        f"- Toolchain: {rustc}; Python {platform.python_version()} on {platform.system()} {platform.release()}",
        f"- Written: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC by `python benches/run_all.py`",
    ]


def instructions(
    example: str, package: str, before: list[str], after: list[str], steps: tuple[int, int]
) -> float:
    """Instructions a step: callgrind's totals at two step counts, their difference over the
    difference of the counts."""
    binary = ROOT / "target" / "release" / "examples" / example
    totals = []
    for n in steps:
        out = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--callgrind-out-file=/dev/null",
                str(binary),
                *before,
                str(n),
                *after,
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        found = re.search(r"Collected : (\d+)", out.stderr)
        if found is None:
            raise RuntimeError(
                f"callgrind printed no total for {example} {before} {n} {after}:\n{out.stderr[-2000:]}"
            )
        totals.append(int(found.group(1)))
    return (totals[1] - totals[0]) / (steps[1] - steps[0])


def floor_section(quick: bool, criterion_means: dict[str, float]) -> list[str]:
    """The plant's RK4 step against the CPU's floating-point floor: the arithmetic one step
    executes (``benches/flops.py`` over ``benches/plant_flops.rs``) at the rate of
    ``benches/floor.rs``'s scalar adds and multiplies, both timed by criterion in one process."""
    floor_name = next((n for n in criterion_means if n.startswith("floor: ")), None)
    if floor_name is None or "rk4 step" not in criterion_means:
        return ["No floor: criterion's `rk4 step` and `floor` benchmarks did not run (x86-64 only)."]
    if shutil.which("valgrind") is None or shutil.which("objdump") is None:
        return ["No floor: counting flops needs valgrind and objdump (`apt install valgrind binutils`)."]
    run(["cargo", "build", "--release", "--quiet", "--example", "plant_flops"])
    binary = ROOT / "target" / "release" / "examples" / "plant_flops"
    # The counter checked on the floor kernel itself: 14 scalar adds and multiplies a round.
    kernel = flops.per_unit(binary, lambda n: ["floor", str(n)], 1_000, 3_000)
    if (kernel.flops["add_mul"], kernel.instructions["add_mul"]) != (14.0, 14.0):
        raise RuntimeError(
            f"the flop count of benches/floor.rs is {kernel}, not 14 a round: the counter is wrong"
        )
    steps = (2_000, 6_000) if quick else (10_000, 30_000)
    per_step = flops.per_unit(binary, lambda n: [str(n)], *steps)
    flop_total, instruction_total = sum(per_step.flops.values()), sum(per_step.instructions.values())
    if flop_total <= 0 or per_step.elsewhere > 1:
        raise RuntimeError(f"the step's count is {per_step}: no flops, or work outside the binary")
    found = re.search(r"floor: (\d+) ", floor_name)
    assert found is not None, floor_name
    rate = int(found.group(1)) / criterion_means[floor_name]  # scalar instructions = flops, per ns
    step_ns = criterion_means["rk4 step"]
    by_flops, by_slots = flop_total / rate, instruction_total / rate
    return [
        "The plant's RK4 step on a moving ship (criterion's `rk4 step`: two rail frames and four stages)",
        "against this CPU's floor. The step's arithmetic is counted, not estimated (`benches/flops.py`:",
        f"callgrind with `--dump-instr=yes` over `benches/plant_flops.rs`, {steps[1]} minus {steps[0]}",
        "steps, each instruction classified by `objdump`; the same count of `benches/floor.rs`'s kernel",
        "is checked to be 14 a round). The rate is that kernel's: fourteen chains of scalar `mulsd` and",
        "`addsd` (no vectors, no fusing), timed by criterion in the same run as the step. Two floors:",
        "by flops (issue 22's definition: every lane of a packed instruction is a flop at the scalar",
        "rate; a packed instruction does two in one slot, so this floor is not a lower bound), and by",
        "arithmetic instructions (each takes an issue slot whether scalar or packed: a lower bound on",
        "this code as compiled, since divisions count as one slot and nothing else counts). Neither",
        "says anything of the critical path (four dependent stages, the solve, division latency).",
        "",
        "| | value |",
        "| --- | ---: |",
        f"| flops a step: adds, subtracts, multiplies | {per_step.flops['add_mul']:.0f} |",
        f"| flops a step: divisions, square roots | {per_step.flops['div_sqrt']:.0f} |",
        f"| flops a step: fused multiply-adds (x2) | {per_step.flops['fused']:.0f} |",
        f"| arithmetic instructions a step (scalar and packed) | {instruction_total:.0f} |",
        f"| floor rate, scalar adds and multiplies a ns | {rate:.2f} |",
        f"| the step, ns (criterion) | {step_ns:.0f} |",
        f"| floor by flops, ns: **the step over it** | {by_flops:.0f}: **{step_ns / by_flops:.2f}x** |",
        f"| floor by arithmetic instructions, ns: **the step over it** | {by_slots:.0f}: **{step_ns / by_slots:.2f}x** |",
    ]


def counts_section(quick: bool) -> list[str]:
    if shutil.which("valgrind") is None:
        return ["valgrind is not installed here: no instruction counts (`apt install valgrind`)."]
    for package, example in sorted({(c[2], c[1]) for c in COUNTS}):
        run(["cargo", "build", "--release", "--quiet", "-p", package, "--example", example])
    steps = (2_000, 6_000) if quick else (10_000, 30_000)
    lines = [
        f"Callgrind, instructions a step ({steps[1]} minus {steps[0]} steps; 1 ms steps, Fig. 5's move):",
        "",
        "| case | instructions a step |",
        "| --- | ---: |",
    ]
    for label, example, package, before, after in COUNTS:
        per_step = instructions(example, package, before, after, steps)
        lines.append(f"| {label} | {per_step:.0f} |")
        print(f"  {label}: {per_step:.0f}", file=sys.stderr)
    return lines


def criterion_means() -> dict[str, tuple[float, float]]:
    """Every criterion benchmark's mean and its standard error, ns, by its full name."""
    means = {}
    for estimates in sorted((ROOT / "target" / "criterion").glob("**/new/estimates.json")):
        name = json.loads((estimates.parent / "benchmark.json").read_text())["full_id"]
        mean = json.loads(estimates.read_text())["mean"]
        means[name] = (mean["point_estimate"], mean["standard_error"])
    return means


def criterion_section(quick: bool) -> list[str]:
    command = ["cargo", "bench", "--quiet", "--bench", "model", "--bench", "closed_loop", "--"]
    if quick:
        command.append("--quick")
    run(command)
    means = criterion_means()
    return [
        "The mean time of one iteration (a benchmark's iteration is what `benches/model.rs` and",
        "`benches/closed_loop.rs` say: one evaluation, one step, or one whole run).",
        "",
        "| benchmark | mean, ns | standard error, ns |",
        "| --- | ---: | ---: |",
        *(f"| {name} | {mean:.4g} | {error:.2g} |" for name, (mean, error) in means.items()),
        "",
        "### The plant step against the CPU's floor",
        "",
        *floor_section(quick, {name: mean for name, (mean, _) in means.items()}),
    ]


def python_section(quick: bool) -> list[str]:
    lines: list[str] = []
    env = {**os.environ, "PYTHONPATH": str(ROOT / "benches")}
    for script in PYTHON_BENCHES:
        extra = QUICK_ARGS.get(script, []) if quick else []
        args = [sys.executable, str(ROOT / "benches" / script), *extra]
        out = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, env=env)
        lines += [f"### `python benches/{' '.join([script, *extra])}`", "", "```text"]
        lines += (out.stdout.rstrip() or "(no output)").splitlines()
        if out.returncode != 0:
            lines += [f"(exited with {out.returncode})", *out.stderr.strip().splitlines()[-20:]]
        lines += ["```", ""]
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and samples (a smoke run)")
    parser.add_argument("--out", default=str(ROOT / "benches" / "results.md"), help="the file written")
    parser.add_argument(
        "--skip", default="", help="comma-separated sections to leave out: counts, criterion, python"
    )
    args = parser.parse_args()
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    unknown = skip - {"counts", "criterion", "python"}
    if unknown:
        parser.error(f"--skip {', '.join(sorted(unknown))}: the sections are counts, criterion, python")
    text = [
        "# Benchmark results",
        "",
        "Generated by `python benches/run_all.py`; do not edit (run it again). `benches/README.md` says",
        "what each benchmark measures and how each number moved.",
        "",
        *machine(),
        "",
    ]
    for name, title, make in (
        ("counts", "Instruction counts", counts_section),
        ("criterion", "Criterion", criterion_section),
        ("python", "From Python", python_section),
    ):
        if name in skip:
            continue
        print(f"{title} ...", file=sys.stderr)
        text += [f"## {title}", "", *make(args.quick), ""]
    Path(args.out).write_text("\n".join(text).rstrip() + "\n")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
