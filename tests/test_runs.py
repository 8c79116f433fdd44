"""Runs as descriptions: streamed metrics, what a run returns, determinism, batches, faults."""

import os
import re
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane import forces, sea
from offshore_crane.results import metrics_from_arrays

SEA3 = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1, heading_deg=135))


def same_metrics(a: oc.Metrics, b: oc.Metrics) -> bool:
    """Equal value for value, NaN equal to NaN (a run that never settles)."""
    x, y = a.as_dict(), b.as_dict()
    return x.keys() == y.keys() and np.array_equal(list(x.values()), list(y.values()), equal_nan=True)


def sea_scenario(**changes) -> oc.Scenario:
    base = oc.Scenario(duration=25.0, ship=SEA3, name="sea")
    return base.replace(**changes)


CASES = {
    "TP-SMC sampled": dict(),
    "TP-SMC continuous": dict(control_mode="continuous"),
    "ASMC": dict(controller=oc.ASMC()),
    "TP-PD every 5 ms": dict(controller=oc.TPPD(), control_period=5e-3),
    "open loop with an impact": dict(
        controller=oc.OpenLoop(),
        payload_force=forces.ImpactForce(time=5.0, duration=0.5, force=(0.0, 2e4, 0.0)),
    ),
    "rope-scheduled shaper": dict(move=oc.Move(shaper="scheduled-zvd")),
}


@pytest.mark.parametrize("changes", CASES.values(), ids=CASES.keys())
def test_streamed_metrics_equal_the_full_array_computation(changes):
    r = oc.simulate(sea_scenario(**changes))
    assert r.complete
    streamed = r.metrics().as_dict()
    full = metrics_from_arrays(r, 0.05, 0.01).as_dict()
    assert streamed.keys() == full.keys()
    for name in streamed:
        a, b = streamed[name], full[name]
        if np.isnan(b):
            assert np.isnan(a), name
        else:
            # Sequential against numpy's pairwise sums over 25 001 samples; measured <= 3e-15.
            assert a == pytest.approx(b, rel=3e-14, abs=1e-300), name


@pytest.mark.parametrize("dt", [4e-3, 1e-3])
def test_the_drive_energy_is_the_work_that_raises_the_cranes_energy(dt):
    """In still water the drives' work is the change of T + V (eqs. 4, 5). Every drive here
    does positive work throughout (checked), so the energy metric, which sums |F dq| step by
    step, is that work: constant forces push the gantry and trolley forward and hoist the load
    up. The sum is exact for a force held over each step; what is left is RK4's own energy error,
    fourth order: measured 3.2e-14 of the work at dt = 4 ms (1.8e-15 at 2 ms, 7.7e-16 at 1 ms);
    the bound is ten times the 4 ms one."""
    p = oc.CraneParams()
    force = [3e3, 1e3, -p.payload_mass * p.gravity - 5e3]
    r = oc.simulate(oc.Scenario(controller=lambda t, q, qd, ref, ship: force, duration=3.0, dt=dt))
    assert r.complete
    assert (np.asarray(force) * r.qd[:, :3] >= 0).all()
    e = oc.model.energy(p, r.q, r.qd)
    work = e[-1] - e[0]
    assert work > 1e5
    assert r.metrics().energy == pytest.approx(work, rel=3.5e-13)


def test_settling_time_is_streamed_for_a_run_that_settles():
    r = oc.simulate(oc.Scenario(duration=40.0))
    m = r.metrics()
    assert np.isfinite(m.settling_time)
    assert m.settling_time == pytest.approx(metrics_from_arrays(r, 0.05, 0.01).settling_time, abs=1e-12)
    looser = r.metrics(position_tolerance=0.2, sway_tolerance=0.05)
    assert looser.settling_time < m.settling_time


def test_the_generated_sea_run_equals_the_run_on_python_samples():
    generated = oc.simulate(sea_scenario())
    sampled = oc.simulate(sea_scenario(ship=SEA3.sample))  # a callable: sampled in Python
    gap = np.abs(generated.q - sampled.q).max()
    # The generator differs from numpy's block sum by ~1e-13 of the motion: measured 4e-13 m.
    assert gap < 5e-12, gap


