"""``offshore-crane tune``: a controller's gains tuned over a tuning file's seas."""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from .._core import InvalidInputError
from .options import command, shipped_or_path, threads

CHECKPOINT = "checkpoint.json"
"""The search's state after its last generation, in ``--out``."""


def tune_file(args: argparse.Namespace) -> int:
    """Tunes the gains of a tuning file's controller over its training seas."""
    from ..io.files import write_atomic, write_csv
    from ..studies.tuning import TUNING_DIR, effective_weights, load_tuning

    path = shipped_or_path(args.tuning, TUNING_DIR)
    t = load_tuning(path)
    o = t.options
    out = Path(args.out) if args.out is not None else None
    from .. import __version__
    from ..config import read_toml

    # A checkpoint belongs to this file and this version: another version's runs may differ in
    # their last bits, and a replay would mix them with new ones. The number of generations is
    # not part of it: the search's first generations do not depend on it, so a resumed search
    # may be given more.
    document = read_toml(path, "tuning")
    document.get("tune", {}).pop("maxiter", None)
    canonical = json.dumps(document, sort_keys=True, default=repr)
    identity = hashlib.sha256(f"{canonical}\0{__version__}".encode()).hexdigest()
    resume = None
    if args.resume:
        if out is None:
            raise InvalidInputError("--resume continues the search stored in --out DIR: give --out")
        resume = _checkpoint(out, identity)
    elif out is not None and (out / CHECKPOINT).exists():
        raise InvalidInputError(
            f"--out {str(out)!r} holds a search already ({CHECKPOINT}): add --resume to continue it, or give "
            "another folder"
        )
    print(
        f"tuning {t.label} over {len(t.train)} training seas ({len(t.held_out)} held out"
        + (f", {len(t.held_out_conditions)} in held-out conditions" if t.held_out_conditions else "")
        + "), "
        f"{o['maxiter']} generations of {o['popsize']} candidates per gain (at least 5)"
        + (f", from generation {resume['generation']} stored in {out}/" if resume else "")
    )

    def checkpoint(state: dict[str, Any]) -> None:
        if out is not None:
            text = json.dumps({"tuning_file_sha256": identity, **state})
            write_atomic(out, CHECKPOINT, lambda f: f.write(text.encode("utf-8")))

    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    try:
        r = _tune(t, args.threads, checkpoint, resume)
    except KeyboardInterrupt:
        if out is not None and (out / CHECKPOINT).is_file():
            print(
                f"\noffshore-crane: interrupted: the search so far is in {out / CHECKPOINT}; run the same command "
                "with --resume to continue it",
                file=sys.stderr,
            )
            return 130
        raise
    replayed = " (this invocation's: a resumed search replays the stored ones without running them)"
    print(
        f"{r.runs} runs in {time.perf_counter() - started:.1f} s{replayed if resume else ''}; "
        f"{len(r.history)} generations of {r.population} candidates"
    )
    if r.stopped:
        print(f"stopped before generation {o['maxiter']}: {r.stopped}")
    print(
        f"{t.options['objective']} objective on the training seas: {r.train_initial:.5g} -> {r.train_tuned:.5g}"
    )
    if t.held_out:
        print(
            f"{t.options['objective']} objective on the held-out seas: {r.held_out_initial:.5g} -> {r.held_out_tuned:.5g}"
        )
    if t.held_out_conditions:
        print(
            f"{t.options['objective']} objective in the held-out conditions: "
            f"{r.held_out_conditions_initial:.5g} -> {r.held_out_conditions_tuned:.5g}"
        )
    snippet = _snippet(t.label, r.controller, t.source)
    print("the tuned controller, as a scenario file's [[run]]:\n")
    print(snippet)
    if out is not None:
        import pandas as pd

        write_atomic(out, "tuned.toml", lambda f: f.write(snippet.encode("utf-8")))
        history = pd.DataFrame({"generation": range(1, len(r.history) + 1), "best_objective": r.history})
        write_csv(out, "history.csv", history)
        summary = {
            "tuning_file": t.source,
            "gains": r.gains,
            "objective": {
                "train_initial": r.train_initial,
                "train_tuned": r.train_tuned,
                "held_out_initial": r.held_out_initial,
                "held_out_tuned": r.held_out_tuned,
                "held_out_conditions_initial": r.held_out_conditions_initial,
                "held_out_conditions_tuned": r.held_out_conditions_tuned,
            },
            "runs": r.runs,
            "generations": len(r.history),
            "population": r.population,
            "stopped_early": r.stopped or None,
            # The weights scored with: a file without them is scored with the defaults.
            "options": {k: v for k, v in o.items() if k != "gains"}
            | {"gains": o["gains"], "weights": effective_weights(o["weights"], o["objective"])},
        }
        text = json.dumps(_finite_or_null(summary), indent=2, default=list)
        write_atomic(out, "result.json", lambda f: f.write(text.encode("utf-8")))
        print(f"\nwrote tuned.toml, history.csv, result.json and {CHECKPOINT} to {out}/")
    return 0


