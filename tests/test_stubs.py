"""The type stubs of the extension agree with what it exports (mypy.stubtest)."""

import subprocess
import sys

import pytest


def test_core_stub_matches_the_extension():
    pytest.importorskip("mypy")
    result = subprocess.run(
        # Every name the extension exports must be in the stub (no --ignore-missing-stub), and
        # the stub's __all__ is the extension's.
        [sys.executable, "-m", "mypy.stubtest", "offshore_crane._core"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
