"""Side-by-side speed of offshore-crane against what a Python user would otherwise write.

    python benches/compare.py            (needs `pip install control` for the python-control rows)

1. The same TP-SMC scenario in Sea State III (the paper's Fig. 5 run, 40 s) integrated in
   several ways, in one process, at two matched accuracy levels (trajectory error <= 2e-5 and
   <= 4e-8):
   * the model and the control law written as a competent user would write them from the
     paper: plain Python floats for the point-mass model and the TP-SMC law, one vectorized
     numpy sum over the sea's components for the ship motion, a scalar sum over the shaper's
     impulses of the quintic for the reference; checked once against the package's own model
     and law at a few states (the check is printed);
   * that right-hand side integrated by scipy's ``solve_ivp`` with RK45 and with DOP853, and,
     since the closed loop is stiff (the boundary layer of TP-SMC), with LSODA and Radau;
   * the same right-hand side as a NonlinearIOSystem through python-control's
     ``input_output_response`` (RK45, its default);
   * offshore-crane in its continuous mode (the law at every RK4 stage, as a continuous-time
     model is integrated), its Scenario built once as the right-hand side is, recording the
     0.1 s grid the errors are taken on as t_eval asks the integrators for it.
   Each Python integrator runs at its loosest tolerance (rtol from a quarter-decade sweep,
   atol = rtol / 100) whose error reaches the level, offshore-crane at its largest step
   (0.1 s / k) that reaches it. The error is the largest deviation of q from offshore-crane at
   dt = 0.1 ms, over the whole trajectory sampled every 0.1 s (the closed loop forgets its
   errors, so the final state alone is a lenient test: it is printed too, the trajectory's
   decides). The chosen runs are timed in interleaved rounds, each keeping its best.
2. A 60 s scenario at 1 kHz from Python, everything included (planning, sampling, the run,
   the result), in still water and in Sea State III.
3. The batch's speed-up on this machine's cores.
4. The cost per step of a controller written in Python (the step-wise Simulator) against the
   same law in Rust.

Times are the best of a few repetitions; ratios are taken in the same process.
"""

from __future__ import annotations

import math
import os
import platform
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

import offshore_crane as oc
from offshore_crane import _core, sea

P = oc.CraneParams()
SHIP = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=1, heading_deg=135))
MOVE = oc.Move()
PLAN = MOVE.plan(P.gravity)
DURATION = 40.0
SMC = oc.TPSMC()
SMC_CORE = SMC.core(P)

LEVELS = (2e-5, 4e-8)
"""The two accuracy levels of section 1: largest deviation of q over the trajectory."""
TOLERANCES = 10.0 ** -np.arange(2.0, 12.01, 0.25)
"""rtol of the Python integrators, loosest first (atol = rtol / 100)."""
STEPS = tuple(0.1 / k for k in (1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 32, 40, 50, 64, 80, 100))
"""offshore-crane's steps, largest first: divisors of the 0.1 s grid the errors are taken on."""
ROUNDS = 7
"""Timing rounds of section 1."""


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


# --- The model and TP-SMC as a competent user writes them from the paper -------------------
#
# Plain Python floats (numpy's per-call overhead on 3-vectors and 5x5 matrices costs far more
# than the arithmetic), one vectorized numpy sum for the sea, a scalar quintic for the shaped
# reference. M and h come from the point-mass form of docs/model.md:
#   M = m_t J_t^T J_t + m_p J_l^T J_l,  h = m_t J_t^T (b_t + g e_z) + m_p J_l^T (b_l + g e_z),
#   J_t = [R e_x, R e_y, 0, 0, 0],  J_l = [R e_x, R e_y, n, l dn/d delta, l dn/d theta].
# The controller's model is the plant's and it measures the ship (the scenario's defaults), so
# the law and the plant share one evaluation of M and h per call.

MT, MP, HEIGHT, GRAVITY = P.trolley_mass, P.payload_mass, P.height, P.gravity

_IW = 1j * SHIP.encounter_frequency
SHIP_WEIGHTS = np.vstack([SHIP.coefficients[d] * _IW**n for d in range(3) for n in range(3)])
"""(9, N) complex: row 3 d + n is the n-th derivative of heave, roll, pitch (d = 0, 1, 2)."""


