"""Fuzzing the two readers of user files: the TOML scenario loader and the measured-motion CSV
reader. Every outcome must be a result or one of the package's named errors (never another
exception), and a result must hold no NaN or inf where the simulation would read it.

The budgets are small (a few seconds each) so that the suite stays fast; for a longer hunt set
the number of examples per test in the environment: ``FUZZ_EXAMPLES=2000 pytest tests/test_fuzz.py``.
"""

import contextlib
import json
import math
import os
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import offshore_crane as oc
from offshore_crane import config, sea

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "200"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


# --- TOML ----------------------------------------------------------------------------------


def toml_value(v):
    """A value as TOML (inline tables and arrays; enough for the loader's schema)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_value(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_document(d):
    return "".join(f"{toml_value(k)} = {toml_value(v)}\n" for k, v in d.items())


text = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [0.0, -0.0, 1e-300, 5e-324, 1e-7, 1e-3, 0.002, 0.5, 1.0, 2.0, 15.0, 40.0, 1e12, 1e300, -1.0, -1e-3]
    ),
)
integers = st.one_of(st.integers(-(2**63), 2**63 - 1), st.sampled_from([0, 1, 2, 3, 5, 9, 100, 100_000, -1]))
scalars = st.one_of(floats, integers, st.booleans(), text)
numbers = st.one_of(floats, integers)
triples = st.one_of(st.lists(numbers, min_size=0, max_size=4), st.lists(numbers, min_size=3, max_size=3))
values = st.one_of(scalars, triples, st.lists(st.booleans(), max_size=4))
unknown_keys = st.text(alphabet=string.ascii_letters + "_", min_size=1, max_size=8)


# Plausible values by key: most draws use them (so that many files load and the checks behind
# the first problems are reached too), scaled now and then by a hostile factor; the rest draw
# a value of any kind.
PLAUSIBLE = {
    "duration": [0.5, 1.0, 2.0],
    "dt": [0.002, 0.005, 0.01],
    "control_period": [0.01, 0.004],
    "control_mode": ["sampled", "continuous"],
    "motion_reference_unit": [True, False],
    "initial_sway": [[0.01, -0.02]],
    "title": ["t"],
    "description": ["d"],
    "figure": ["fig", "a.b"],
    "ship_figure": ["ship"],
    "ship_title": ["s"],
    "start": [[0.0, 0.0, 10.0]],
    "target": [[5.0, 10.0, 8.0], [1.0, 1.0, 12.0]],
    "start_time": [0.0, 0.5],
    "shaper": ["zvd", "none", "ei", "scheduled-zvd", "zv", "zvdd"],
    "frequency_from": ["initial", "target", "mean"],
    "damping_ratio": [0.0, 0.02],
    "ei_tolerance": [0.05],
    "shape_axes": [[True, True, False], [True, True, True]],
    "trolley_mass": [6000.0],
    "payload_mass": [20000.0, 5000.0],
    "height": [10.0],
    "gravity": [9.81],
    "lambda": [[1.8, 1.8, 0.8]],
    "k1": [24.0],
    "k2": [-24.0],
    "switching_gain": [[5000.0, 9000.0, 3000.0]],
    "boundary_layer": [0.01],
    "gamma": [[500.0, 500.0, 500.0], 3.3],
    "band": [0.05],
    "alpha": [[100.0, 100.0, 100.0]],
    "filter_time_constant": [0.05],
    "relaxation_time": [1.0],
    "initial_gain": [[1000.0, 1000.0, 1000.0]],
    "kp": [[1e5, 1e5, 2e7]],
    "kd": [[1e5, 1e5, 1e6]],
    "ku1": [-5e5],
    "ku2": [5e5],
    "code": [1, 3, 4, 6],
    "hs": [0.88, 2.0],
    "tp": [7.5, 9.0],
    "heading_deg": [135.0, 0.0],
    "spreading": [2.0],
    "seed": [0, 1],
    "n_components": [20, 50],
    "forward_speed": [0.0, 2.0],
    "time": [0.5],
    "force": [[1000.0, 0.0, 0.0]],
    "shape": ["half-sine", "rectangular"],
    "mean_speed": [12.0],
    "direction_deg": [90.0],
    "turbulence_intensity": [0.1],
    "drag_coefficient": [1.2],
    "area": [15.7],
    "angle_unit": ["deg", "rad"],
    "length_unit": ["m", "cm"],
    "time_unit": ["s", "ms"],
    "roll_positive": ["port-down", "starboard-down"],
    "pitch_positive": ["bow-down"],
    "heave_positive": ["up"],
    "max_gap": [1.0],
    "cutoff_frequency": [1.0, 0.5],
    "sentinels": [[], [-9999.0]],
    "min_samples": [10],
    "smoothing": [0.01, "gcv"],
}
HOSTILE = [1, 1, 1, 1, 1, 1, 0, -1, 1e-300, 1e300, float("nan"), float("inf")]


def one_in(n):
    """True about once in n draws; False is the plain case, which hypothesis shrinks towards."""
    return st.sampled_from([False] * (n - 1) + [True])


def _scaled(v, factor):
    if isinstance(v, bool) or not isinstance(v, (int, float, list)):
        return v
    if isinstance(v, list):
        return [_scaled(x, factor) for x in v]
    out = v * factor
    return int(out) if isinstance(v, int) and math.isfinite(out) and abs(out) < 2**62 else float(out)


def value_for(key):
    plausible = PLAUSIBLE.get(key)
    if plausible is None:
        return values
    good = st.tuples(st.sampled_from(plausible), st.sampled_from(HOSTILE)).map(lambda p: _scaled(*p))
    return one_in(8).flatmap(lambda bad: values if bad else good)


def table(schema, extra=None):
    """A table drawing some keys of a schema, each with a value (mostly plausible), plus now
    and then an unknown key."""
    keys = sorted(k for k in schema if schema[k] is not None) if isinstance(schema, dict) else list(schema)
    known = st.fixed_dictionaries({}, optional={k: value_for(k) for k in keys})
    unknown = one_in(10).flatmap(
        lambda bad: st.dictionaries(unknown_keys, values, min_size=1, max_size=1) if bad else st.just({})
    )
    return st.tuples(known, unknown).map(lambda p: {**p[1], **p[0]})


def controller():
    kind = st.sampled_from(list(config.CONTROLLER_KEYS) * 4 + ["lqr", ""])
    return kind.flatmap(
        lambda k: table(config.CONTROLLER_KEYS.get(k, {})).map(lambda t, k=k: {"kind": k, **t})
    )


def ship():
    kind = st.sampled_from(["none", "sea-state", "sea-state", "jonswap", "measured", "measured", "waves"])

    def build(k):
        schema = {
            key: v
            for key, v in config.SHIP_KEYS.get(k, {}).items()
            if key not in ("file", "rao_file", "vessel")
        }
        fixed = {
            "measured": {
                "file": "motion.csv",
                "heave": "heave_cm",
                "roll": "roll_deg",
                "pitch": "pitch_deg",
                "length_unit": "cm",
            },
            "sea-state": {"code": 3},
            "jonswap": {"hs": 1.0, "tp": 8.0},
        }.get(k, {})
        return table(schema).map(lambda t: {"kind": k, **fixed, **t})

    return kind.flatmap(build)


def run():
    return st.fixed_dictionaries(
        {
            "label": st.one_of(st.sampled_from(["TP-SMC", "ASMC", "A", "TP_SMC", "B"]), text),
            "controller": controller(),
        },
        optional={
            "move": table(config.MOVE_KEYS),
            "plant": table(config.PLANT_KEYS),
            **{k: value_for(k) for k in config.COMMON_KEYS},
        },
    )


documents = st.fixed_dictionaries(
    {
        "run": st.sampled_from(["runs"] * 8 + ["none", "any"]).flatmap(
            lambda kind: {
                "runs": st.lists(run(), min_size=1, max_size=3),
                "none": st.just([]),
                "any": values,
            }[kind]
        )
    },
    optional={
        **{k: value_for(k) for k in config.TOP_KEYS},
        "plant": table(config.PLANT_KEYS),
        "move": table(config.MOVE_KEYS),
        "ship": ship(),
        "payload_force": st.lists(
            st.sampled_from(list(config.FORCE_KEYS) * 3 + ["gust"]).flatmap(
                lambda k: table(config.FORCE_KEYS.get(k, {})).map(lambda t, k=k: {"kind": k, **t})
            ),
            max_size=2,
        ),
        "paper": st.dictionaries(text, st.one_of(table(config.PAPER_METRICS), values), max_size=2),
    },
)


def check_experiment(e):
    """A loaded experiment holds nothing that is not finite where a run would read it."""
    assert e.runs
    for label, s in e.runs:
        assert math.isfinite(s.duration) and s.duration > 0 and math.isfinite(s.dt) and s.dt > 0, label
        times = np.linspace(s.t0, s.t0 + s.duration, 5)
        r = s.move.plan(s.plant.gravity).sample(times)
        assert (
            np.all(np.isfinite(r.position))
            and np.all(np.isfinite(r.velocity))
            and np.all(np.isfinite(r.acceleration))
        )
        for source in (s.ship, s.payload_force):
            if source is not None:
                assert np.all(np.isfinite(source.sample(times)))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz_toml")
    (path / "motion.csv").write_text(sea.EXAMPLE_FILE.read_text())
    return path


@FUZZ
@given(doc=documents)
# Found by this test: a run's shaper that is not a name (an array) was put in a set of the
# shapers that read the shared move keys, and the loader raised TypeError.
@example(
    doc={
        "run": [
            {
                "label": "TP-SMC",
                "controller": {"kind": "tp-smc"},
                "move": {"ei_tolerance": 0.05, "duration": 0.5, "shaper": []},
            }
        ]
    }
)
# The documents draw the deprecated controller kinds too; their warning is tested in test_control.
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_the_loader_gives_an_experiment_or_a_scenario_error(folder, doc):
    path = folder / "fuzz.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    try:
        e = config.load_scenario(path)
    except config.ScenarioError as err:
        assert err.problems and all(line.startswith(f"  {path}: ") for line in str(err).splitlines()[1:])
        return
    check_experiment(e)


@FUZZ
@given(
    raw=st.one_of(
        st.binary(max_size=200), st.text(max_size=200).map(lambda t: t.encode("utf-8", "surrogatepass"))
    )
)
def test_the_loader_survives_any_bytes(folder, raw):
    path = folder / "bytes.toml"
    path.write_bytes(raw)
    with contextlib.suppress(config.ScenarioError):
        config.load_scenario(path)


# --- CSV -----------------------------------------------------------------------------------


def number_cell():
    return st.one_of(
        st.floats(-200, 200).map(repr),
        st.floats(allow_nan=True, allow_infinity=True).map(lambda v: f"{v:g}"),
        st.sampled_from(
            [
                "-9999",
                "9999",
                "-999",
                "nan",
                "inf",
                "",
                " ",
                "x",
                "1e400",
                "90",
                "-90.0001",
                "105",
                "1_0",
                " 3.5 ",
                "0x1",
            ]
        ),
    )


def rarely(draw, n=8):
    """True about once in n draws (hypothesis leans towards the first element of a sample,
    the plain case, and shrinks towards it)."""
    return draw(one_in(n))


@st.composite
def csv_files(draw):
    names = ["time", "heave", "roll", "pitch", "dz"]
    header = (
        names
        if not rarely(draw, 5)
        else draw(
            st.one_of(st.permutations([*names, "note"]), st.lists(st.sampled_from([*names, ""]), max_size=6))
        )
    )
    n = draw(st.integers(0, 12)) if rarely(draw, 5) else draw(st.integers(10, 60))
    steps = [
        draw(st.sampled_from([0.0, -0.1, 2.0, 1e-12, 0.37])) if rarely(draw, 100) else 0.1 for _ in range(n)
    ]
    start = draw(st.sampled_from([0.0, 9990.0, -9999.0, 123.456, 1e17]))
    t = start + np.cumsum([0.0, *steps[:-1]]) if n else np.array([])
    amplitude = draw(st.sampled_from([1.0] * 6 + [30.0, 1e-9, 1e150, 1e300]))
    lines = [",".join(header)]
    for i in range(n):
        cells = []
        for name in header:
            if name == "time":
                cells.append(draw(number_cell()) if rarely(draw, 300) else repr(float(t[i])))
            elif rarely(draw, 200):
                cells.append(draw(number_cell()))
            else:
                cells.append(repr(amplitude * draw(st.floats(-1, 1))))
        if rarely(draw, 400):
            cells = cells[:-1]
        lines.append(",".join(cells))
        if rarely(draw, 15):
            lines.append("" if rarely(draw, 2) else ",,")
    body = "\n".join(lines) + "\n"
    encoding = draw(st.sampled_from(["utf-8"] * 6 + ["utf-8-sig", "latin-1"]))
    if encoding == "latin-1":
        body = body.replace("time", "tim\u00e9", 1)
    return body.encode(encoding, "replace")


def option(plausible, hostile):
    return one_in(10).flatmap(lambda bad: hostile if bad else st.sampled_from(plausible))


options = st.fixed_dictionaries(
    {},
    optional={
        "angle_unit": option(["deg", "rad"], st.just("grad")),
        "length_unit": option(["m", "cm"], st.just("mm")),
        "time_unit": option(["s", "ms"], st.just(7)),
        "roll_positive": option(["port-down", "starboard-down"], st.just("up")),
        "sentinels": option(
            [(), (-9999.0,), [0.5, -999.0]], st.one_of(st.just("none"), st.lists(floats, max_size=3))
        ),
        "max_gap": option([1.0, 0.5, 3.0], floats),
        "min_samples": option([5, 10, 20], st.one_of(st.integers(-2, 100), st.just(5.0), st.just(True))),
        "cutoff_frequency": option(
            [1.0, 0.2, 3.0], st.one_of(st.sampled_from([1e-9, 1e9, 1e-300, 1e300]), floats)
        ),
        "smoothing": option(
            [None, 0.01, 1e-6, 100.0], st.one_of(st.sampled_from(["gcv", "auto", 1e-300, 1e300]), floats)
        ),
        "heave_rate": option(["dz"], st.sampled_from(["heave", "nowhere", ""])),
    },
)


@FUZZ
@given(content=csv_files(), kwargs=options)
def test_the_csv_reader_gives_a_record_or_a_named_error(tmp_path, content, kwargs):
    path = tmp_path / "motion.csv"
    path.write_bytes(content)
    try:
        rec = sea.read_ship_motion_csv(path, **kwargs)
    except sea.MotionFileError as err:
        assert str(err).startswith(str(path))
        return
    except oc.InvalidInputError:
        return
    assert math.isfinite(rec.duration) and rec.duration > 0
    try:
        m = rec.sample(np.linspace(0, rec.duration, 9))
    except oc.InvalidInputError:
        return  # a record whose splines overflow says so when sampled
    assert m.shape == (9, 9) and np.all(np.isfinite(m))
    with pytest.raises(oc.InvalidInputError, match="covers 0 to"):
        rec.sample([2 * rec.duration + 1])
