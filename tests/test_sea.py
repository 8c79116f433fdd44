"""Wave spectra, synthesized seas, the vessel's response, measured motion and payload forces."""

import re

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

import offshore_crane as oc
from offshore_crane import forces, sea


@pytest.mark.parametrize("hs, tp", [(0.88, 7.5), (1.88, 8.8), (5.0, 12.4)])
@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_spectra_integrate_to_hs_squared_over_16_and_peak_at_2pi_over_tp(hs, tp, gamma):
    f = (
        (lambda w: sea.jonswap_spectrum(w, hs, tp, gamma))
        if gamma != 1.0
        else (lambda w: sea.pierson_moskowitz_spectrum(w, hs, tp))
    )
    m0 = quad(lambda w: float(f(np.array([w]))[0]), 0, np.inf, limit=400)[0]
    assert m0 == pytest.approx(hs**2 / 16, rel=5e-3)
    wp = 2 * np.pi / tp
    w = np.linspace(0.5 * wp, 2 * wp, 200001)
    assert w[np.argmax(f(w))] == pytest.approx(wp, rel=1e-4)


def test_jonswap_with_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.1, 3, 50)
    np.testing.assert_allclose(
        sea.jonswap_spectrum(w, 2.0, 9.0, 1.0), sea.pierson_moskowitz_spectrum(w, 2.0, 9.0)
    )


def test_sea_state_presets():
    for code, state in sea.WMO_SEA_STATES.items():
        lo, hi = state.hs_range
        assert lo <= state.hs <= hi and state.code == code
    assert sea.PAPER_SEA_STATE_III.code == 3 and sea.PAPER_SEA_STATE_IV.code == 4
    with pytest.raises(oc.InvalidInputError, match="sea state code = 9"):
        sea.sea_state(9)


def test_a_long_record_has_the_right_height_and_spectrum():
    state = sea.PAPER_SEA_STATE_IV
    waves = sea.sea_state_waves(state, seed=11, n_components=1000)
    dt = 0.25
    t = np.arange(0, 3 * 3600, dt)
    eta = waves.elevation(t)
    assert 4 * eta.std() == pytest.approx(state.hs, rel=0.05)
    # Segments of 256 s: each Welch bin (0.025 rad/s) then holds about eight of the randomly
    # placed components, so the estimate averages over them.
    f, p = welch(eta, fs=1 / dt, nperseg=1024)
    omega, density = 2 * np.pi * f, p / (2 * np.pi)
    wp = 2 * np.pi / state.tp
    band = (omega > 0.7 * wp) & (omega < 2.5 * wp)
    expected = state.spectrum(omega[band])
    # Within 12 % of the peak density over the energetic band, and the same zeroth moment
    # to 5 %.
    rel = np.abs(density[band] - expected) / expected.max()
    assert rel.max() < 0.12
    assert np.trapezoid(density, omega) == pytest.approx(state.hs**2 / 16, rel=0.05)


def test_the_same_seed_gives_the_same_sea_and_another_does_not():
    a = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=5, spreading=4)
    b = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=5, spreading=4)
    c = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=6, spreading=4)
    t = np.linspace(0, 60, 601)
    for field in ("omega", "amplitude", "phase", "direction"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(a.phase, c.phase)
    np.testing.assert_array_equal(sea.ship_motion(a).sample(t), sea.ship_motion(b).sample(t))


def test_frequencies_fall_one_per_bin_and_do_not_repeat():
    w = sea.irregular_waves(lambda x: np.ones_like(x), 0.5, 2.5, seed=1, n_components=100)
    edges = np.linspace(0.5, 2.5, 101)
    assert np.all((w.omega >= edges[:-1]) & (w.omega < edges[1:]))
    assert np.unique(np.round(np.diff(w.omega), 12)).size > 50


def test_spreading_spreads_around_the_mean_heading():
    w = sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=3, heading_deg=135, spreading=2, n_components=4000)
    d = np.rad2deg(w.direction)
    assert abs(np.mean(d) - 135) < 3 and 20 < np.std(d) < 60
    # cos^2s with s = 2: E[cos(beta - beta0)] = s / (s + 1).
    assert np.mean(np.cos(w.direction - np.deg2rad(135))) == pytest.approx(2 / 3, abs=0.02)


