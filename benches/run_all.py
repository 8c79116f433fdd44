"""Every benchmark of the project in one run, written to ``benches/results.md`` with the machine
it ran on: the numbers ``benches/README.md`` quotes, regenerated instead of copied by hand.

    python benches/run_all.py [--quick] [--out benches/results.md] [--skip counts,criterion,python]

1. **Instruction counts** (callgrind; they repeat on a noisy machine, times do not): the closed
   loop's step for each law and timing, in still water and in a 200-component sea, with the
   hardware effects and with a landing watched (``benches/step_instructions.rs``), the firmware
   controller's update (``rust/core/examples/firmware_loop.rs``) and one FMU co-simulation step
   (``rust/fmu/examples/step_cost.rs``). Each count is the difference of two runs' totals over the
   difference of their step counts, so setup and process start cancel.
2. **Criterion times** (``cargo bench --bench model --bench closed_loop``): each benchmark's mean.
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


def criterion_section(quick: bool) -> list[str]:
    command = ["cargo", "bench", "--quiet", "--bench", "model", "--bench", "closed_loop", "--"]
    if quick:
        command.append("--quick")
    run(command)
    rows = []
    for estimates in sorted((ROOT / "target" / "criterion").glob("**/new/estimates.json")):
        name = str(estimates.parent.parent.relative_to(ROOT / "target" / "criterion"))
        mean = json.loads(estimates.read_text())["mean"]
        rows.append(f"| {name} | {mean['point_estimate']:.4g} | {mean['standard_error']:.2g} |")
    return [
        "The mean time of one iteration (a benchmark's iteration is what `benches/model.rs` and",
        "`benches/closed_loop.rs` say: one evaluation, one step, or one whole run).",
        "",
        "| benchmark | mean, ns | standard error, ns |",
        "| --- | ---: | ---: |",
        *rows,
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
