"""The C interface (rust/ffi) from a C program, against the Python API."""

import os
import re
import shutil
import subprocess
import sys
import textwrap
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
        assert shutil.which(tool), (
            f"{tool} is needed to build the C interface (README: a Rust toolchain and gcc)"
        )
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=FFI, check=True)
    exe = tmp_path_factory.mktemp("c") / "tpsmc_still_water"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-pedantic",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{FFI / 'include'}",
            str(ROOT / "examples" / "c" / "tpsmc_still_water.c"),
            str(FFI / "target" / "release" / "liboffshore_crane_ffi.a"),
            "-lm",
            "-o",
            str(exe),
        ],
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
    out = subprocess.run(
        ["nm", "-D", "--defined-only", str(FFI / "target" / "release" / "liboffshore_crane_ffi.so")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["T"]}
    header = (FFI / "include" / "offshore_crane.h").read_text()
    declared = set(re.findall(r"\b(oc_[a-z0-9_]+)\(", header))
    assert exported == declared and len(declared) >= 14


CTYPES_FUZZ = textwrap.dedent(
    """
    import ctypes, re, sys
    import numpy as np
    lib = ctypes.CDLL(sys.argv[1])
    D3, D2 = ctypes.c_double * 3, ctypes.c_double * 2

    class Params(ctypes.Structure):
        _fields_ = [(n, ctypes.c_double) for n in ("trolley_mass", "payload_mass", "height", "gravity")]

    class Smc(ctypes.Structure):
        _fields_ = [("lam", D3), ("k1", ctypes.c_double), ("k2", ctypes.c_double), ("switching", D3), ("mu", ctypes.c_double)]

    class Asmc(ctypes.Structure):
        _fields_ = [("lam", D3), ("k1", ctypes.c_double), ("k2", ctypes.c_double), ("mu", ctypes.c_double), ("gamma", D3),
                    ("band", ctypes.c_double), ("alpha", D3), ("tf", ctypes.c_double), ("tr", ctypes.c_double), ("k0", D3)]

    class Move(ctypes.Structure):
        _fields_ = [("start", D3), ("target", D3), ("duration", ctypes.c_double), ("start_time", ctypes.c_double),
                    ("impulses", ctypes.c_uint32), ("amplitudes", ctypes.c_double * 16), ("times", ctypes.c_double * 16),
                    ("shaped", ctypes.c_uint8 * 3)]

    class Sensors(ctypes.Structure):
        _fields_ = [("time", ctypes.c_double), ("position", D3), ("velocity", D3), ("sway", D2), ("sway_rate", D2),
                    ("has_ship", ctypes.c_uint8), ("ship", ctypes.c_double * 9)]

    class Command(ctypes.Structure):
        _fields_ = [("force", D3), ("sliding", D3), ("gain", D3), ("arrived", ctypes.c_uint8)]

    # The storage's size, OC_CONTROLLER_WORDS of the header (its text is argv[4]).
    words = int(re.search(r"#define OC_CONTROLLER_WORDS ([0-9]+)", sys.argv[4]).group(1))
    Controller = ctypes.c_uint64 * words
    params = Params(); assert lib.oc_crane_params_default(ctypes.byref(params)) == 0
    move = Move(start=D3(0, 0, 10), target=D3(5, 10, 8), duration=15.0, impulses=1)
    move.amplitudes[0] = 1.0
    move.shaped[:] = [1, 1, 1]

    def made(kind):
        c = Controller()
        if kind == "smc":
            g = Smc(); assert lib.oc_smc_gains_paper(ctypes.byref(g)) == 0
            assert lib.oc_controller_init_smc(c, ctypes.byref(g), ctypes.byref(params), ctypes.byref(move), ctypes.c_double(1e-3)) == 0
        else:
            g = Asmc(); assert lib.oc_asmc_gains_paper(ctypes.byref(g)) == 0
            assert lib.oc_controller_init_asmc(c, ctypes.byref(g), ctypes.byref(params), ctypes.byref(move), ctypes.c_double(1e-3)) == 0
        return c

    def at_rest(t):
        return Sensors(time=t, position=D3(0, 0, 10))

    rng = np.random.default_rng(int(sys.argv[2]))
    magnitudes = np.array([0.0, 1e-300, 1.0, 1e3, 1e154, 1e300, 3e307, 1.7e308, np.inf, np.nan])
    tried = 0
    statuses = set()
    for kind in ("smc", "asmc"):
        for _ in range(int(sys.argv[3])):
            c, fresh = made(kind), made(kind)
            # A sample at rest with 0 to 3 of its 11 values replaced by hostile ones.
            values = np.array([0.0, 0, 0, 10, 0, 0, 0, 0, 0, 0, 0])
            where = rng.choice(11, rng.integers(0, 4), replace=False)
            values[where] = rng.choice(magnitudes, len(where)) * rng.choice([-1.0, 1.0], len(where))
            s = Sensors(time=values[0], position=D3(*values[1:4]), velocity=D3(*values[4:7]), sway=D2(*values[7:9]),
                        sway_rate=D2(*values[9:11]))
            out = Command()
            status = lib.oc_controller_update(c, ctypes.byref(s), ctypes.byref(out))
            statuses.add(status)
            assert 0 <= status <= 16, status
            if status == 0:
                assert all(np.isfinite(list(out.force) + list(out.sliding) + list(out.gain))), (kind, values)
            else:
                # Refused: the controller is as it was: the next good sample as a fresh one's.
                a, b = Command(), Command()
                assert lib.oc_controller_update(c, ctypes.byref(at_rest(1e-3)), ctypes.byref(a)) == 0
                assert lib.oc_controller_update(fresh, ctypes.byref(at_rest(1e-3)), ctypes.byref(b)) == 0
                assert list(a.force) == list(b.force) and list(a.gain) == list(b.gain), (kind, values)
            text = ctypes.create_string_buffer(256)
            assert lib.oc_controller_last_error(c, text, 256) == 0
            tried += 1
    # Gains with up to 2 values replaced by hostile ones: refused at init (3) or, accepted, a
    # controller whose updates are finite or a status (7), never an inf taken for a force.
    for kind, Gains, paper, init in (("smc", Smc, lib.oc_smc_gains_paper, lib.oc_controller_init_smc),
                                     ("asmc", Asmc, lib.oc_asmc_gains_paper, lib.oc_controller_init_asmc)):
        slots = [(n, i) for n, t in Gains._fields_ for i in range(getattr(t, "_length_", 1))]
        for _ in range(int(sys.argv[3]) // 3):
            g = Gains(); assert paper(ctypes.byref(g)) == 0
            for k in rng.choice(len(slots), rng.integers(1, 3), replace=False):
                name, i = slots[k]
                v = float(rng.choice(magnitudes) * rng.choice([-1.0, 1.0]))
                if hasattr(getattr(g, name), "_length_"):
                    getattr(g, name)[i] = v
                else:
                    setattr(g, name, v)
            c = Controller()
            status = init(c, ctypes.byref(g), ctypes.byref(params), ctypes.byref(move), ctypes.c_double(1e-3))
            assert status in (0, 3), (kind, status)
            statuses.add(status)
            if status == 0:
                moved = Sensors(time=0.0, position=D3(0.5, -0.5, 10), sway=D2(0.01, -0.01))
                for sample in (at_rest(0.0), moved):
                    out = Command()
                    status = lib.oc_controller_update(c, ctypes.byref(sample), ctypes.byref(out))
                    assert status in (0, 7), (kind, status)
                    if status == 0:
                        assert all(np.isfinite(list(out.force) + list(out.sliding) + list(out.gain))), kind
            tried += 1
    # Storage of random words, some with the first guard word forged: always refused.
    for i in range(200):
        c = Controller(*rng.integers(0, 2**63, words, dtype=np.uint64))
        if i % 2:
            c[0] = 0x6F635F637261_6E65
        assert lib.oc_controller_update(c, ctypes.byref(at_rest(0.0)), ctypes.byref(Command())) == 2
        assert lib.oc_controller_last_error(c, ctypes.create_string_buffer(64), 64) == 2
        tried += 1
    print(tried, sorted(statuses))
    """
)


def test_the_c_interface_survives_hostile_samples_and_storage(c_program):
    # In a subprocess, so that a crash is a failed test rather than a dead test run. 2 x 300
    # samples at rest with up to 3 values from magnitudes 0 to 1.7e308, infinities and NaN,
    # 2 x 100 gain sets with up to 2 such values, and 200 random storages: a status every time,
    # the controller unchanged by a refused sample.
    so = FFI / "target" / "release" / "liboffshore_crane_ffi.so"
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            CTYPES_FUZZ,
            str(so),
            "7",
            "300",
            (FFI / "include" / "offshore_crane.h").read_text(),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    tried, statuses = p.stdout.split(" ", 1)
    assert int(tried) == 1000
    # Accepted samples, non-finite inputs, refused gains (3) and results that overflow (7) were
    # all drawn.
    assert set(statuses.strip("[]\n").split(", ")) >= {"0", "3", "4", "7"}, statuses


def test_the_c_example_builds_with_the_pkg_config_file(c_program, tmp_path):
    # c_program built the release library; pkg-config gives the flags that link it.
    if shutil.which("pkg-config") is None:
        pytest.skip("pkg-config is not installed")
    flags = subprocess.run(
        ["pkg-config", "--cflags", "--libs", "offshore-crane"],
        env={**os.environ, "PKG_CONFIG_PATH": str(FFI)},
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    exe = tmp_path / "example"
    source = ROOT / "examples" / "c" / "tpsmc_still_water.c"
    subprocess.run(
        ["gcc", "-std=c99", "-pedantic", "-Werror", str(source), *flags, "-o", str(exe)], check=True
    )
    assert "arrived 1" in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout


C_PLANNER = textwrap.dedent(
    """
    import ctypes, json, sys
    lib = ctypes.CDLL(sys.argv[1])
    D3 = ctypes.c_double * 3

    class Move(ctypes.Structure):
        _fields_ = [("start", D3), ("target", D3), ("duration", ctypes.c_double), ("start_time", ctypes.c_double),
                    ("impulses", ctypes.c_uint32), ("amplitudes", ctypes.c_double * 16), ("times", ctypes.c_double * 16),
                    ("shaped", ctypes.c_uint8 * 3)]

    lib.oc_move_set_shaper.argtypes = [ctypes.POINTER(Move), ctypes.c_char_p] + [ctypes.c_double] * 3
    out = {}
    for name, omega, zeta in json.loads(sys.argv[2]):
        m = Move()
        status = lib.oc_move_set_shaper(ctypes.byref(m), name.encode(), omega, zeta, 0.05)
        out[f"{name} {omega} {zeta}"] = [status, list(m.amplitudes[: m.impulses]), list(m.times[: m.impulses])]
    print(json.dumps(out))
    """
)


def test_the_c_planner_gives_the_python_planners_impulses_to_the_bit(c_program):
    import json

    from offshore_crane.trajectory import shaper

    cases = [
        (name, w, z) for name in ("none", "zv", "zvd", "zvdd", "ei") for w, z in ((1.044, 0.0), (0.7, 0.02))
    ]
    so = FFI / "target" / "release" / "liboffshore_crane_ffi.so"
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            C_PLANNER,
            str(so),
            json.dumps([*cases, ("zvd", -1.0, 0.0), ("pid", 1.0, 0.0)]),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    for name, w, z in cases:
        status, amplitudes, times = got[f"{name} {w} {z}"]
        s = shaper(name, w, z, 0.05)
        assert status == 0 and amplitudes == s.amplitudes.tolist() and times == s.times.tolist(), (name, w, z)
    assert got["zvd -1.0 0.0"][0] == 3 and got["pid 1.0 0.0"][0] == 3  # OC_STATUS_INVALID_PARAMETER