def _direct_sum(rec, t):
    """The nine columns as the plain sum Re(sum c (i w)^n e^{i w t}), one time at a time."""
    we = rec.encounter_frequency
    phase = np.exp(1j * np.outer(t, we))
    return np.column_stack(
        [(phase @ (rec.coefficients[d] * (1j * we) ** n)).real for d in range(3) for n in range(3)]
    )


def test_ship_motion_derivatives_are_analytic():
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=8, heading_deg=120)
    rec = sea.ship_motion(waves, forward_speed=2.0)
    # A uniform grid of 5000 samples: three blocks of 2048 (the last one partial), so the
    # fast path of WaveShipMotion.sample (one rotation per block) is what is sampled.
    t = 10.0 + 0.01 * np.arange(5000)
    assert len(t) > 2 * 2048
    h = 1e-4
    m, plus, minus = rec.sample(t), rec.sample(t + h), rec.sample(t - h)
    for dof in range(3):
        v = 3 * dof
        scale = np.abs(m[:, v + 1]).max()
        np.testing.assert_allclose((plus[:, v] - minus[:, v]) / (2 * h), m[:, v + 1], atol=1e-6 * scale)
        np.testing.assert_allclose(
            (plus[:, v + 1] - minus[:, v + 1]) / (2 * h), m[:, v + 2], atol=1e-6 * np.abs(m[:, v + 2]).max()
        )
    # The block path against the direct sum: the largest difference measured is 4.4e-13 of
    # each column's peak (rounding in phases up to omega t ~ 200 rad); the bound is ten times
    # that.
    direct = _direct_sum(rec, t)
    for column in range(9):
        peak = np.abs(direct[:, column]).max()
        assert np.abs(m[:, column] - direct[:, column]).max() < 5e-12 * peak, column
    # Scattered (non-uniform) times take the other path: measured 2.5e-15, bound 1e-13.
    scattered = np.sort(np.random.default_rng(0).uniform(10, 50, 3000))
    got, direct = rec.sample(scattered), _direct_sum(rec, scattered)
    for column in range(9):
        assert np.abs(got[:, column] - direct[:, column]).max() < 1e-13 * np.abs(direct[:, column]).max(), (
            column
        )


def test_default_vessel_follows_long_waves_and_moves_as_documented():
    long = np.array([0.01])
    rao = sea.DEFAULT_VESSEL(long, np.array([np.pi / 2]))
    k = 0.01**2 / 9.81
    assert abs(rao[0, 0] - 1.0) < 1e-2
    assert abs(rao[1, 0] - (-1j * k)) < 2e-2 * k
    # docs/sea.md: significant amplitudes (2 sigma) of roll and pitch and the rms heave over
    # 1200 s at 2 Hz, heading 135 degrees, seed 1. Measured: Sea State III 0.4671 deg, 1.4160 deg,
    # 0.1940 m; Sea State IV 1.5803 deg, 2.7505 deg, 0.5232 m. The docs quote three digits; the
    # bound (0.5 %) is a few times their rounding, and the record is deterministic, so any change
    # of the waves, the vessel or the sampling shows.
    documented = {3: (0.467, 1.42, 0.194), 4: (1.58, 2.75, 0.523)}
    for state in (sea.PAPER_SEA_STATE_III, sea.PAPER_SEA_STATE_IV):
        m = sea.ship_motion(sea.sea_state_waves(state, seed=1, heading_deg=135)).sample(
            np.arange(0, 1200, 0.5)
        )
        roll, pitch = (np.rad2deg(2 * m[:, c].std()) for c in (3, 6))
        heave = m[:, 0].std()
        for got, want in zip((roll, pitch, heave), documented[state.code], strict=True):
            assert got == pytest.approx(want, rel=5e-3), (state.code, got, want)