def ship_at(t):
    """[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi] = Re(sum c (i w)^n e^{i w t})."""
    return (SHIP_WEIGHTS @ np.exp(_IW * t)).real.tolist()


assert PLAN.shape_axes == (True, True, True), "the scalar reference below shapes all three axes"
QUINTIC = PLAN.quintic
IMPULSES = tuple(
    zip(PLAN.shaper.amplitudes.tolist(), (PLAN.shaper.times + QUINTIC.start_time).tolist(), strict=True)
)
T_MOVE = float(QUINTIC.duration)
START = QUINTIC.start
SPAN = tuple(b - a for a, b in zip(QUINTIC.start, QUINTIC.target, strict=True))


def profile_at(t):
    """The shaped profile sum_i A_i p(t - t_i) and its two derivatives, p = 10 s^3 - 15 s^4 + 6 s^5;
    each axis is start + span p."""
    p = dp = ddp = 0.0
    for a, ti in IMPULSES:
        s = (t - ti) / T_MOVE
        if s <= 0.0:
            continue
        if s >= 1.0:
            p += a
            continue
        s2 = s * s
        r = 1.0 - s
        p += a * s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        dp += a * 30.0 * s2 * r * r
        ddp += a * 60.0 * s * r * (1.0 - 2.0 * s)
    return p, dp / T_MOVE, ddp / (T_MOVE * T_MOVE)


LAM1, LAM2, LAM3 = SMC.lambda_gains
K1, K2 = SMC.k1, SMC.k2
KS1, KS2, KS3 = SMC.switching_gain
MU = SMC.boundary_layer


def sat(v):
    v /= MU
    return 1.0 if v > 1.0 else (-1.0 if v < -1.0 else v)


def eom(q, qd, ship):
    """The entries of M and h. M11 = M22 = m_t + m_p, M12 = 0, M33 = m_p, M34 = M35 = M45 = 0."""
    x, y, l, d, th = q
    dx, dy, dl, dd, dth = qd
    _, _, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi = ship
    cf, sf, cp, sp = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    # The rail directions R e_x = (cp, 0, -sp), R e_y, and R e_z, R = R_y(psi) R_x(phi).
    eyx, eyy, eyz = sp * sf, cf, cp * sf
    ezx, ezy, ezz = sp * cf, -sf, cp * cf
    # The ship's angular velocity and acceleration.
    wx, wy, wz = dphi * cp, dpsi, -dphi * sp
    ax, ay, az = ddphi * cp - dphi * dpsi * sp, ddpsi, -ddphi * sp - dphi * dpsi * cp
    # rho = R [x, y, h], its rate in the ship R [dx, dy, 0], and omega x rho.
    rx, ry, rz = x * cp + y * eyx + HEIGHT * ezx, y * eyy + HEIGHT * ezy, -x * sp + y * eyz + HEIGHT * ezz
    vx, vy, vz = dx * cp + dy * eyx, dy * eyy, -dx * sp + dy * eyz
    ox, oy, oz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
    # b_t + g e_z = ddz e_z + alpha x rho + omega x (omega x rho) + 2 omega x rdot + g e_z.
    btx = ay * rz - az * ry + wy * oz - wz * oy + 2.0 * (wy * vz - wz * vy)
    bty = az * rx - ax * rz + wz * ox - wx * oz + 2.0 * (wz * vx - wx * vz)
    btz = ddz + ax * ry - ay * rx + wx * oy - wy * ox + 2.0 * (wx * vy - wy * vx) + GRAVITY
    st, ct, sd, cd = math.sin(th), math.cos(th), math.sin(d), math.cos(d)
    nx, ny, nz = -ct * sd, st, -ct * cd  # n
    ndx, ndz = -ct * cd, ct * sd  # dn/d delta (no y component)
    ntx, nty, ntz = st * sd, ct, st * cd  # dn/d theta
    # b_l = b_t + 2 dl n' + l (n_dd dd^2 + 2 n_dt dd dth + n_tt dth^2), with
    # n_dd = (ct sd, 0, ct cd), n_dt = (st cd, 0, -st sd), n_tt = -n.
    dd2, dth2, ddt = dd * dd, dth * dth, 2.0 * dd * dth
    blx = btx + 2.0 * dl * (ndx * dd + ntx * dth) + l * (ct * sd * dd2 + st * cd * ddt - nx * dth2)
    bly = bty + 2.0 * dl * nty * dth - l * ny * dth2
    blz = btz + 2.0 * dl * (ndz * dd + ntz * dth) + l * (ct * cd * dd2 - st * sd * ddt - nz * dth2)
    mpl = MP * l
    m13 = MP * (cp * nx - sp * nz)
    m14 = mpl * (cp * ndx - sp * ndz)
    m15 = mpl * (cp * ntx - sp * ntz)
    m23 = MP * (eyx * nx + eyy * ny + eyz * nz)
    m24 = mpl * (eyx * ndx + eyz * ndz)
    m25 = mpl * (eyx * ntx + eyy * nty + eyz * ntz)
    m44 = mpl * l * ct * ct
    m55 = mpl * l
    h1 = MT * (cp * btx - sp * btz) + MP * (cp * blx - sp * blz)
    h2 = MT * (eyx * btx + eyy * bty + eyz * btz) + MP * (eyx * blx + eyy * bly + eyz * blz)
    h3 = MP * (nx * blx + ny * bly + nz * blz)
    h4 = mpl * (ndx * blx + ndz * blz)
    h5 = mpl * (ntx * blx + nty * bly + ntz * blz)
    return m13, m14, m15, m23, m24, m25, m44, m55, h1, h2, h3, h4, h5


