"""Side-by-side speed of offshore-crane against what a Python user would otherwise write.

    python benches/compare.py            (needs `pip install control` for the python-control row)

1. The same TP-SMC scenario in Sea State III (the paper's Fig. 5 run, 40 s) integrated three
   ways, in one process, at matched accuracy:
   * the model and the control law written in numpy, integrated by scipy's ``solve_ivp``;
   * the same right-hand side through python-control's ``input_output_response``;
   * offshore-crane in its continuous mode (the law at every RK4 stage, as a continuous-time
     model is integrated), at the largest step whose error is no larger than scipy's.
   The error is the largest deviation of q from offshore-crane at dt = 0.1 ms, over the final
   state and over the whole trajectory sampled every 0.1 s (the closed loop forgets its
   errors, so the final state alone is a lenient test: both are printed, the trajectory's
   decides).
2. A 60 s scenario at 1 kHz from Python, everything included (planning, sampling, the run,
   the result), in still water and in Sea State III.
3. The batch's speed-up on this machine's cores.
4. The cost per step of a controller written in Python (the step-wise Simulator) against the
   same law in Rust.

Times are the best of a few repetitions; ratios are taken in the same process.
"""

from __future__ import annotations

import os
import time

import numpy as np
from scipy.integrate import solve_ivp

import offshore_crane as oc
from offshore_crane import sea

P = oc.CraneParams()
SHIP = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1, heading_deg=135))
MOVE = oc.Move()
PLAN = MOVE.plan(P.gravity)
DURATION = 40.0
SMC = oc.TPSMC()


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


# --- The model and TP-SMC in numpy, as a user would write them from the paper -------------


def rotation(phi, psi):
    cf, sf, cp, sp = np.cos(phi), np.sin(phi), np.cos(psi), np.sin(psi)
    return np.array([[cp, sp * sf, sp * cf], [0.0, cf, -sf], [-sp, cp * sf, cp * cf]])


def eom(q, qd, ship):
    """M(q, t) and h(q, qd, t) from the point-mass form (docs/model.md)."""
    x, y, l, d, th = q
    dx, dy, dl, dd, dth = qd
    z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi = ship
    R = rotation(phi, psi)
    w = np.array([dphi * np.cos(psi), dpsi, -dphi * np.sin(psi)])
    a = np.array([ddphi * np.cos(psi) - dphi * dpsi * np.sin(psi), ddpsi, -ddphi * np.sin(psi) - dphi * dpsi * np.cos(psi)])
    rho = R @ np.array([x, y, P.height])
    rdot = R @ np.array([dx, dy, 0.0])
    bt = np.array([0, 0, ddz]) + np.cross(a, rho) + np.cross(w, np.cross(w, rho)) + 2 * np.cross(w, rdot)
    st, ct, sd, cd = np.sin(th), np.cos(th), np.sin(d), np.cos(d)
    n = np.array([-ct * sd, st, -ct * cd])
    nd = np.array([-ct * cd, 0, ct * sd])
    nt = np.array([st * sd, ct, st * cd])
    ndd = np.array([ct * sd, 0, ct * cd])
    ndt = np.array([st * cd, 0, -st * sd])
    ndot = nd * dd + nt * dth
    bl = bt + 2 * dl * ndot + l * (ndd * dd**2 + 2 * ndt * dd * dth - n * dth**2)
    Jt = np.column_stack([R[:, 0], R[:, 1], np.zeros(3), np.zeros(3), np.zeros(3)])
    Jl = np.column_stack([R[:, 0], R[:, 1], n, l * nd, l * nt])
    g = np.array([0, 0, P.gravity])
    M = P.trolley_mass * Jt.T @ Jt + P.payload_mass * Jl.T @ Jl
    h = P.trolley_mass * Jt.T @ (bt + g) + P.payload_mass * Jl.T @ (bl + g)
    return M, h


def tp_smc(q, qd, ref, ship):
    lam = np.array(SMC.lambda_gains)
    k = np.array([[SMC.k1, 0], [0, SMC.k2], [0, 0]])
    M, h = eom(q, qd, ship)
    A, B, D = M[:3, :3], M[:3, 3:], M[3:, 3:]
    mbar = A - B @ np.linalg.solve(D, B.T)
    hbar = h[:3] - B @ np.linalg.solve(D, h[3:])
    e, de = q[:3] - ref[0], qd[:3] - ref[1]
    s = de + lam * e + k @ q[3:]
    v = ref[2] - lam * de - k @ qd[3:]
    return mbar @ v + hbar - np.array(SMC.switching_gain) * np.clip(s / SMC.boundary_layer, -1, 1)


def rhs(t, y):
    q, qd = y[:5], y[5:]
    ship = SHIP.sample([t])[0]
    r = PLAN.sample([t])
    ref = np.array([r.position[0], r.velocity[0], r.acceleration[0]])
    u = tp_smc(q, qd, ref, ship)
    M, h = eom(q, qd, ship)
    qdd = np.linalg.solve(M, np.concatenate([u, [0, 0]]) - h)
    return np.concatenate([qd, qdd])


Y0 = np.array([0, 0, 10.0, 0, 0, 0, 0, 0, 0, 0])


def ours(dt, mode="continuous"):
    s = oc.Scenario(controller=SMC, move=MOVE, ship=SHIP, duration=DURATION, dt=dt, control_mode=mode)
    return oc.simulate(s)