def test_forward_speed_shifts_the_encounter_frequency():
    w = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=2, heading_deg=180)
    head = sea.ship_motion(w, forward_speed=3.0)
    np.testing.assert_allclose(head.encounter_frequency, w.omega + w.omega**2 / 9.81 * 3.0)


def _write_rao_csv(path, table, headings, omegas):
    with open(path, "w") as f:
        f.write(
            "frequency,heading,heave_amplitude,heave_phase,roll_amplitude,roll_phase,pitch_amplitude,pitch_phase\n"
        )
        for i, w in enumerate(omegas):
            for j, h in enumerate(headings):
                v = table[:, i, j]
                f.write(
                    f"{w},{h},"
                    + ",".join(
                        f"{abs(c) * (1 if d == 0 else 180 / np.pi)},{np.rad2deg(np.angle(c))}"
                        for d, c in enumerate(v)
                    )
                    + "\n"
                )


def test_rao_tables_round_trip_and_interpolate_real_and_imaginary_parts(tmp_path):
    omegas = np.linspace(0.2, 3.0, 15)
    headings = np.arange(0.0, 360.0, 45.0)
    # Real and imaginary parts linear in frequency: bilinear interpolation of them is exact,
    # where interpolating amplitude and phase would not be.
    w, h = np.meshgrid(omegas, headings, indexing="ij")
    base = (0.3 + 0.5 * w) + 1j * (0.8 - 0.4 * w)
    table_values = np.stack([base, 0.01 * base * np.cos(np.deg2rad(h)), 0.02 * base], axis=0)
    path = tmp_path / "raos.csv"
    _write_rao_csv(path, table_values, headings, omegas)
    table = sea.RAOTable.from_csv(path)
    np.testing.assert_allclose(table.values, table_values, rtol=1e-9, atol=1e-12)
    got = table(np.array([1.1, 2.35]), np.deg2rad([90.0, 180.0]))
    expected = (0.3 + 0.5 * np.array([1.1, 2.35])) + 1j * (0.8 - 0.4 * np.array([1.1, 2.35]))
    np.testing.assert_allclose(got[0], expected, rtol=1e-12)
    # Between 315 and 360 = 0 degrees the table wraps: the mean of the two columns.
    mid = table(np.array([1.0]), np.deg2rad([337.5]))
    ends = table(np.array([1.0, 1.0]), np.deg2rad([315.0, 0.0]))
    np.testing.assert_allclose(mid[1, 0], ends[1].mean(), rtol=1e-12)
    with pytest.raises(oc.InvalidInputError, match="outside the RAO table"):
        table(np.array([5.0]), np.array([0.0]))


def test_a_fine_rao_table_of_the_default_vessel_gives_its_motion(tmp_path):
    omegas = np.linspace(0.2, 4.5, 430)
    headings = np.arange(0.0, 360.0, 5.0)
    exact = np.stack(
        [sea.DEFAULT_VESSEL(omegas, np.full_like(omegas, np.deg2rad(h))) for h in headings], axis=2
    )
    path = tmp_path / "raos.csv"
    _write_rao_csv(path, exact, headings, omegas)
    table = sea.RAOTable.from_csv(path)
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=4, heading_deg=132)
    t = np.linspace(0, 60, 121)
    a, b = sea.ship_motion(waves, table).sample(t), sea.ship_motion(waves).sample(t)
    for column in (0, 3, 6):
        assert np.abs(a[:, column] - b[:, column]).max() < 0.02 * np.abs(b[:, column]).max()


def test_bad_rao_files_are_named(tmp_path):
    with pytest.raises(oc.InvalidInputError, match="does not exist"):
        sea.RAOTable.from_csv(tmp_path / "missing.csv")
    p = tmp_path / "partial.csv"
    p.write_text(
        "frequency,heading,heave_amplitude,heave_phase,roll_amplitude,roll_phase,pitch_amplitude,pitch_phase\n"
        "0.5,0,1,0,0,0,0,0\n0.6,0,1,0,0,0,0,0\n0.6,90,1,0,x,0,0,0\n"
    )
    with pytest.raises(oc.InvalidInputError, match="row 4, column 'roll_amplitude': 'x' is not a number"):
        sea.RAOTable.from_csv(p)


