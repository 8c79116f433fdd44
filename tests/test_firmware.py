"""The C interface (rust/ffi) from a C program, against the Python API."""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import offshore_crane as oc

ROOT = Path(__file__).resolve().parents[1]
FFI = ROOT / "rust" / "ffi"


@pytest.fixture(scope="module")
def c_program(tmp_path_factory):
    """examples/c/tpsmc_still_water.c compiled with gcc against the release static library."""
    for tool in ("cargo", "gcc"):
        assert shutil.which(tool), f"{tool} is needed to build the C interface (README: a Rust toolchain and gcc)"
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=FFI, check=True)
    exe = tmp_path_factory.mktemp("c") / "tpsmc_still_water"
    subprocess.run(
        ["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FFI / 'include'}",
         str(ROOT / "examples" / "c" / "tpsmc_still_water.c"), str(FFI / "target" / "release" / "liboffshore_crane_ffi.a"),
         "-lm", "-o", str(exe)],
        check=True,
    )
    return exe


def test_the_c_program_ends_where_the_python_api_does(c_program):
    out = subprocess.run([str(c_program)], capture_output=True, text=True, check=True).stdout
    assert f"offshore-crane C interface {oc.__version__}" in out and "arrived 1" in out
    q = np.array(re.search(r"final q  (.*)", out).group(1).split(), dtype=float)
    qd = np.array(re.search(r"final qd (.*)", out).group(1).split(), dtype=float)
    r = oc.simulate(oc.Scenario(duration=60.0))
    assert r.complete
    # The same arithmetic but for libm's exp and sin/cos against numpy's and the platform's:
    # the two agree to about 2e-15 m after 60 000 steps; 1e-12 is the bar the issue sets.
    np.testing.assert_allclose(q, r.final_q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, r.final_qd, rtol=0, atol=1e-12)


def test_the_shared_library_exports_the_headers_functions_and_nothing_else(c_program):
    # c_program built the release libraries. rust_eh_personality, which only satisfies the
    # precompiled core's reference, is defined hidden: it links but is not exported.
    assert shutil.which("nm"), "nm is needed (binutils, which gcc's linker comes with)"
    out = subprocess.run(["nm", "-D", "--defined-only", str(FFI / "target" / "release" / "liboffshore_crane_ffi.so")],
                         capture_output=True, text=True, check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["T"]}
    header = (FFI / "include" / "offshore_crane.h").read_text()
    declared = set(re.findall(r"\b(oc_[a-z0-9_]+)\(", header))
    assert exported == declared and len(declared) >= 14