def test_reruns_are_bit_identical_and_batches_equal_serial_runs():
    scenarios = [
        sea_scenario(
            ship=sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_IV, seed=seed, heading_deg=90)),
            name=f"seed {seed}",
            record_every=7,
        )
        for seed in range(6)
    ]
    serial = [oc.simulate(s) for s in scenarios]
    again = [oc.simulate(s) for s in scenarios]
    batch = oc.simulate_batch(scenarios, threads=2)
    for a, b, c in zip(serial, again, batch, strict=True):
        assert np.array_equal(a.q, b.q) and np.array_equal(a.q, c.q)
        assert same_metrics(a.metrics(), c.metrics())
    assert not np.array_equal(serial[0].q, serial[1].q)


def test_record_every_decimates_and_metrics_only_keeps_the_metrics():
    full = oc.simulate(sea_scenario())
    every = oc.simulate(sea_scenario(record_every=40))
    none = oc.simulate(sea_scenario(record_every=0))
    keep = np.arange(0, len(full.t), 40)
    assert np.array_equal(every.q, full.q[keep]) and np.array_equal(every.t, full.t[keep])
    assert none.q.shape == (0, 5) and none.t.shape == (0,)
    assert same_metrics(none.metrics(), full.metrics()) and same_metrics(every.metrics(), full.metrics())
    assert np.array_equal(none.final_q, full.q[-1]) and none.final_time == full.t[-1]
    # The last state is always recorded, even off the stride.
    odd = oc.simulate(sea_scenario(record_every=333))
    assert odd.t[-1] == full.t[-1] and np.array_equal(odd.q[-1], full.q[-1])
    with pytest.raises(oc.InvalidInputError, match="record every step"):
        every.metrics(position_tolerance=0.2)


def test_a_diverging_run_in_a_batch_is_a_result_and_the_others_are_kept():
    # A controller that believes in 20 t reels in a 5 t load until l reaches 0.
    plant = oc.CraneParams(payload_mass=5000.0)
    bad = oc.Scenario(
        plant=plant, controller=oc.TPSMC(model=oc.CraneParams()), duration=20.0, name="wrong mass"
    )
    good = oc.Scenario(duration=20.0, name="TP-SMC")
    a, b, c = oc.simulate_batch([good, bad, good])
    assert a.complete and c.complete and np.array_equal(a.q, c.q)
    assert b.status == "diverged" and not b.complete
    assert "rope length l reached" in b.stop_reason
    assert b.final_time < 20.0 and len(b.t) == round(b.final_time / 1e-3) + 1
    assert np.isnan(b.metrics().settling_time) and np.isfinite(b.metrics().rmse_x)


def test_a_batch_checks_every_scenario_before_it_runs_any():
    scenarios = [oc.Scenario(duration=1.0, name=f"run {i}") for i in range(3)]
    scenarios.append(oc.Scenario(duration=1.0, name="my bad run", ship=np.zeros((5, 9))))
    with pytest.raises(
        oc.InvalidInputError, match=r"scenarios\[3\] \(my bad run\): ship must give shape .* got \(5, 9\)"
    ):
        oc.simulate_batch(scenarios)
    with pytest.raises(oc.InvalidInputError, match=r"scenarios\[1\] \(unnamed\): a Python controller"):
        oc.simulate_batch([scenarios[0], oc.Scenario(controller=lambda *a: np.zeros(3))])
    with pytest.raises(oc.InvalidInputError, match="threads = 0"):
        oc.simulate_batch(scenarios[:1], threads=0)
    # More threads than cores are capped, not started (the call returns promptly).
    assert len(oc.simulate_batch(scenarios[:2], threads=100_000)) == 2