# Measured motion.


def _synthetic_record():
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=21, heading_deg=110)
    rec = sea.ship_motion(waves)
    t = np.arange(0, 60.0001, 0.05)
    return t, rec.sample(t), rec


def _write(path, t, columns, header):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for row in zip(t, *columns, strict=True):
            f.write(",".join(repr(float(v)) for v in row) + "\n")


@pytest.mark.parametrize(
    "options, transform",
    [
        (dict(), lambda m: (m[:, 0], np.rad2deg(m[:, 3]), np.rad2deg(m[:, 6]))),
        (dict(angle_unit="rad"), lambda m: (m[:, 0], m[:, 3], m[:, 6])),
        (
            dict(roll_positive="port-down", length_unit="cm"),
            lambda m: (100 * m[:, 0], -np.rad2deg(m[:, 3]), np.rad2deg(m[:, 6])),
        ),
        (
            dict(pitch_positive="bow-up", heave_positive="down"),
            lambda m: (-m[:, 0], np.rad2deg(m[:, 3]), -np.rad2deg(m[:, 6])),
        ),
    ],
)
def test_import_round_trips_units_and_conventions(tmp_path, options, transform):
    t, m, _ = _synthetic_record()
    path = tmp_path / "motion.csv"
    _write(path, t + 100.0, transform(m), ["time", "heave", "roll", "pitch"])
    got = sea.read_ship_motion_csv(path, **options)
    assert got.start_time == pytest.approx(100.0) and got.duration == pytest.approx(60.0)
    inner = np.linspace(5, 55, 201)
    sampled = got.sample(inner)
    truth = _synthetic_record()[2].sample(inner)
    for dof in range(3):
        v = 3 * dof
        scale = np.abs(truth[:, v]).max()
        np.testing.assert_allclose(sampled[:, v], truth[:, v], atol=2e-3 * scale)
        np.testing.assert_allclose(
            sampled[:, v + 1], truth[:, v + 1], atol=2e-2 * np.abs(truth[:, v + 1]).max()
        )
        np.testing.assert_allclose(
            sampled[:, v + 2], truth[:, v + 2], atol=0.1 * np.abs(truth[:, v + 2]).max()
        )


def test_measured_rates_are_used_when_given(tmp_path):
    t, m, rec = _synthetic_record()
    path = tmp_path / "rates.csv"
    cols = (
        m[:, 0],
        np.rad2deg(m[:, 3]),
        np.rad2deg(m[:, 6]),
        m[:, 1],
        np.rad2deg(m[:, 4]),
        np.rad2deg(m[:, 7]),
    )
    _write(path, t, cols, ["time", "heave", "roll", "pitch", "dz", "dphi", "dpsi"])
    got = sea.read_ship_motion_csv(path, heave_rate="dz", roll_rate="dphi", pitch_rate="dpsi")
    inner = np.linspace(5, 55, 101)
    truth = rec.sample(inner)
    np.testing.assert_allclose(got.sample(inner)[:, 4], truth[:, 4], atol=2e-3 * np.abs(truth[:, 4]).max())


def test_the_example_file_loads():
    rec = sea.read_ship_motion_csv(
        sea.EXAMPLE_FILE,
        heave="heave_cm",
        roll="roll_deg",
        pitch="pitch_deg",
        length_unit="cm",
        roll_positive="port-down",
    )
    assert rec.duration == pytest.approx(120.0)
    m = rec.sample(np.linspace(0, 120, 50))
    assert 0.05 < np.abs(m[:, 0]).max() < 2.0 and np.rad2deg(np.abs(m[:, 6]).max()) < 10


HEADER = "time,heave,roll,pitch\n"


