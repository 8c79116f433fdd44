"""Regenerates tests/data/reproduce_quick_metrics.json, the regression pin of
``offshore-crane reproduce --quick``.

tests/test_cli.py::test_reproduce_quick_metrics_are_pinned checks every metric, the final
time and the final state of every run of the quick reproduction against this file to 1e-12
relative, and the status of each run exactly. When a change of the numbers is intended (a model, controller,
planner or sea-state change), regenerate the file and commit it with that change, saying why
the numbers moved:

    python tools/pin_reproduce_quick.py

(run from the repository root, with the package installed: pip install -e '.[test]').
"""

import json
from pathlib import Path
from typing import Any

from offshore_crane.config import shipped_scenarios
from offshore_crane.studies.reproduce import QUICK, pinned_metrics, run_experiments

PIN = Path(__file__).resolve().parents[1] / "tests" / "data" / "reproduce_quick_metrics.json"


def main() -> None:
    results = run_experiments(shipped_scenarios(), dict(QUICK))
    pin: dict[str, Any] = {
        "command": "offshore-crane reproduce --quick",
        "overrides": QUICK,
        "experiments": pinned_metrics(results),
    }
    PIN.parent.mkdir(parents=True, exist_ok=True)
    PIN.write_text(json.dumps(pin, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    runs = sum(len(v) for v in pin["experiments"].values())
    print(f"wrote {PIN} ({len(pin['experiments'])} experiments, {runs} runs)")


if __name__ == "__main__":
    main()