def law_and_plant(t, q, qd, ship):
    """TP-SMC's force u (eq. 26, Mbar and hbar of eq. 10) and the plant's qdd under it."""
    m13, m14, m15, m23, m24, m25, m44, m55, h1, h2, h3, h4, h5 = eom(q, qd, ship)
    # Mbar = A - B D^-1 B^T (symmetric; its l row is A's), hbar = h_a - B D^-1 h_u.
    i4, i5 = 1.0 / m44, 1.0 / m55
    b14, b15, b24, b25 = m14 * i4, m15 * i5, m24 * i4, m25 * i5
    a11 = MT + MP - m14 * b14 - m15 * b15
    a12 = -m14 * b24 - m15 * b25
    a22 = MT + MP - m24 * b24 - m25 * b25
    a13, a23, a33 = m13, m23, MP
    hb1 = h1 - b14 * h4 - b15 * h5
    hb2 = h2 - b24 * h4 - b25 * h5
    p, dp, ddp = profile_at(t)
    x, y, l, d, th = q
    dx, dy, dl, dd, dth = qd
    e1, e2, e3 = x - START[0] - SPAN[0] * p, y - START[1] - SPAN[1] * p, l - START[2] - SPAN[2] * p
    de1, de2, de3 = dx - SPAN[0] * dp, dy - SPAN[1] * dp, dl - SPAN[2] * dp
    v1 = SPAN[0] * ddp - LAM1 * de1 - K1 * dd
    v2 = SPAN[1] * ddp - LAM2 * de2 - K2 * dth
    v3 = SPAN[2] * ddp - LAM3 * de3
    w1 = KS1 * sat(de1 + LAM1 * e1 + K1 * d)
    w2 = KS2 * sat(de2 + LAM2 * e2 + K2 * th)
    w3 = KS3 * sat(de3 + LAM3 * e3)
    u = (
        a11 * v1 + a12 * v2 + a13 * v3 + hb1 - w1,
        a12 * v1 + a22 * v2 + a23 * v3 + hb2 - w2,
        a13 * v1 + a23 * v2 + a33 * v3 + h3 - w3,
    )
    # The plant: Mbar qdd_a = u - hbar by Cramer's rule, qdd_u = D^-1 (-h_u - B^T qdd_a).
    r1, r2, r3 = u[0] - hb1, u[1] - hb2, u[2] - h3
    c11, c12, c13 = a22 * a33 - a23 * a23, a13 * a23 - a12 * a33, a12 * a23 - a13 * a22
    c22, c23, c33 = a11 * a33 - a13 * a13, a12 * a13 - a11 * a23, a11 * a22 - a12 * a12
    inv = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
    ddx = (c11 * r1 + c12 * r2 + c13 * r3) * inv
    ddy = (c12 * r1 + c22 * r2 + c23 * r3) * inv
    ddl = (c13 * r1 + c23 * r2 + c33 * r3) * inv
    return u, (ddx, ddy, ddl, -(h4 + m14 * ddx + m24 * ddy) * i4, -(h5 + m15 * ddx + m25 * ddy) * i5)