def _rows(n, start=0.0, step=0.1):
    return "".join(f"{start + i * step:.3f},0.1,0.2,0.3\n" for i in range(n))


@pytest.mark.parametrize(
    "content, pattern",
    [
        ("", "the file is empty"),
        ("time,heave\n" + "0,1\n" * 20, "no column 'roll'"),
        (HEADER + _rows(3), "3 samples; at least 10 are needed"),
        (HEADER + _rows(8) + "0.8,0.1,0.2\n" + _rows(5, 0.9), r"line 10: 3 fields but the header has 4"),
        (
            HEADER + _rows(8) + "0.8,nan,0.2,0.3\n" + _rows(5, 0.9),
            r"line 10, column 'heave': 'nan' is not finite",
        ),
        (
            HEADER + _rows(8) + "0.8,0.1,-9999,0.3\n" + _rows(5, 0.9),
            r"line 10, column 'roll': -9999 is a missing-data sentinel",
        ),
        (
            HEADER + _rows(8) + "0.7,0.1,0.2,0.3\n" + _rows(5, 0.9),
            r"line 10, column 'time': time 0.7 s does not come after 0.7 s",
        ),
        (HEADER + _rows(8) + _rows(5, 5.0), r"lines 9-10, column 'time': a gap of 4.3 s"),
        (
            HEADER + _rows(8) + "0.8,0.1,abc,0.3\n" + _rows(5, 0.9),
            r"line 10, column 'roll': 'abc' is not a number",
        ),
    ],
)
def test_each_kind_of_bad_file_gives_its_named_error(tmp_path, content, pattern):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(sea.MotionFileError, match=pattern):
        sea.read_ship_motion_csv(path)


def test_times_that_equal_a_sentinel_are_times(tmp_path):
    # 9999 s, -999 s and -9999 s are times like any other: the sentinels mark missing motion.
    for start in (9990.0, -1004.0, -10004.0):
        path = tmp_path / "long.csv"
        path.write_text(HEADER + _rows(200, start, 0.1))
        rec = sea.read_ship_motion_csv(path)
        assert rec.start_time == pytest.approx(start)


def test_sentinels_can_be_set_or_switched_off(tmp_path):
    path = tmp_path / "motion.csv"
    path.write_text(HEADER + _rows(8) + "0.8,-9999,0.2,0.3\n" + _rows(5, 0.9))
    with pytest.raises(
        sea.MotionFileError, match=r"line 10, column 'heave': -9999 is a missing-data sentinel"
    ):
        sea.read_ship_motion_csv(path)
    assert sea.read_ship_motion_csv(path, sentinels=()).duration == pytest.approx(1.3)
    with pytest.raises(
        sea.MotionFileError, match=r"line 2, column 'roll': 0.2 is a missing-data sentinel \(sentinels: 0.2\)"
    ):
        sea.read_ship_motion_csv(path, sentinels=[0.2])
    for bad in ("-9999", [float("nan")], ["x"], 5):
        with pytest.raises(oc.InvalidInputError, match=r"sentinels = .* must be a list of finite numbers"):
            sea.read_ship_motion_csv(path, sentinels=bad)


def test_errors_give_the_file_line_after_blank_lines(tmp_path):
    # Blank lines (and lines of empty fields) are skipped but still counted: the NaN is on
    # line 35 of the file.
    rows = _rows(30).splitlines(keepends=True)
    content = (
        "\n"
        + HEADER
        + "\n\n"
        + "".join(rows[:10])
        + ",,,\n"
        + "".join(rows[10:20])
        + "\n"
        + "".join(rows[20:28])
        + "2.75,nan,0.2,0.3\n"
        + "".join(rows[28:])
    )
    assert content.splitlines()[34] == "2.75,nan,0.2,0.3"
    path = tmp_path / "blank.csv"
    path.write_text(content)
    with pytest.raises(sea.MotionFileError, match=r"line 35, column 'heave': 'nan' is not finite"):
        sea.read_ship_motion_csv(path)
    path.write_text(content.replace("2.75,nan", "2.65,0.1"))
    with pytest.raises(
        sea.MotionFileError,
        match=r"line 35, column 'time': time 2.65 s does not come after 2.7 s \(line 34\)",
    ):
        sea.read_ship_motion_csv(path)
    with pytest.raises(sea.MotionFileError, match=r"line 2: no column 'roll'"):
        path.write_text("\ntime,heave\n" + "0,1\n" * 20)
        sea.read_ship_motion_csv(path)