def main() -> None:
    print(f"machine: {os.cpu_count()} cores\n")
    print("1. TP-SMC in Sea State III, 40 s, accuracy against ours at dt = 0.1 ms")
    reference = ours(1e-4)
    assert reference.complete
    grid = np.arange(0, DURATION + 1e-9, 0.1)
    truth = np.array([np.interp(grid, reference.t, reference.q[:, i]) for i in range(5)])

    def errors(t, q):
        """(final-state error, trajectory error) of q (5, len(t)) against the reference."""
        path = np.array([np.interp(grid, t, q[i]) for i in range(5)])
        return float(np.abs(q[:, -1] - truth[:, -1]).max()), float(np.abs(path - truth).max())

    t_scipy, sol = best(lambda: solve_ivp(rhs, (0, DURATION), Y0, method="RK45", rtol=1e-6, atol=1e-8, t_eval=grid), repeat=1)
    e_scipy = errors(sol.t, sol.y[:5])
    print(f"   scipy solve_ivp RK45 (rtol 1e-6, atol 1e-8): {t_scipy:8.3f} s, {sol.nfev} evaluations, "
          f"error final {e_scipy[0]:.1e}, trajectory {e_scipy[1]:.1e}")

    chosen = None
    for dt in (0.02, 0.01, 0.005, 0.0025, 0.002, 0.001, 0.0005):
        r = ours(dt)
        if r.complete and errors(r.t, r.q.T)[1] <= e_scipy[1]:
            t_ours, r = best(lambda: ours(dt))
            chosen = (dt, t_ours, errors(r.t, r.q.T))
            break
    dt, t_ours, e_ours = chosen
    print(f"   offshore-crane continuous, dt = {dt * 1e3:g} ms:      {t_ours:8.3f} s, "
          f"error final {e_ours[0]:.1e}, trajectory {e_ours[1]:.1e}")
    print(f"   -> offshore-crane is {t_scipy / t_ours:,.0f}x faster than solve_ivp at the same accuracy")

    try:
        import control as ct

        system = ct.nlsys(lambda t, x, u, params: rhs(t, x), None, states=10, inputs=0, outputs=10)
        t_ct, resp = best(lambda: ct.input_output_response(system, grid, 0, Y0, solve_ivp_method="RK45",
                                                           solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-8}), repeat=1)
        e_ct = errors(resp.time, resp.states[:5])
        print(f"   python-control input_output_response:        {t_ct:8.3f} s, "
              f"error final {e_ct[0]:.1e}, trajectory {e_ct[1]:.1e}")
        print(f"   -> offshore-crane is {t_ct / t_ours:,.0f}x faster than python-control")
    except ImportError:
        print("   python-control not installed (pip install control): row skipped")

    print("\n2. A 60 s scenario at 1 kHz from Python, all Python work included")
    still = oc.Scenario(duration=60.0)
    wavy = still.replace(ship=SHIP)
    t_still, _ = best(lambda: oc.simulate(still), repeat=5)
    t_wavy, _ = best(lambda: oc.simulate(wavy), repeat=3)
    print(f"   still water:     {t_still * 1e3:6.1f} ms ({60 / t_still:,.0f}x real time)")
    print(f"   Sea State III:   {t_wavy * 1e3:6.1f} ms (ship motion sampled at 120 001 half steps)")

    print("\n3. Batch of 8 scenarios (40 s, Sea State III, the same sea: sampled once)")
    batch = [wavy.replace(duration=40.0, controller=c) for c in (oc.TPSMC(), oc.ASMC(), oc.TPPD(), oc.TPSMC(k1=20))] * 2
    t1, _ = best(lambda: oc.simulate_batch(batch, threads=1), repeat=2)
    tn, _ = best(lambda: oc.simulate_batch(batch, threads=None), repeat=2)
    print(f"   simulate_batch, everything:  1 thread {t1:.3f} s, all cores {tn:.3f} s: speed-up {t1 / tn:.2f}x")
    from offshore_crane import _core
    import importlib

    sim_module = importlib.import_module("offshore_crane.simulate")

    jobs = [sim_module._job(s, sim_module._signals(s)) for s in batch]
    c1, _ = best(lambda: _core.run_closed_loop_batch(jobs, 1), repeat=2)
    cn, _ = best(lambda: _core.run_closed_loop_batch(jobs, None), repeat=2)
    print(f"   the Rust runs alone:         1 thread {c1:.3f} s, all cores {cn:.3f} s: speed-up {c1 / cn:.2f}x")

    print("\n4. A controller written in Python (Simulator, one RK4 step per call), 5 s at 1 kHz")
    pd = oc.TPPD()
    kp, kd = np.array(pd.kp), np.array(pd.kd)

    def law(t, q, qd, reference, ship):
        return -kp * (q[:3] - reference[0]) - kd * (qd[:3] - reference[1]) + np.array([pd.ku1 * q[3], pd.ku2 * q[4], 0.0])

    short = oc.Scenario(controller=pd, duration=5.0)
    t_rust, _ = best(lambda: oc.simulate(short))
    t_py, _ = best(lambda: oc.simulate(short.replace(controller=law)))
    steps = short.steps
    print(f"   Rust TP-PD:   {t_rust / steps * 1e6:6.2f} us per step")
    print(f"   Python TP-PD: {t_py / steps * 1e6:6.2f} us per step ({t_py / t_rust:.0f}x slower)")


if __name__ == "__main__":
    main()