def test_scenarios_are_checked_when_made():
    with pytest.raises(oc.InvalidInputError, match="not a whole number of steps"):
        oc.Scenario(duration=2.5, dt=1.0)
    with pytest.raises(oc.InvalidInputError, match=r"at most 2\^36"):
        oc.Scenario(duration=1e12, dt=1e-3)
    with pytest.raises(oc.InvalidInputError, match="shorter than one step"):
        oc.Scenario(duration=1e-300, dt=1e-3)
    with pytest.raises(oc.InvalidInputError, match="control_period"):
        oc.Scenario(control_mode="continuous", control_period=0.01)
    with pytest.raises(oc.InvalidInputError, match="record_every"):
        oc.Scenario(record_every=-1)
    s = oc.Scenario(duration=np.int64(3), dt=np.float32(0.5), initial_sway=np.array([0.01, 0.0]))
    assert s.steps == 6 and type(s.duration) is float


def test_a_python_controller_receives_copies():
    def careless(t, q, qd, reference, ship):
        e = q[:3]
        e -= reference[0]  # in place, on what it was given
        qd[:] = 0.0
        return -2e4 * e - 2e4 * np.zeros(3) + np.array([0.0, 0.0, -20000 * 9.81])

    r = oc.simulate(oc.Scenario(duration=0.05, controller=careless))
    assert r.q[0, 2] == 10.0 and np.all(np.abs(r.q[:, 0]) < 1e-3)


RUN_UNTIL_INTERRUPTED = textwrap.dedent(
    """
    import signal, sys, threading, time, os
    # Python leaves SIGINT ignored if it started ignored (a background job of a script, as CI
    # may be): install the handler a terminal session has.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import offshore_crane as oc
    from offshore_crane import sea
    ship = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1))
    # The long runs must outlast the 1.5 s before the signal on any machine: 3000 s of sea took
    # about 1.5 s on an AMD EPYC and once finished first; 30000 s takes ten times that.
    runs = [oc.Scenario(duration=5.0, name="short", record_every=0)] + [
        oc.Scenario(duration=30000.0, ship=ship, name=f"long {i}", record_every=0) for i in range(4)
    ]
    threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t = time.perf_counter()
    try:
        if sys.argv[1] == "single":
            oc.simulate(runs[1])
        else:
            oc.simulate_batch(runs, threads=int(sys.argv[1]))
    except KeyboardInterrupt as e:
        late = time.perf_counter() - t - 1.5
        print("interrupted", f"{late:.3f}", [r.status for r in e.results])
        raise
    """
)


@pytest.mark.parametrize("threads", ["2", "1"])
def test_ctrl_c_stops_a_batch_promptly_and_keeps_finished_runs(threads):
    # Two threads: the runs on a pool, the caller checking for signals; one thread: the runs
    # on the calling thread, which checks between steps.
    p = subprocess.run(
        [sys.executable, "-c", RUN_UNTIL_INTERRUPTED, threads], capture_output=True, text=True, timeout=60
    )
    assert p.returncode != 0 and "KeyboardInterrupt" in p.stderr, p.stderr
    words = p.stdout.split()
    assert words[0] == "interrupted", p.stdout
    assert float(words[1]) < 1.0, p.stdout  # the issue allows 1 s; measured about 0.03 s
    assert "'completed'" in p.stdout and "'stopped'" in p.stdout


CTRL_C_AS_THE_CALL_STARTS = textwrap.dedent(
    """
    import threading
    import offshore_crane as oc
    # Asking whether this is the main thread is the call's first Python code (once a thread):
    # a Ctrl-C that lands there, as one did on a loaded machine, raises in it.
    def interrupted():
        raise KeyboardInterrupt
    threading.main_thread = interrupted
    try:
        oc.simulate(oc.Scenario(duration=1.0, record_every=1))
    except KeyboardInterrupt as e:
        (r,) = e.results
        print(r.status, r.t.size)
    """
)