def test_a_file_that_is_not_utf8_is_named(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes((HEADER + _rows(12)).encode() + "13.0,0.1,0.2,0.3 \u00b0\n".encode("latin-1"))
    with pytest.raises(
        sea.MotionFileError, match=r"latin1.csv, line 14: not UTF-8 text \(byte 0xb0 at byte offset \d+\)"
    ):
        sea.read_ship_motion_csv(path)


def test_a_column_read_twice_is_refused(tmp_path):
    path = tmp_path / "dup.csv"
    path.write_text(
        "time,heave,roll,pitch,roll\n" + "".join(f"{i / 10},0.1,0.2,0.3,0.4\n" for i in range(20))
    )
    with pytest.raises(
        sea.MotionFileError, match=r"line 1: the column 'roll' \(for roll\) appears 2 times \(fields 3, 5\)"
    ):
        sea.read_ship_motion_csv(path)
    # A repeated column that is not read is no ambiguity.
    path.write_text(
        "time,heave,roll,pitch,note,note\n" + "".join(f"{i / 10},0.1,0.2,0.3,a,b\n" for i in range(20))
    )
    assert sea.read_ship_motion_csv(path).duration == pytest.approx(1.9)
    with pytest.raises(oc.InvalidInputError, match="heave and roll both name the column 'heave'"):
        sea.read_ship_motion_csv(path, roll="heave")


@pytest.mark.parametrize(
    "unit, value, ok",
    [
        ("deg", "90", True),
        ("deg", "-90", True),
        ("deg", "105", False),
        ("deg", "-90.5", False),
        ("rad", "1.57", True),
        ("rad", "1.6", False),
    ],
)
def test_roll_and_pitch_beyond_90_degrees_are_refused(tmp_path, unit, value, ok):
    for column in ("roll", "pitch"):
        path = tmp_path / "angles.csv"
        cells = {"roll": "0.01", "pitch": "0.01"}
        cells[column] = value
        path.write_text(HEADER + _rows(8) + f"0.8,0.1,{cells['roll']},{cells['pitch']}\n" + _rows(5, 0.9))
        if ok:
            sea.read_ship_motion_csv(path, angle_unit=unit)
        else:
            with pytest.raises(
                sea.MotionFileError,
                match=rf"line 10, column '{column}': {value} {unit} is beyond \+-90 degrees: "
                rf"{column} must lie within \+-{'90' if unit == 'deg' else '1.570796327'} {unit}",
            ):
                sea.read_ship_motion_csv(path, angle_unit=unit)


@pytest.mark.parametrize("lam", [1e-3, 6.4e-3, 10.0])
def test_the_linear_time_smoothing_spline_is_scipys(lam):
    # Reinsch's algorithm against scipy's make_smoothing_spline on irregular samples. The
    # largest relative difference measured over these cases is 5e-12 (at lam = 10): rounding
    # in two different solves. The bound is 20 times that.
    from scipy.interpolate import make_smoothing_spline

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.05, 0.15, 400))
    y = np.sin(t) + 0.3 * np.sin(7 * t) + rng.normal(0, 0.05, t.size)
    ours, theirs = sea.measured.smoothing_spline(t, y, lam), make_smoothing_spline(t, y, lam=lam)
    x = np.linspace(t[0], t[-1], 3001)
    for nu in range(3):
        expected = theirs.derivative(nu)(x) if nu else theirs(x)
        assert np.abs(ours(x, nu) - expected).max() < 1e-10 * np.abs(expected).max(), nu