def _tune(t: Any, threads: int | None, checkpoint: Any, resume: Any) -> Any:
    """The search a tuning file asks for, with its options."""
    from ..studies.tuning import tune

    o = t.options
    return tune(
        t.controller,
        t.train,
        held_out=t.held_out,
        held_out_conditions=t.held_out_conditions,
        gains=o["gains"],
        weights=o["weights"],
        force_limits=o["force_limits"],
        force_tolerance=o["force_tolerance"],
        maxiter=o["maxiter"],
        popsize=o["popsize"],
        seed=o["seed"],
        objective=o["objective"],
        threads=threads,
        checkpoint=checkpoint,
        resume=resume,
        progress=True,
    )


def _checkpoint(out: Path, identity: str) -> dict[str, Any]:
    """The stored search state of this tuning file, or a clear error."""
    path = out / CHECKPOINT
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidInputError(f"--resume: {path} does not exist (a search with --out stores it)") from None
    except (OSError, ValueError) as e:
        raise InvalidInputError(f"--resume: {path} cannot be read as a checkpoint ({e})") from None
    keys = {"tuning_file_sha256", "generation", "evaluations", "history"}
    if not isinstance(state, dict) or not keys <= set(state):
        raise InvalidInputError(f"--resume: {path} is not a checkpoint of offshore-crane tune")
    if state["tuning_file_sha256"] != identity:
        raise InvalidInputError(
            f"--resume: {path} is the search of another tuning file (or of this one before it changed)"
        )
    return state


def _finite_or_null(v: Any) -> Any:
    """JSON's null for a NaN (no held-out seas), everywhere in a summary."""
    if isinstance(v, float) and v != v:
        return None
    if isinstance(v, dict):
        return {k: _finite_or_null(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite_or_null(x) for x in v]
    return v


def _snippet(label: str, controller: Any, source: str) -> str:
    """The tuned controller as a ``[[run]]`` of a scenario file, its keys the file's own (and
    its ``model`` table, if it believes in a model of its own)."""
    spec = controller.spec()
    parts = [f"kind = {json.dumps(spec.pop('kind'))}"]
    for key, value in spec.items():
        numbers = value if isinstance(value, list) else [value]
        text = ", ".join(repr(float(v)) for v in numbers)
        parts.append(f"{key} = [{text}]" if isinstance(value, list) else f"{key} = {text}")
    model = getattr(controller, "model", None)
    if model is not None:
        fields = ("trolley_mass", "payload_mass", "height", "gravity")
        parts.append("model = { " + ", ".join(f"{f} = {getattr(model, f)!r}" for f in fields) + " }")
    return (
        f"# tuned by offshore-crane tune {source}\n"
        f"[[run]]\nlabel = {json.dumps(label + ' (tuned)')}\ncontroller = {{ {', '.join(parts)} }}\n"
    )


SUMMARY = "tune a controller's gains over many seas (differential evolution)"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = """\
Tunes the gains of the one [[run]] controller of a tuning file (a scenario file
in a random sea with a [tune] table: seed, train_seeds, held_out_seeds,
maxiter, popsize, gains, weights, force_limits, force_tolerance,
objective, conditions, held_out_conditions; docs/control.md, 'Tuning') over its training seas (and
conditions drawn from the ranges of [tune.conditions]), each generation one
parallel batch, and reports the objective on the training seas, the held-out
seas and the held-out conditions before and after, and the
tuned controller as a scenario file's [[run]]. With --out DIR it writes that
snippet (tuned.toml), every generation's best objective (history.csv), the
numbers (result.json) and, after every generation, the search's state
(checkpoint.json), from which --resume continues an interrupted search.

example:
  offshore-crane tune my_tuning.toml --out tuned
more:
  offshore-crane tune my_tuning.toml --out tuned --resume"""
"""What ``offshore-crane tune --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``tune`` command."""
    p = command(commands, "tune", tune_file, SUMMARY, DESCRIPTION)
    p.add_argument("tuning", help="the tuning file (TOML), or the name of a shipped one (tune_sea_state_4)")
    p.add_argument("--threads", type=threads, default=None, help="threads, 1 to 4096 (default: all cores)")
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="write tuned.toml, history.csv, result.json and the checkpoint into DIR (default: print only)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the search stored in --out DIR from its last generation",
    )