def test_a_ctrl_c_as_the_run_starts_stops_it_with_its_result():
    # Before, the KeyboardInterrupt left the call with no result (``e.results`` missing).
    p = subprocess.run(
        [sys.executable, "-c", CTRL_C_AS_THE_CALL_STARTS], capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["stopped", "1"], p.stdout


def test_a_stop_request_stops_a_batch_from_another_thread():
    """simulate_batch(stop=...): set from another thread, the runs stop where they are and the
    results come back (no exception), each stopped run with its samples so far."""
    if (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1) < 2:
        pytest.skip("two runs at once need two cores")
    ship = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1))
    runs = [oc.Scenario(duration=20000.0, ship=ship, record_every=0, name=f"long {i}") for i in range(2)]
    stop = oc.StopRequest()
    assert not stop.is_set() and repr(stop) == "StopRequest(set=False)"
    threading.Timer(1.0, stop.set).start()
    results = oc.simulate_batch(runs, threads=2, stop=stop)
    assert stop.is_set() and [r.status for r in results] == ["stopped"] * 2
    # Both were running on their threads (20000 s of sea take about 10 s on an AMD EPYC).
    assert all(0.0 < r.final_time < 20000.0 for r in results), [r.final_time for r in results]
    # A set request stops the next batch at its first look (its start).
    (again,) = oc.simulate_batch(runs[:1], stop=stop)
    assert again.status == "stopped" and again.final_time == 0.0
    with pytest.raises(
        oc.InvalidInputError, match=r"stop = True is not allowed: must be an offshore_crane.StopRequest"
    ):
        oc.simulate_batch(runs, stop=True)


def test_ctrl_c_stops_a_single_run_on_the_calling_thread():
    p = subprocess.run(
        [sys.executable, "-c", RUN_UNTIL_INTERRUPTED, "single"], capture_output=True, text=True, timeout=60
    )
    assert p.returncode != 0 and "KeyboardInterrupt" in p.stderr, p.stderr
    words = p.stdout.split()
    assert words[0] == "interrupted", p.stdout
    assert float(words[1]) < 1.0, p.stdout  # the issue allows 1 s
    assert words[2:] == ["['stopped']"], p.stdout