def test_sampling_a_record_at_times_that_are_not_finite_is_refused():
    rec = sea.read_ship_motion_csv(sea.EXAMPLE_FILE, heave="heave_cm", roll="roll_deg", pitch="pitch_deg")
    with pytest.raises(oc.InvalidInputError, match="not finite: times must be finite"):
        rec.sample([1.0, float("nan")])
    with pytest.raises(oc.InvalidInputError, match="must be numbers"):
        rec.sample(["a"])


def test_what_floating_point_cannot_smooth_is_named(tmp_path):
    # Found by tests/test_fuzz.py: each used to raise LinAlgError, ZeroDivisionError or sample inf.
    path = tmp_path / "uneven.csv"
    path.write_text(
        HEADER
        + "".join(f"{t!r},0.1,0.2,0.3\n" for t in [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.5 + 1e-12, 0.6, 0.7, 0.8])
    )
    with pytest.raises(
        sea.MotionFileError, match=r"column 'heave': its smoothing spline cannot be computed .* too uneven"
    ):
        sea.read_ship_motion_csv(path)
    path.write_text(HEADER + _rows(20))
    with pytest.raises(
        oc.InvalidInputError, match=r"cutoff_frequency = 1e-300 Hz is not allowed for samples 0.1 s apart"
    ):
        sea.read_ship_motion_csv(path, cutoff_frequency=1e-300)
    path.write_text(HEADER + "".join(f"{i / 10},{(-1) ** i * 1e307},0.2,0.3\n" for i in range(20)))
    with pytest.raises(sea.MotionFileError, match=r"column 'heave': its smoothing spline is not finite"):
        sea.read_ship_motion_csv(path)
    # Finite pieces whose sum overflows where sampled.
    from scipy.interpolate import PPoly

    f = sea.measured.SplineDerivative(PPoly(np.array([[1e308], [1e308], [0.0], [0.0]]), np.array([0.0, 1.0])))
    rec = sea.MeasuredShipMotion(((f, f, f),) * 3, 1.0, 0.0, "huge.csv")
    assert np.all(np.isfinite(rec.sample([0.5])))
    with pytest.raises(
        oc.InvalidInputError, match=r"'huge.csv' gives a value that is not finite at t = 1 s \(column 0"
    ):
        rec.sample([0.5, 1.0])


def test_missing_file_and_bad_options():
    with pytest.raises(sea.MotionFileError, match="does not exist"):
        sea.read_ship_motion_csv("/nonexistent/motion.csv")
    with pytest.raises(oc.InvalidInputError, match="angle_unit = 'grad'"):
        sea.read_ship_motion_csv(sea.EXAMPLE_FILE, angle_unit="grad")


def test_sampling_outside_a_measured_record_is_refused():
    rec = sea.read_ship_motion_csv(sea.EXAMPLE_FILE, heave="heave_cm", roll="roll_deg", pitch="pitch_deg")
    with pytest.raises(oc.InvalidInputError, match="covers 0 to 120 s"):
        rec.sample([121.0])


# Payload forces.


def test_impact_pulse_has_its_impulse():
    f = forces.ImpactForce(time=20.0, duration=0.5, force=(4000.0, -2000.0, 0.0))
    t = np.linspace(19, 22, 300001)
    impulse = np.trapezoid(f.sample(t), t, axis=0)
    np.testing.assert_allclose(impulse, f.impulse, rtol=1e-6)
    np.testing.assert_allclose(f.impulse, 2 / np.pi * 0.5 * np.array([4000.0, -2000.0, 0.0]))
    rect = forces.ImpactForce(time=1.0, duration=0.2, force=(100, 0, 0), shape="rectangular")
    assert rect.sample([0.99, 1.1, 1.21])[:, 0].tolist() == [0.0, 100.0, 0.0]


def test_step_series_and_sum():
    s = forces.StepForce(5.0, (0, 100.0, 0))
    series = forces.ForceSeries([0, 10], [[0, 0, 0], [10, 0, 0]])
    total = s + series
    np.testing.assert_allclose(total.sample([4.0, 6.0]), [[4, 0, 0], [6, 100, 0]])
    with pytest.raises(oc.InvalidInputError, match="covers 0 to 10 s"):
        series.sample([11.0])


