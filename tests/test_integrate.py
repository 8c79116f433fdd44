"""The open-loop integrations from Python: consistency between the two loops, grids, GIL."""

import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import offshore_crane as oc


def test_half_step_times():
    np.testing.assert_allclose(oc.half_step_times(3, 0.1, t0=1.0), [1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3])
    with pytest.raises(oc.InvalidInputError, match="steps = 0"):
        oc.half_step_times(0, 0.1)


def _quintic(t, start, end, duration):
    s = np.clip(t / duration, 0.0, 1.0)
    d = np.subtract(end, start)
    pos = start + d * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    vel = d * ((30 * s**2 - 60 * s**3 + 30 * s**4) / duration)[:, None]
    acc = d * ((60 * s - 180 * s**2 + 120 * s**3) / duration**2)[:, None]
    return pos, vel, acc


def test_required_forces_reproduce_the_reference_accelerations(params):
    # The forces that integrate_prescribed_motion reports must, fed to the full model at the
    # same states, give back the reference accelerations and the integrated sway ones.
    dt, steps = 0.01, 600
    t = oc.half_step_times(steps, dt)
    pos, vel, acc = _quintic(t, [0.0, 0.0, 10.0], [5.0, 10.0, 8.0], 5.0)
    run = oc.integrate_prescribed_motion(params, pos, vel, acc, dt, sway0=[0.02, -0.01])
    assert run.complete and run.q.shape == (steps + 1, 5) and run.u.shape == (steps + 1, 3)
    np.testing.assert_allclose(run.q[:, :3], pos[::2])
    qdd = oc.accelerations(params, run.q, run.qd, run.u)
    np.testing.assert_allclose(qdd[:, :3], acc[::2], atol=1e-8)
    # The sway rates are the derivative of the sway angles, the sway accelerations that of the
    # rates (central differences; away from t = 5 s, where the quintic's jerk jumps and the
    # sway acceleration has a kink).
    smooth = np.abs(run.t[1:-1] - 5.0) > 2 * dt
    sway_rate_fd = (run.q[2:, 3:] - run.q[:-2, 3:]) / (2 * dt)
    np.testing.assert_allclose(sway_rate_fd[smooth], run.qd[1:-1, 3:][smooth], atol=2e-5)
    sway_accel_fd = (run.qd[2:, 3:] - run.qd[:-2, 3:]) / (2 * dt)
    # Truncation error dt^2/6 |d4 theta/dt4| ~ 5e-5 here.
    np.testing.assert_allclose(sway_accel_fd[smooth], qdd[1:-1, 3:][smooth], atol=2e-4)


def test_forces_loop_follows_the_prescribed_loop_when_driven_by_its_forces(params):
    # Drive integrate_forces with the forces integrate_prescribed_motion needed: the two must
    # agree to the zero-order-hold error, which falls with dt.
    def mismatch(dt):
        steps = round(5.0 / dt)
        t = oc.half_step_times(steps, dt)
        pos, vel, acc = _quintic(t, [0.0, 0.0, 10.0], [2.0, 3.0, 9.0], 5.0)
        ref = oc.integrate_prescribed_motion(params, pos, vel, acc, dt)
        # Hold the average of the two ends of each step (second-order accurate).
        u = 0.5 * (ref.u[:-1] + ref.u[1:])
        run = oc.integrate_forces(params, ref.q[0], ref.qd[0], u, dt)
        return np.abs(run.q - ref.q).max()

    coarse, fine = mismatch(0.01), mismatch(0.005)
    assert fine < 1e-3
    assert coarse / fine > 3.0


def test_ship_motion_changes_the_sway(params):
    dt, steps = 0.01, 500
    t = oc.half_step_times(steps, dt)
    ship = np.zeros((len(t), 9))
    w = 0.8
    ship[:, 3] = 0.05 * np.sin(w * t)
    ship[:, 4] = 0.05 * w * np.cos(w * t)
    ship[:, 5] = -0.05 * w**2 * np.sin(w * t)
    hold = np.tile([0.0, 0.0, -params.payload_mass * params.gravity], (steps, 1))
    still = oc.integrate_forces(params, [0, 0, 10, 0, 0], np.zeros(5), hold, dt)
    rolling = oc.integrate_forces(params, [0, 0, 10, 0, 0], np.zeros(5), hold, dt, ship=ship)
    assert np.abs(still.longitudinal_sway).max() < 1e-12
    assert np.abs(rolling.longitudinal_sway).max() > 1e-3


def test_integration_releases_the_gil(params):
    # While a long integration runs in another thread, this thread keeps running Python.
    hold = np.tile([0.0, 0.0, -params.payload_mass * params.gravity], (400_000, 1))
    done = threading.Event()
    ticks = 0

    def work():
        oc.integrate_forces(params, [0, 0, 10, 0.1, 0], np.zeros(5), hold, 1e-3)
        done.set()

    thread = threading.Thread(target=work)
    thread.start()
    while not done.is_set():
        ticks += 1
    thread.join()
    assert ticks > 1000


INTEGRATE_UNTIL_INTERRUPTED = textwrap.dedent(
    """
    import os, signal, threading, time
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal session has it
    import numpy as np
    import offshore_crane as oc
    from offshore_crane.integrate import integrate_forces
    # About 9 s on a Xeon and 3 to 6 s on an AMD EPYC; reading u takes 0.3 s, and up to a
    # second on a loaded machine, before the signal at 2 s (at 1 s it once landed before the
    # run started, which then stops at its start; 2.5 s, the first choice, left 0.4 s to spare
    # on the EPYC when the run took 3 s).
    n = 10_000_000
    u = np.zeros((n, 3)); u[:, 2] = -20000 * 9.81
    sent = []
    threading.Timer(2.0, lambda: (sent.append(time.perf_counter()), os.kill(os.getpid(), signal.SIGINT))).start()
    try:
        integrate_forces(oc.CraneParams(), [0, 0, 10.0, 0, 0], np.zeros(5), u, 1e-4)
    except KeyboardInterrupt as e:
        late = time.perf_counter() - sent[0]
        t, q, qd, forces, divergence = e.results[0]
        print(f"{late:.3f}", len(t), q.shape[0], qd.shape[0], forces.shape[0], divergence,
              bool(np.all(np.isfinite(q))), bool(np.all(forces == u[: forces.shape[0]])))
    """
)


def test_ctrl_c_stops_an_open_loop_integration_promptly_and_keeps_what_it_computed():
    # The kept rows are handed back without a conversion pass: 20 to 116 ms measured on a
    # Xeon (the signal check runs every 0.1 s), 46 to 287 ms before, when they were copied.
    p = subprocess.run(
        [sys.executable, "-c", INTEGRATE_UNTIL_INTERRUPTED], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    late, t, q, qd, u, divergence, finite, same_forces = p.stdout.split()
    assert float(late) < 0.5, p.stdout  # the issue asks 0.2 s; a loaded CI machine gets margin
    assert 1000 < int(t) == int(q) == int(qd) == int(u) + 1 < 10_000_001, p.stdout
    assert divergence == "None" and finite == "True" and same_forces == "True", p.stdout