def test_a_run_on_a_thread_with_a_small_stack_gets_a_thread_of_its_own():
    # A run needs about 220 KiB of stack; on the calling thread it would overflow this one's
    # 192 KiB (a segfault, exit code -11, before the fallback existed).
    code = textwrap.dedent(
        """
        import threading
        import offshore_crane as oc
        out = []
        threading.stack_size(192 * 1024)
        for f in (lambda: oc.simulate(oc.Scenario(duration=2.0, controller=oc.TPPD())),
                  lambda: oc.simulate_batch([oc.Scenario(duration=2.0)], threads=1)[0]):
            t = threading.Thread(target=lambda: out.append(f().status))
            t.start(); t.join()
        print(out)
        """
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, (p.returncode, p.stderr)
    assert p.stdout.split() == ["['completed',", "'completed']"], p.stdout


def test_an_oversized_record_raises_memory_error_instead_of_aborting():
    code = textwrap.dedent(
        """
        import numpy as np
        import offshore_crane as oc
        try:
            oc.simulate(oc.Scenario(duration=1e7, dt=1e-3))   # 1e10 rows of 23 floats (t, q, qd, u, applied, s, K): 1.84 TB
        except MemoryError as e:
            print("MemoryError:", e)
        try:  # a broadcast view of 1e10 states: 400 GB once copied
            oc.mass_matrix(oc.CraneParams(), np.broadcast_to([0, 0, 10.0, 0, 0], (10**10, 5)))
        except MemoryError as e:
            print("MemoryError:", e)
        """
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == 2 and all(line.startswith("MemoryError:") for line in lines), p.stdout
    assert "1840.000 GB" in lines[0] and "record_every" in lines[0]
    assert "reading 10000000000 rows of q needs 400.000 GB" in lines[1]


def test_a_python_controller_that_raises_keeps_the_partial_run():
    def failing(t, q, qd, reference, ship):
        if t > 0.02:
            raise ZeroDivisionError("my bug")
        return np.array([0.0, 0.0, -20000 * 9.81])

    with pytest.raises(ZeroDivisionError) as info:
        oc.simulate(oc.Scenario(duration=0.05, controller=failing))
    partial = info.value.partial
    assert partial.status == "stopped" and "ZeroDivisionError" in partial.stop_reason
    assert len(partial.t) == 21 and partial.t[-1] == pytest.approx(0.02)


def test_simulator_divergence_carries_time_and_state_and_simulators_pickle():
    import pickle

    sim = oc.Simulator(oc.CraneParams(), 0.01, 200)
    sim.reset([0, 0, 1.0, 0, 0], np.zeros(5))
    for _ in range(3):
        sim.step([0.0, 0.0, -20000 * 9.81])
    copy = pickle.loads(pickle.dumps(sim))
    assert copy.steps_taken == 3 and np.array_equal(copy.q, sim.q) and copy.time == sim.time
    assert np.array_equal(copy.step([1.0, 0, -20000 * 9.81])[1], sim.step([1.0, 0, -20000 * 9.81])[1])
    with pytest.raises(oc.SimulationDivergedError) as info:
        for _ in range(190):
            sim.step([0.0, 0.0, -10 * 20000 * 9.81])  # reels the rope in through l = 0
    e = info.value
    assert e.state.shape == (10,) and 0 < e.state[2] < 1.0 and e.time > 0.03 and e.partial is None
    with pytest.raises(oc.InvalidInputError, match="steps = -1"):
        oc.Simulator(oc.CraneParams(), 0.01, -1)


def test_simulator_step_reads_any_layout_and_type_of_force_alike():
    # A contiguous float64 array is read in place; a strided view, float32 values, a list and a
    # read-only array go through numpy's conversion. The same force is the same step, bit for bit
    # (these three values are exact in float32 too).
    force = np.array([1000.0, -250.0, -196200.0])
    strided = np.zeros(6)
    strided[::2] = force
    frozen = force.copy()
    frozen.flags.writeable = False
    results = []
    for u in (force, strided[::2], force.astype(np.float32), force.tolist(), frozen):
        sim = oc.Simulator(oc.CraneParams(), 0.01, 10)
        sim.reset([0, 0, 10.0, 0.1, 0], np.zeros(5))
        results.append(np.concatenate([sim.step(u)[1], sim.step(u)[2]]))
    assert all(np.array_equal(r, results[0]) for r in results[1:])
    sim = oc.Simulator(oc.CraneParams(), 0.01, 10)
    sim.reset([0, 0, 10.0, 0, 0], np.zeros(5))
    with pytest.raises(oc.InvalidInputError, match=re.escape("u must have shape (3,); got [4]")):
        sim.step(np.zeros(4))
    # A conversion's error as pyo3 gives it for any array argument: numpy's, with a note.
    with pytest.raises(TypeError, match="float") as info:
        sim.step(object())
    assert info.value.__notes__ == ["while processing 'u'"]


FORK_AFTER_A_BATCH = textwrap.dedent(
    """
    import os
    import offshore_crane as oc
    runs = [oc.Scenario(duration=0.2, dt=0.01)] * 4
    oc.simulate_batch(runs, threads=2)  # the parent's pool of two threads, kept for the next batch
    pid = os.fork()
    if pid == 0:
        # The child has none of the pool's threads: it must make its own, not wait on the parent's.
        oc.simulate_batch(runs, threads=2)
        os._exit(0)
    _, status = os.waitpid(pid, 0)
    print("child", os.waitstatus_to_exitcode(status))
    """
)


def test_a_forked_child_runs_batches_on_threads_of_its_own():
    p = subprocess.run([sys.executable, "-c", FORK_AFTER_A_BATCH], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.split() == ["child", "0"], (p.stdout, p.stderr)


def test_crane_params_hash_like_they_compare():
    a, b = oc.CraneParams(), oc.CraneParams(payload_mass=20000.0)
    assert a == b and hash(a) == hash(b) and len({a, b, oc.CraneParams(payload_mass=5000.0)}) == 2


def test_model_results_are_finite_or_named_errors():
    p = oc.CraneParams()
    huge = np.array([1e300, 1e300, 10.0, 0.1, 0.1])
    for f, args in [
        (oc.bias_forces, (huge, np.full(5, 1e300))),
        (oc.energy, (huge, np.full(5, 1e300))),
        (oc.payload_velocity, (huge, np.full(5, 1e308))),
        (oc.generalized_force, (huge, [1e308, 1e308, 1e308])),
    ]:
        with pytest.raises(oc.SingularStateError, match="came out NaN or infinite"):
            f(p, *args)
    with pytest.raises(oc.SingularStateError, match="rope length l = 1e-300"):
        oc.mass_matrix(p, [0, 0, 1e-300, 0, 0])
    with pytest.raises(oc.SingularStateError, match=re.escape("longitudinal sway theta = 2.0")):
        oc.mass_matrix(p, [0, 0, 10.0, 0, 2.0])
    with pytest.raises(oc.InvalidInputError, match="dt = nan"):
        oc.half_step_times(10, float("nan"))


def test_what_a_review_found_is_refused_by_name():
    """Regression tests for a hostile review of the run pipeline."""
    s = oc.Scenario(duration=2.0)
    # Python-sampled signals of a huge metrics-only run: refused before numpy allocates them.
    with pytest.raises(MemoryError, match="sampling a signal at the 20000000001 half steps"):
        oc.simulate(oc.Scenario(duration=1e7, record_every=0, payload_force=lambda t: np.zeros((len(t), 3))))
    # Times too coarse to tell stage times apart.
    with pytest.raises(oc.InvalidInputError, match="t0 = 1e\\+17 s is too far from 0"):
        oc.Scenario(t0=1e17, duration=5.0)
    # A pulse shorter than the step would fall between the stage times.
    with pytest.raises(
        oc.InvalidInputError, match=re.escape("ImpactForce of duration 0.0002 s is too short")
    ):
        s.replace(payload_force=forces.ImpactForce(time=1.0, duration=2e-4, force=(0, 5e6, 0)))
    # Moves, models and sources are checked when the scenario is made.
    for bad, field in [
        (dict(move=oc.Move(shaper="zvx")), "shaper"),
        (dict(move=oc.Move(duration=1e-300)), "move.duration"),
        (dict(controller=oc.TPSMC(model="x")), "controller.model"),
        (dict(payload_force="abc"), "payload_force"),
        (dict(motion_reference_unit="no"), "motion_reference_unit"),
        (dict(record_every=2**64), "record_every"),
    ]:
        with pytest.raises(oc.InvalidInputError, match=field):
            s.replace(**bad)
    with pytest.raises(oc.InvalidInputError, match="threads = -1"):
        oc.simulate_batch([s], threads=-1)
    # A start the model refuses is found when the batch is described, before any run.
    with pytest.raises(oc.SingularStateError, match=r"scenarios\[1\] \(upright\): .*theta"):
        oc.simulate_batch([s, s.replace(initial_sway=(0.0, np.pi / 2), name="upright")])
    # A record far from t = 0 is not stretched by a relative tolerance.
    rows = np.zeros((2, 9))
    with pytest.raises(oc.InvalidInputError, match="ship record start"):
        oc._core.ShipRecord([1e9, 1e9 + 100.0], rows).sample([1e9 - 0.5])
    # Settled from before the move starts: 0, not negative.
    still = oc.Scenario(move=oc.Move(start=(1, 1, 10), target=(1, 1, 10), start_time=5.0), duration=20.0)
    assert oc.simulate(still).metrics().settling_time == 0.0
    with pytest.raises(oc.InvalidInputError, match="position_tolerance = -1"):
        oc.simulate(s).metrics(-1, 0.01)
    # Seeds determine a sea or a gust: None (a fresh draw) and negative seeds are refused.
    for make in (
        lambda: sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=None),
        lambda: forces.WindForce(12.0, seed=-1),
    ):
        with pytest.raises(oc.InvalidInputError, match="seed = "):
            make()
    with pytest.raises(oc.InvalidInputError, match=re.escape("n_components = 2.5")):
        forces.WindForce(12.0, n_components=2.5)
    with pytest.raises(
        oc.InvalidInputError, match=re.escape("time = '0.5' is not allowed: must be a real number")
    ):
        forces.ImpactForce(time="0.5", duration=1.0, force=(0, 1, 0))


def test_results_with_a_generated_sea_pickle():
    import pickle

    r = oc.simulate(sea_scenario(duration=2.0))
    again = pickle.loads(pickle.dumps(r))
    assert np.array_equal(again.q, r.q) and again.scenario.ship.generator.components == 200


def test_ctrl_c_in_a_python_controller_keeps_the_partial_run():
    def interrupted(t, q, qd, reference, ship):
        if t > 0.01:
            raise KeyboardInterrupt
        return np.array([0.0, 0.0, -20000 * 9.81])

    with pytest.raises(KeyboardInterrupt) as info:
        oc.simulate(oc.Scenario(duration=0.05, controller=interrupted))
    (partial,) = info.value.results
    assert partial.status == "stopped" and len(partial.t) == 11


def test_a_result_prints_in_one_line_and_becomes_a_dataframe():
    from offshore_crane import sea
    from offshore_crane.results import COLUMNS

    ship = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1))
    r = oc.simulate(oc.Scenario(duration=2.0, name="demo", ship=ship))
    text = repr(r)
    # One line that names the run, not the 200 wave components and 2001 rows it holds.
    assert "\n" not in text and len(text) < 200, text
    assert text.startswith("SimulationResult('demo', TP-SMC, completed, t = 0 to 2 s (2001 samples)")
    assert repr(ship) == "WaveShipMotion(200 components, encounter 0.429 to 4.17 rad/s)"
    frame = r.to_pandas()
    assert list(frame.columns) == [name for name, _ in COLUMNS] and len(frame) == len(r.t)
    np.testing.assert_array_equal(frame["theta"].to_numpy(), r.q[:, 4])
    np.testing.assert_array_equal(frame["fl"].to_numpy(), r.u[:, 2])
    np.testing.assert_array_equal(frame["y_ref"].to_numpy(), r.reference.position[:, 1])
    assert frame.attrs["units"]["ddelta"] == "rad/s" and frame.attrs["units"]["fx"] == "N"