def rhs(t, y):
    y = y.tolist()
    return y[5:] + list(law_and_plant(t, y[:5], y[5:], ship_at(t))[1])


Y0 = np.array([0, 0, 10.0, 0, 0, 0, 0, 0, 0, 0])


def check_against_the_package(reference, rng):
    """Largest relative deviation of this file's ship, reference, law and model from the
    package's (WaveShipMotion.sample, ShapedReference.sample, the core's TP-SMC and
    accelerations) at random states and at states of the reference run."""
    worst = dict.fromkeys(("ship", "reference", "u", "qdd"), 0.0)
    # Random states lie far outside the boundary layer (sat at +-1), the reference run's inside it.
    picks = [
        (
            rng.uniform(0, DURATION),
            rng.uniform([-2, -2, 6, -0.3, -0.3], [7, 12, 12, 0.3, 0.3]),
            rng.uniform(-1, 1, 5),
        )
        for _ in range(3)
    ]
    picks += [(reference.t[k], reference.q[k], reference.qd[k]) for k in rng.integers(1, len(reference.t), 3)]
    for t, q, qd in picks:
        ship = SHIP.sample([t])[0]
        r = PLAN.sample([t])
        ref = np.array([r.position[0], r.velocity[0], r.acceleration[0]])
        p, dp, ddp = profile_at(t)
        mine = np.array(
            [
                [a + s * p for a, s in zip(START, SPAN, strict=True)],
                [s * dp for s in SPAN],
                [s * ddp for s in SPAN],
            ]
        )
        u_core = SMC_CORE.evaluate(float(t), q, qd, ref, ship)["force"]
        qdd_core = oc.accelerations(P, q, qd, u_core, ship)
        u, qdd = law_and_plant(float(t), q.tolist(), qd.tolist(), ship.tolist())
        for key, a, b in (
            ("ship", ship_at(float(t)), ship),
            ("reference", mine, ref),
            ("u", u, u_core),
            ("qdd", qdd, qdd_core),
        ):
            worst[key] = max(worst[key], float(np.abs(np.subtract(a, b)).max() / np.abs(b).max()))
    return worst


def scenario(dt, record_every=1):
    """The run of section 1 at step dt, recording every record_every-th step."""
    return oc.Scenario(
        controller=SMC,
        move=MOVE,
        ship=SHIP,
        duration=DURATION,
        dt=dt,
        control_mode="continuous",
        record_every=record_every,
    )


def ours(dt):
    return oc.simulate(scenario(dt))


