"""Every fenced Python example of README.md and docs/ runs as written, on a fresh machine, in
an empty folder (issue 19: a newcomer copies them)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXAMPLE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def examples() -> list[tuple[str, str]]:
    found = []
    for path in DOCUMENTS:
        for i, m in enumerate(EXAMPLE.finditer(path.read_text(encoding="utf-8"))):
            found.append((f"{path.relative_to(ROOT)}[{i}]", m.group(1)))
    return found


def test_the_docs_have_examples():
    # The test below would pass on none: README.md and four guides have one each today.
    assert len(examples()) >= 5


@pytest.mark.parametrize("name, code", examples(), ids=[name for name, _ in examples()])
def test_every_python_example_in_the_docs_runs_as_written(tmp_path, name, code):
    # Matplotlib without a display, as on a server; each example in a fresh interpreter.
    env = {"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env
    )
    assert p.returncode == 0, f"{name} failed:\n{p.stderr[-3000:]}"