def test_a_result_plots_its_five_panels_and_three_forces_with_its_reference():
    r = oc.simulate(oc.Scenario(duration=2.0, name="demo"))
    fig = r.plot()
    axes = fig.get_axes()
    assert len(axes) == 8
    # The gantry's panel holds the run and the dashed reference, the run's line being x(t);
    # the hoist's force panel the run's fl in kN.
    lines = axes[0].get_lines()
    np.testing.assert_array_equal(lines[0].get_ydata(), r.q[:, 0])
    assert any(line.get_linestyle() == "--" for line in lines)
    np.testing.assert_array_equal(axes[7].get_lines()[0].get_ydata(), r.u[:, 2] / 1e3)


def test_a_batch_in_lanes_is_every_run_alone_to_the_bit():
    """A batch takes its runs four at a time, their plant steps in the lanes of one AVX register
    (rust/simd) when there are four runs for every thread, a lane taking the next run when its
    run ends: every run's samples, forces and metrics must be those of the run alone, bit for
    bit, whatever its neighbours in the lanes (other seas, laws, a sampling period of 2 ms, a run
    that diverges, one that ends early)."""
    seas = [
        sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=s, heading_deg=135))
        for s in range(6)
    ]
    laws = [oc.TPSMC(), oc.TPPD(), oc.ASMC()]
    scenarios = [
        sea_scenario(ship=seas[i % 6], controller=laws[i % 3], duration=4.0, name=f"run {i}", record_every=1)
        for i in range(10)
    ]
    scenarios[3] = scenarios[3].replace(duration=1.5)
    scenarios[5] = scenarios[5].replace(control_period=2e-3)
    # A controller that believes in 20 t reels in a 5 t load until l reaches 0 (diverges).
    scenarios[6] = scenarios[6].replace(
        plant=oc.CraneParams(payload_mass=5000.0), controller=oc.TPSMC(model=oc.CraneParams()), duration=20.0
    )
    alone = [oc.simulate(s) for s in scenarios]
    for threads in (1, 2):
        batch = oc.simulate_batch(scenarios, threads=threads)
        for a, b in zip(alone, batch, strict=True):
            assert a.status == b.status, (a.scenario.name, a.status, b.status)
            for name in ("t", "q", "qd", "u", "applied"):
                x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
                assert x.shape == y.shape and x.tobytes() == y.tobytes(), (a.scenario.name, name)
            assert same_metrics(a.metrics(), b.metrics()), a.scenario.name
    assert alone[6].status == "diverged" and alone[3].final_time == 1.5