def main() -> None:
    print(
        f"machine: {os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {__import__('scipy').__version__}\n"
    )
    print(f"1. TP-SMC in Sea State III, {DURATION:g} s, accuracy against ours at dt = 0.1 ms")
    load = os.getloadavg()
    reference = ours(1e-4)
    assert reference.complete
    grid = np.arange(0, DURATION + 1e-9, 0.1)
    truth = np.array([np.interp(grid, reference.t, reference.q[:, i]) for i in range(5)])

    def errors(t, q):
        """(final-state error, trajectory error) of q (5, len(t)) against the reference."""
        path = np.array([np.interp(grid, t, q[i]) for i in range(5)])
        return float(np.abs(q[:, -1] - truth[:, -1]).max()), float(np.abs(path - truth).max())

    half = ours(2e-4)
    print(
        f"   the reference's own error, estimated by dt = 0.2 ms against it: trajectory {errors(half.t, half.q.T)[1]:.1e}"
    )
    worst = check_against_the_package(reference, np.random.default_rng(1))
    print(
        "   the numpy right-hand side against the package (offshore_crane.accelerations, the core's TP-SMC,"
    )
    print("   WaveShipMotion.sample, ShapedReference.sample) at 3 random states and 3 of the reference run,")
    print("   largest relative deviation: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    assert max(worst.values()) < 1e-12, worst
    y = Y0 + 0.01
    per_call, _ = best(lambda: [rhs(1.0 + 1e-3 * i, y) for i in range(2000)], repeat=5)
    print(f"   one evaluation of the numpy right-hand side: {per_call / 2000 * 1e6:.1f} us")

    chosen = {}  # (name, level) -> (setting, label, run)

    def sweep(name, settings, label, run):
        """Runs settings loosest first until every level is reached; keeps the loosest that
        reaches each level. run(setting) -> (t, q (5, n), evaluations), or None if it failed."""
        print(f"   {name}:")
        for setting in settings:
            out = run(setting)
            e = errors(out[0], out[1]) if out is not None else (math.inf, math.inf)
            note = f"{out[2]:7d} evaluations, trajectory error {e[1]:.1e}" if out is not None else "failed"
            print(f"      {label(setting)}: {note}")
            for level in LEVELS:
                if (name, level) not in chosen and e[1] <= level:
                    chosen[name, level] = (setting, label, run)
            if all((name, level) in chosen for level in LEVELS):
                break

    def scipy_run(method):
        def run(tol):
            sol = solve_ivp(rhs, (0, DURATION), Y0, method=method, rtol=tol, atol=tol / 100, t_eval=grid)
            return (sol.t, sol.y[:5], sol.nfev) if sol.success else None

        return run

    # The Scenario is built once per step, as the right-hand side and its constants are built
    # once for the integrators above (the Scenario plans the move when it is made, as PLAN is
    # planned once above; simulate still describes the run every time); it records the
    # trajectory on the 0.1 s grid the errors are taken on, as t_eval asks the integrators for
    # exactly those points.
    scenarios = {}

    def ours_run(dt):
        if dt not in scenarios:
            scenarios[dt] = scenario(dt, record_every=round(0.1 / dt))
        r = oc.simulate(scenarios[dt])
        return (r.t, r.q.T, 4 * r.scenario.steps) if r.complete else None

    def tol_label(tol):
        return f"rtol {tol:.1e}"

    names = ["scipy solve_ivp RK45", "scipy solve_ivp DOP853"]
    sweep(names[0], TOLERANCES, tol_label, scipy_run("RK45"))
    sweep(names[1], TOLERANCES, tol_label, scipy_run("DOP853"))
    # Beyond the explicit pair: the closed loop is stiff. Inside the boundary layer s relaxes at
    # K / (mu Mbar), up to K2 / (mu m_t) = 150 1/s for y, which holds every explicit method's
    # step near 20 ms whatever the tolerance (offshore-crane's RK4 too: stable below 18.6 ms).
    # A user who knows this picks a stiff solver.
    for method in ("LSODA", "Radau"):
        names.append(f"scipy solve_ivp {method} (stiff)")
        sweep(names[-1], TOLERANCES, tol_label, scipy_run(method))
    try:
        import control as ct

        calls = [0]

        def counted(t, x, u, params):
            calls[0] += 1
            return rhs(t, x)

        counting = ct.nlsys(counted, None, states=10, inputs=0, outputs=10)
        system = ct.nlsys(lambda t, x, u, params: rhs(t, x), None, states=10, inputs=0, outputs=10)
        evaluations = {}

        def control_run(tol):
            # The first run at a tolerance counts the evaluations; the timed repetitions do not.
            first = tol not in evaluations
            calls[0] = 0
            try:
                resp = ct.input_output_response(
                    counting if first else system,
                    grid,
                    0,
                    Y0,
                    solve_ivp_method="RK45",
                    solve_ivp_kwargs={"rtol": tol, "atol": tol / 100},
                )
            except RuntimeError:
                return None
            if first:
                evaluations[tol] = calls[0]
            return resp.time, resp.states[:5], evaluations[tol]

        names.append("python-control input_output_response (RK45)")
        sweep(names[-1], TOLERANCES, tol_label, control_run)
    except ImportError:
        print("   python-control not installed (pip install control): row skipped")
    sweep("offshore-crane continuous", STEPS, lambda dt: f"dt = {dt * 1e3:.3g} ms", ours_run)

    # The chosen runs are timed in interleaved rounds, so that a burst of load on the machine
    # falls on all of them alike; each keeps its best round.
    timed: dict[tuple[Any, Any], tuple[Any, float, Any]] = {
        (name, setting): (run, math.inf, None) for (name, _), (setting, _, run) in chosen.items()
    }
    for _ in range(ROUNDS):
        for key, (run, fastest, _) in timed.items():
            start = time.perf_counter()
            out = run(key[1])
            timed[key] = (run, min(fastest, time.perf_counter() - start), out)
    runs = {}  # (name, level) -> (label, time, evaluations, (final error, trajectory error))
    for (name, level), (setting, label, _) in chosen.items():
        _, elapsed, out = timed[name, setting]
        runs[name, level] = (label(setting), elapsed, out[2], errors(out[0], out[1]))
    print(
        f"\n   times: best of {ROUNDS} interleaved rounds; load average before and after: "
        f"{load[0]:.2f}, {os.getloadavg()[0]:.2f}"
    )

    for level in LEVELS:
        print(
            f"\n   at trajectory error <= {level:.0e} (evaluations: of the right-hand side; offshore-crane's: 4 per RK4 step):"
        )
        mine = runs.get(("offshore-crane continuous", level))
        for name in [*names, "offshore-crane continuous"]:
            if (name, level) not in runs:
                print(f"      {name:45s} did not reach it")
                continue
            setting, elapsed, n, (e_final, e_path) = runs[name, level]
            ratio = f"{elapsed / mine[1]:7.1f}x offshore-crane's time" if mine else ""
            print(
                f"      {name:45s} {setting:15s} {elapsed:8.4f} s, {n:7d} evaluations ({elapsed / n * 1e6:5.1f} us each), "
                f"error final {e_final:.1e}, trajectory {e_path:.1e}  {ratio}"
            )

    print("\n2. A 60 s scenario at 1 kHz from Python, all Python work included")
    still = oc.Scenario(duration=60.0)
    wavy = still.replace(ship=SHIP)
    t_still, _ = best(lambda: oc.simulate(still), repeat=5)
    t_wavy, _ = best(lambda: oc.simulate(wavy), repeat=3)
    print(f"   still water:     {t_still * 1e3:6.1f} ms ({60 / t_still:,.0f}x real time)")
    print(
        f"   Sea State III:   {t_wavy * 1e3:6.1f} ms (the sea generated in the loop, ratio {t_wavy / t_still:.2f})"
    )

    print("\n3. Batch of 8 scenarios (40 s, Sea State III, the same sea)")
    batch = [
        wavy.replace(duration=40.0, controller=c) for c in (oc.TPSMC(), oc.ASMC(), oc.TPPD(), oc.TPSMC(k1=20))
    ] * 2
    t1, _ = best(lambda: oc.simulate_batch(batch, threads=1), repeat=2)
    tn, _ = best(lambda: oc.simulate_batch(batch, threads=None), repeat=2)
    print(
        f"   simulate_batch, everything:  1 thread {t1:.3f} s, all cores {tn:.3f} s: speed-up {t1 / tn:.2f}x"
    )
    from offshore_crane.runs import describe

    descriptions = [describe(s) for s in batch]
    c1, _ = best(lambda: _core.run_batch(descriptions, 1), repeat=2)
    cn, _ = best(lambda: _core.run_batch(descriptions, None), repeat=2)
    print(
        f"   the Rust runs alone:         1 thread {c1:.3f} s, all cores {cn:.3f} s: speed-up {c1 / cn:.2f}x"
    )

    print("\n4. A controller written in Python (Simulator, one RK4 step per call), 5 s at 1 kHz")
    pd = oc.TPPD()
    kp, kd = np.array(pd.kp), np.array(pd.kd)

    def law(t, q, qd, reference, ship):
        return (
            -kp * (q[:3] - reference[0])
            - kd * (qd[:3] - reference[1])
            + np.array([pd.ku1 * q[3], pd.ku2 * q[4], 0.0])
        )

    short = oc.Scenario(controller=pd, duration=5.0)
    t_rust, _ = best(lambda: oc.simulate(short))
    t_py, _ = best(lambda: oc.simulate(short.replace(controller=law)))
    steps = short.steps
    print(f"   Rust TP-PD:   {t_rust / steps * 1e6:6.2f} us per step")
    print(f"   Python TP-PD: {t_py / steps * 1e6:6.2f} us per step ({t_py / t_rust:.0f}x slower)")


if __name__ == "__main__":
    main()