def test_wind_force_has_the_mean_drag_and_the_turbulence_it_was_given():
    w = forces.WindForce(mean_speed=12.0, direction_deg=90.0, turbulence_intensity=0.15, seed=1)
    t = np.arange(0, 3600, 0.1)
    v = w.speed(t)
    assert v.mean() == pytest.approx(12.0, abs=0.2)
    assert v.std() / 12.0 == pytest.approx(0.15, rel=0.1)
    steady = forces.WindForce(mean_speed=12.0, direction_deg=90.0, turbulence_intensity=0.0)
    f = steady.sample([0.0])[0]
    expected = 0.5 * 1.225 * 1.2 * forces.CONTAINER_20FT_SIDE_AREA * 144
    np.testing.assert_allclose(f, [0.0, expected, 0.0], atol=1e-9)


def test_bad_forces_are_named():
    with pytest.raises(oc.InvalidInputError, match=re.escape("duration = 0.0")):
        forces.ImpactForce(1.0, 0.0, (1, 0, 0))
    with pytest.raises(oc.InvalidInputError, match="force = "):
        forces.StepForce(1.0, (1, 0))
    with pytest.raises(oc.InvalidInputError, match=re.escape("mean_speed = -3.0")):
        forces.WindForce(mean_speed=-3.0)


def test_disturbances_drive_the_closed_loop():
    # Sea State IV and an impact: TP-SMC still completes, and the impact shows in the sway.
    waves = sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=1, heading_deg=135)
    ship = sea.ship_motion(waves)
    impact = forces.ImpactForce(time=20.0, duration=0.5, force=(0.0, 20000.0, 0.0))
    calm = oc.simulate(oc.Scenario(duration=30.0, ship=ship))
    hit = oc.simulate(oc.Scenario(duration=30.0, ship=ship, payload_force=impact))
    assert calm.complete and hit.complete
    before, after = hit.t < 20.0, hit.t > 20.0
    np.testing.assert_array_equal(hit.q[before], calm.q[before])
    # A 6.4 kN s push on 20 t changes the trolley-direction sway by a few hundredths of a rad.
    assert np.abs(hit.longitudinal_sway[after] - calm.longitudinal_sway[after]).max() > 0.01


def test_cross_validated_smoothing_is_available(tmp_path):
    t, m, rec = _synthetic_record()
    path = tmp_path / "short.csv"
    k = slice(0, 300)
    _write(
        path, t[k], (m[k, 0], np.rad2deg(m[k, 3]), np.rad2deg(m[k, 6])), ["time", "heave", "roll", "pitch"]
    )
    got = sea.read_ship_motion_csv(path, smoothing="gcv")
    inner = np.linspace(2, 12, 50)
    np.testing.assert_allclose(got.sample(inner)[:, 0], rec.sample(inner)[:, 0], atol=1e-3)
    with pytest.raises(oc.InvalidInputError, match="smoothing = 'auto'"):
        sea.read_ship_motion_csv(path, smoothing="auto")


def test_plots_draw(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from offshore_crane import plotting

    w = np.linspace(0.1, 3, 200)
    ax = plotting.plot_spectrum(w, sea.PAPER_SEA_STATE_III.spectrum(w), label="SS III")
    ax.figure.savefig(tmp_path / "spectrum.png")
    t = np.linspace(0, 60, 601)
    rec = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1))
    fig = plotting.plot_ship_motion(t, rec.sample(t), title="Sea State III")
    fig.savefig(tmp_path / "motion.png")
    assert (tmp_path / "spectrum.png").stat().st_size > 1000 and (
        tmp_path / "motion.png"
    ).stat().st_size > 1000
    assert [a.get_title(loc="left") for a in fig.axes] == [
        "(a) Roll angle",
        "(b) Pitch angle",
        "(c) Heave displacement",
    ]
