"""One progress report for every long operation (offshore_crane.io.progress): a bar on a
terminal; off one, quiet unless asked, and then a line every few seconds and one at the end."""

import io

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.io.progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_it_is_quiet_unless_asked_and_then_writes_lines():
    quiet = io.StringIO()
    with Progress(10, "run", "work", None, stream=quiet) as p:
        p.update(10)
    assert quiet.getvalue() == ""
    log = io.StringIO()
    p = Progress(10, "run", "work", True, stream=log, interval=0.0)
    p.update(4, "first")
    p.update(6)
    p.close()
    lines = log.getvalue().splitlines()
    # interval 0: a line at each update, and one at the end.
    assert len(lines) == 3 and lines[0].startswith("work: 4/10 runs, ") and lines[0].endswith("(first)")
    assert lines[-1].startswith("work: 10/10 runs, ")
    assert "\r" not in log.getvalue()
    none = io.StringIO()
    with (
        Progress(10, "run", "work", False, stream=Terminal()) as p,
        Progress(10, "run", "x", False, stream=none),
    ):
        p.update(10)
    assert none.getvalue() == ""


def test_on_a_terminal_it_is_a_bar():
    tty = Terminal()
    with Progress(5, "generation", "tuning", None, stream=tty) as p:
        p.update(5, "best 1.2")
    assert "tuning" in tty.getvalue() and "5/5" in tty.getvalue()


def test_simulate_batch_with_progress_gives_the_same_results(capfd):
    # Reporting runs the batch in chunks; every run is the one batch's, to the bit.
    scenarios = [oc.Scenario(controller=c, duration=3.0) for c in (oc.TPSMC(), oc.ASMC(), oc.TPPD())] * 4
    plain = oc.simulate_batch(scenarios, threads=1)
    reported = oc.simulate_batch(scenarios, threads=1, progress=True)
    for a, b in zip(plain, reported, strict=True):
        assert np.array_equal(a.q, b.q)
        np.testing.assert_equal(a.metrics().as_dict(), b.metrics().as_dict())  # NaN equals NaN here
    err = capfd.readouterr().err
    assert err.strip().splitlines()[-1].startswith("simulate_batch: 12/12 runs, ")


def test_an_interrupted_reported_batch_returns_a_result_for_every_run(monkeypatch):
    # Ctrl-C between chunks (here: raised by the core's second call): the finished chunk's
    # results, and a stopped, empty result for every run that had not started.
    from offshore_crane import _core, runs

    calls = []
    real = _core.run_batch

    def interrupt_second(descriptions, threads=None, stop=None):
        calls.append(len(descriptions))
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(descriptions, threads, stop)

    monkeypatch.setattr(runs._core, "run_batch", interrupt_second)
    scenarios = [oc.Scenario(controller=oc.TPPD(), duration=1.0, name=f"run {i}") for i in range(10)]
    with pytest.raises(KeyboardInterrupt) as stop:
        oc.simulate_batch(scenarios, threads=1, progress=True)
    results = stop.value.results
    assert len(results) == 10 and calls == [4, 4]  # chunks of 4 runs a thread
    assert [r.status for r in results] == ["completed"] * 4 + ["stopped"] * 6
    assert [r.scenario.name for r in results] == [s.name for s in scenarios]
    assert len(results[5].t) == 0 and np.isnan(results[5].metrics().rmse_x)


def test_a_result_reads_a_signal_sampled_at_the_half_steps():
    # A payload force given as (2N + 1, 3) samples at every half step: the recorded rows are
    # the whole steps' samples (every second one).
    s = oc.Scenario(duration=1.0, dt=0.01)
    force = np.zeros((2 * s.steps + 1, 3))
    force[:, 1] = np.arange(2 * s.steps + 1)
    r = oc.simulate(s.replace(payload_force=force))
    np.testing.assert_array_equal(r.payload_force[:, 1], np.arange(0, 2 * s.steps + 1, 2))
    assert r.columns()[1].shape == (len(r.t), 35)
