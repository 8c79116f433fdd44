//! The reference governor of the MPC: when the planned reference asks more of the drives than
//! they give, it is followed more slowly along its own path instead of being chased.
//!
//! The tracked reference is the planned one at a governed time `tau(t)`, advancing at a speed
//! `s = tau' <= 1` (time scaling):
//!
//! ```text
//! r_g(t) = r(tau),    r_g' = s r'(tau),    r_g'' = s^2 r''(tau)
//! ```
//!
//! (the path's own `s' r'(tau)` is left out of the acceleration fed forward: it is small while
//! s follows the plan's acceleration, and where s jumps, on a run that starts on a plan too
//! fast, it would be an impulse; the MPC plans again at every sample).
//!
//! At each sample `s` is the largest speed, at most 1, at which every axis's acceleration
//! `s^2 |r_i''(tau)|` fits the share `eta` (the MPC's `reference_share`) of what its drive can give the
//! rigid body, `A_i = eta (F_i - w_i) / m_i` (`m = m_t + m_p`, `w = 0` horizontally; `m = m_p`,
//! `w = m_p g` on the hoist): `s = min(1, min_i sqrt(A_i / |r_i''(tau)|))`. The rest of each drive
//! is left for the sea and the sway. The speed only falls while the plan moves: without a
//! look ahead, speed regained on the plan's coast would have to be shed in its braking. Because the governed reference moves along the planned path, it never passes the
//! planned target: it arrives later, at rest, where the plan arrives (a chased infeasible
//! reference is overshot by metres with the drives at 60 %, `docs/control.md`).
//!
//! The governed time lags by `lambda = t - tau`, at most [`MAX_LAG`] ([`HISTORY_ENTRIES`] - 1
//! spacings of [`HISTORY_STEP`], 7.5 s): the planned reference is kept at that spacing in a line of entries
//! (time, position, velocity, acceleration of x, y, l) and read at `tau` by the quintic Hermite
//! interpolant of the two entries around it (exact for a quintic; the shaped move is a sum of
//! shifted quintics, whose jerk jumps between entries; the newest "entry" is the planned
//! reference of this sample). A lag that would pass [`MAX_LAG`] is held there: the governed
//! reference then runs at the plan's rate, that far behind, no longer slowed.
//!
//! The lag is dropped only once the plan has been at rest from tau to now: a reference that
//! never rests (a hoist compensating heave) keeps the lag it took for the rest of the run.
//!
//! While the lag is zero and the plan fits the drives, the planned reference is tracked
//! unchanged, to the bit (runs whose plans fit are those of an MPC without the governor).

use crate::state::ActuatedReference;
use nalgebra::Vector3;

/// The spacing of the planned reference's entries, s.
pub const HISTORY_STEP: f64 = 0.5;
/// The entries kept: a lag of up to 15 spacings ([`MAX_LAG`]).
pub const HISTORY_ENTRIES: usize = 16;
/// The longest lag, s: the line's span (entries are at least [`HISTORY_STEP`] apart, so a full
/// line always reaches this far back). At it, the governed time is held this far behind and
/// advances at the plan's rate.
pub const MAX_LAG: f64 = (HISTORY_ENTRIES - 1) as f64 * HISTORY_STEP;
/// A plan whose velocity and acceleration are within this (m/s, m/s^2) is at rest.
pub const REST: f64 = 1e-9;
/// Numbers in one entry: its time, then position, velocity and acceleration of x, y, l.
const ENTRY: usize = 10;
/// Numbers before the entries: lag, speed, time, newest, filled.
const HEAD: usize = 5;

/// The reference governor's state, kept in the MPC's internal states: the time scaling
/// `r_g(t) = r(tau)`, `r_g' = s r'(tau)`, `r_g'' = s^2 r''(tau)` with `s = tau' <= 1` the largest
/// speed at which every axis's acceleration fits its bound ([`acceleration_bounds`]), falling
/// only while the plan moves (docs/control.md, "Reference governor").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorState {
    /// lambda = t - tau at the last sample, s (>= 0).
    pub lag: f64,
    /// s = tau' over the last sample (0 to 1; 1 before the first).
    pub speed: f64,
    /// The last sample's time, s (0 before the first): tau advances by s times the time since.
    pub time: f64,
    /// The entries in the order they were taken, a ring: `entries[newest]` is the newest.
    pub entries: [[f64; ENTRY]; HISTORY_ENTRIES],
    /// The newest entry's place in the ring.
    pub newest: usize,
    /// How many entries hold a planned reference (0 before the first sample).
    pub filled: usize,
}

impl GovernorState {
    /// Before the first sample: no lag, full speed, no entries.
    pub const START: GovernorState = GovernorState {
        lag: 0.0,
        speed: 1.0,
        time: 0.0,
        entries: [[0.0; ENTRY]; HISTORY_ENTRIES],
        newest: 0,
        filled: 0,
    };

    /// How many numbers [`GovernorState::write`] gives.
    pub const LEN: usize = HEAD + HISTORY_ENTRIES * ENTRY;

    /// The state as numbers: lag, speed, time, newest, filled, then the entries in ring order.
    pub fn write(&self, out: &mut [f64]) {
        let head = self.head();
        let numbers = head.iter().chain(self.entries.iter().flatten());
        for (slot, v) in out.iter_mut().zip(numbers) {
            *slot = *v;
        }
    }

    /// A state from numbers laid out as [`GovernorState::write`] (finite, checked before);
    /// `Err` names the number that is out of its range.
    pub fn read(values: &[f64]) -> Result<GovernorState, (&'static str, f64, &'static str)> {
        let at = |i: usize| values.get(i).copied().unwrap_or(f64::NAN);
        let (lag, speed, time, newest, filled) = (at(0), at(1), at(2), at(3), at(4));
        let whole = |v: f64| v >= 0.0 && v < HISTORY_ENTRIES as f64 && v == libm::floor(v);
        if lag.is_nan() || lag < 0.0 {
            return Err(("governor lag", lag, "must be >= 0 s"));
        }
        if !(0.0..=1.0).contains(&speed) {
            return Err(("governor speed", speed, "must be from 0 to 1"));
        }
        if !time.is_finite() {
            return Err(("governor time", time, "must be finite"));
        }
        if !whole(newest) {
            return Err((
                "governor newest entry",
                newest,
                "must be a whole number from 0 to 15",
            ));
        }
        if !(whole(filled) || filled == HISTORY_ENTRIES as f64) {
            return Err((
                "governor filled entries",
                filled,
                "must be a whole number from 0 to 16",
            ));
        }
        let mut entries = [[0.0; ENTRY]; HISTORY_ENTRIES];
        for (k, v) in entries.iter_mut().flatten().enumerate() {
            *v = at(HEAD + k);
        }
        let state = GovernorState {
            lag,
            speed,
            time,
            entries,
            newest: newest as usize,
            filled: filled as usize,
        };
        // The entries' times rise from the oldest to the newest, which is at most the last
        // sample's time (a line read at tau relies on it).
        let mut later = time;
        for k in 0..state.filled {
            let t = state.entry_time(k);
            if t.is_nan() || t > later || (k > 0 && t == later) {
                return Err((
                    "governor entry time",
                    t,
                    "must rise from the oldest entry to the newest, and be at most the last sample's time",
                ));
            }
            later = t;
        }
        Ok(state)
    }

    /// Every number of the state in [`GovernorState::write`]'s order.
    pub fn numbers(&self) -> impl Iterator<Item = f64> + '_ {
        self.head()
            .into_iter()
            .chain(self.entries.iter().flatten().copied())
    }

    /// The numbers before the entries.
    pub fn head(&self) -> [f64; HEAD] {
        [
            self.lag,
            self.speed,
            self.time,
            self.newest as f64,
            self.filled as f64,
        ]
    }

    /// The entries that hold a planned reference, newest first.
    fn newest_first(&self) -> impl Iterator<Item = &[f64; ENTRY]> + '_ {
        (0..self.filled).filter_map(move |k| {
            self.entries
                .get((self.newest + HISTORY_ENTRIES - k) % HISTORY_ENTRIES)
        })
    }

    /// The time of the `k`-th newest entry (0 the newest; NaN past those filled).
    fn entry_time(&self, k: usize) -> f64 {
        self.newest_first()
            .nth(k)
            .and_then(|e| e.first())
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// The rigid-body acceleration bounds `A_i`: the share `eta` of each drive's spare force over
/// the mass it moves.
pub fn acceleration_bounds(eta: f64, force_limit: &[f64; 3], mt: f64, mp: f64, g: f64) -> [f64; 3] {
    let [fx, fy, fl] = *force_limit;
    [
        eta * fx / (mt + mp),
        eta * fy / (mt + mp),
        eta * (fl - mp * g) / mp,
    ]
}

/// The largest speed at most 1 at which `s^2 |a_i| <= bound_i` on every axis.
fn speed_for(acceleration: &[f64; 3], bounds: &[f64; 3]) -> f64 {
    let mut s2: f64 = 1.0;
    for (a, b) in acceleration.iter().zip(bounds.iter()) {
        if a.abs() * s2 > *b {
            s2 = b / a.abs();
        }
    }
    libm::sqrt(s2)
}

fn entry_of(time: f64, r: &ActuatedReference) -> [f64; ENTRY] {
    let (p, v, a) = (&r.position, &r.velocity, &r.acceleration);
    [time, p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z]
}

/// The quintic Hermite interpolant between entries `e0` and `e1` at time `tau` (position,
/// velocity, acceleration matched at both ends): with `u = (tau - t0) / h`,
/// `p(u) = sum c_k u^k`, `c0 = p0`, `c1 = h v0`, `c2 = h^2 a0 / 2` and, from
/// `P = p1 - c0 - c1 - c2`, `V = h v1 - c1 - 2 c2`, `A = h^2 a1 - 2 c2`:
/// `c3 = 10 P - 4 V + A / 2`, `c4 = -15 P + 7 V - A`, `c5 = 6 P - 3 V + A / 2`.
fn hermite(e0: &[f64; ENTRY], e1: &[f64; ENTRY], tau: f64) -> ActuatedReference {
    let at = |e: &[f64; ENTRY], k: usize| e.get(k).copied().unwrap_or(f64::NAN);
    let (t0, t1) = (at(e0, 0), at(e1, 0));
    let h = t1 - t0;
    let u = if h > 0.0 {
        ((tau - t0) / h).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let (mut position, mut velocity, mut acceleration) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let axes = position
        .iter_mut()
        .zip(velocity.iter_mut())
        .zip(acceleration.iter_mut());
    for (i, ((p_i, v_i), a_i)) in axes.enumerate() {
        let (p0, v0, a0) = (at(e0, 1 + i), at(e0, 4 + i), at(e0, 7 + i));
        let (p1, v1, a1) = (at(e1, 1 + i), at(e1, 4 + i), at(e1, 7 + i));
        let (c0, c1, c2) = (p0, h * v0, 0.5 * h * h * a0);
        let big_p = p1 - c0 - c1 - c2;
        let big_v = h * v1 - c1 - 2.0 * c2;
        let big_a = h * h * a1 - 2.0 * c2;
        let c3 = 10.0 * big_p - 4.0 * big_v + 0.5 * big_a;
        let c4 = -15.0 * big_p + 7.0 * big_v - big_a;
        let c5 = 6.0 * big_p - 3.0 * big_v + 0.5 * big_a;
        let p = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))));
        let dp = c1 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)));
        let ddp = 2.0 * c2 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5));
        let (v, a) = if h > 0.0 {
            (dp / h, ddp / (h * h))
        } else {
            (v1, a1)
        };
        (*p_i, *v_i, *a_i) = (p, v, a);
    }
    ActuatedReference {
        position: Vector3::from(position),
        velocity: Vector3::from(velocity),
        acceleration: Vector3::from(acceleration),
    }
}

impl GovernorState {
    /// The planned reference at `tau` (at most `time`, the sample's, where `planned` is the plan).
    fn planned_at(&self, tau: f64, time: f64, planned: &ActuatedReference) -> ActuatedReference {
        let now = entry_of(time, planned);
        let mut later = now;
        for entry in self.newest_first() {
            if entry.first().is_some_and(|t| *t <= tau) {
                return hermite(entry, &later, tau);
            }
            later = *entry;
        }
        hermite(&later, &later, tau)
    }

    /// Whether the plan is at rest at `tau` (`at_tau`), now (`planned`) and at every entry
    /// between: velocity and acceleration within [`REST`] on every axis.
    fn at_rest_since(&self, tau: f64, at_tau: &ActuatedReference, planned: &ActuatedReference) -> bool {
        let still = |r: &ActuatedReference| r.velocity.amax() <= REST && r.acceleration.amax() <= REST;
        if !(still(at_tau) && still(planned)) {
            return false;
        }
        for entry in self.newest_first() {
            if entry.first().is_some_and(|t| *t < tau) {
                break;
            }
            if entry.iter().skip(4).any(|v| v.abs() > REST) {
                return false;
            }
        }
        true
    }

    /// The oldest entry's time (the sample's own before any).
    fn oldest_time(&self, time: f64) -> f64 {
        if self.filled == 0 {
            return time;
        }
        self.entry_time(self.filled - 1)
    }

    /// The sample at `time`, with `planned` the planned reference there and `bounds` the axes'
    /// acceleration bounds ([`acceleration_bounds`]): the reference to track, the state advanced
    /// in place (the MPC's internal states are copied aside whole around a sample; this line is
    /// 1.3 kB of them). The governed time advances by the speed times the time since the last
    /// sample, whatever the samples' spacing; a time before the last sample's (a clock set back)
    /// starts the governor over.
    pub fn sample(&mut self, time: f64, planned: &ActuatedReference, bounds: &[f64; 3]) -> ActuatedReference {
        if self.filled > 0 && (time.is_nan() || time < self.time) {
            *self = GovernorState::START;
        }
        let elapsed = if self.filled == 0 { 0.0 } else { time - self.time };
        self.time = time;
        if self.filled == 0 || time - self.entry_time(0) >= HISTORY_STEP {
            if self.filled > 0 {
                self.newest = (self.newest + 1) % HISTORY_ENTRIES;
            }
            if let Some(slot) = self.entries.get_mut(self.newest) {
                *slot = entry_of(time, planned);
            }
            self.filled = (self.filled + 1).min(HISTORY_ENTRIES);
        }
        let acceleration: [f64; 3] = planned.acceleration.into();
        if self.lag == 0.0 && self.speed == 1.0 && speed_for(&acceleration, bounds) == 1.0 {
            return *planned;
        }
        // The governed time advances by the last sample's speed; a lag longer than the line is
        // held at MAX_LAG (the oldest entry's time bounds it before the line is full).
        let wanted = self.lag + (1.0 - self.speed) * elapsed;
        let lag = wanted.min(MAX_LAG).min(time - self.oldest_time(time)).max(0.0);
        let held = lag < wanted;
        let tau = time - lag;
        let at_tau = self.planned_at(tau, time, planned);
        if self.at_rest_since(tau, &at_tau, planned) {
            // Nothing of the plan lies between tau and now: the governed reference rejoins it.
            self.lag = 0.0;
            self.speed = 1.0;
            return *planned;
        }
        // The speed only falls while the plan moves (no lookahead: a speed regained on the
        // plan's coast would have to be shed in its braking, where s' r' adds to the braking).
        let speed = self.speed.min(speed_for(&at_tau.acceleration.into(), bounds));
        self.lag = lag;
        self.speed = speed;
        // Held at the longest lag, tau advances at the plan's rate: its velocity and
        // acceleration unscaled, so that the reference fed forward is the one that moves.
        let fed = if held { 1.0 } else { speed };
        ActuatedReference {
            position: at_tau.position,
            velocity: at_tau.velocity * fed,
            acceleration: at_tau.acceleration * (fed * fed),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    /// A quintic in time on each axis, its derivatives exact.
    fn quintic(t: f64) -> ActuatedReference {
        let c = [
            [0.3, -0.2, 0.05, 0.01, -0.002, 1e-4],
            [1.0, 0.5, -0.1, 0.02, 0.0, -3e-5],
            [10.0, 0.0, 0.0, -0.01, 0.001, 0.0],
        ];
        let mut p = [0.0; 3];
        let mut v = [0.0; 3];
        let mut a = [0.0; 3];
        for i in 0..3 {
            for (k, ck) in c[i].iter().enumerate() {
                let kf = k as f64;
                p[i] += ck * t.powi(k as i32);
                if k >= 1 {
                    v[i] += kf * ck * t.powi(k as i32 - 1);
                }
                if k >= 2 {
                    a[i] += kf * (kf - 1.0) * ck * t.powi(k as i32 - 2);
                }
            }
        }
        ActuatedReference {
            position: Vector3::from(p),
            velocity: Vector3::from(v),
            acceleration: Vector3::from(a),
        }
    }

    #[test]
    fn the_interpolant_is_exact_for_a_quintic() {
        let (t0, t1) = (1.3, 1.8);
        let e0 = entry_of(t0, &quintic(t0));
        let e1 = entry_of(t1, &quintic(t1));
        for k in 0..=10 {
            let tau = t0 + (t1 - t0) * k as f64 / 10.0;
            let got = hermite(&e0, &e1, tau);
            let want = quintic(tau);
            // Rounding of the coefficients of a degree-5 polynomial in u: measured 2e-15 at
            // most; 1e-12 allows for other CPUs' libm-free arithmetic being the same.
            assert!((got.position - want.position).amax() < 1e-12);
            assert!((got.velocity - want.velocity).amax() < 1e-11);
            assert!((got.acceleration - want.acceleration).amax() < 1e-10);
        }
    }

    #[test]
    fn a_plan_that_fits_passes_through_unchanged() {
        let bounds = [1e3; 3];
        let mut state = GovernorState::START;
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let planned = quintic(t);
            assert_eq!(state.sample(t, &planned, &bounds), planned);
        }
        assert_eq!(state.lag, 0.0);
        assert_eq!(state.filled, 4); // one entry every 0.5 s over 2 s: at 0, 0.5, 1 and 1.5 s
    }

    #[test]
    fn a_plan_too_fast_is_followed_along_its_path_within_the_bound() {
        // A rest-to-rest quintic of 4 m in 4 s on x asks a peak 5.77/16 * 4 = 1.44 m/s^2;
        // the bound is 0.5.
        let plan = |t: f64| {
            let u = (t / 4.0).clamp(0.0, 1.0);
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let ds = if t < 4.0 {
                30.0 * u * u * (1.0 - u) * (1.0 - u) / 4.0
            } else {
                0.0
            };
            let dds = if t < 4.0 {
                60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / 16.0
            } else {
                0.0
            };
            ActuatedReference {
                position: Vector3::new(4.0 * s, 0.0, 10.0),
                velocity: Vector3::new(4.0 * ds, 0.0, 0.0),
                acceleration: Vector3::new(4.0 * dds, 0.0, 0.0),
            }
        };
        let bounds = [0.5, 0.5, 1.0];
        let mut state = GovernorState::START;
        let mut last = 0.0;
        let mut worst: f64 = 0.0;
        let mut longest: f64 = 0.0;
        for k in 0..12000 {
            let t = k as f64 * 1e-3;
            let reference = state.sample(t, &plan(t), &bounds);
            let x = reference.position.x;
            assert!(x >= last - 1e-12 && x <= 4.0 + 1e-12, "at {t}: {x}");
            last = x;
            worst = worst.max(reference.acceleration.x.abs());
            longest = longest.max(state.lag);
        }
        // s^2 |a(tau)| is held to the bound by construction (the speed only falls, and s' r'
        // is not fed forward): the bound to rounding.
        assert!(worst <= 0.5 + 1e-12, "{worst}");
        // The peak needs s = sqrt(0.5 / 1.44) = 0.59, reached from the middle of the
        // acceleration on: a lag of 2.55 s at arrival (measured), where 4 / 0.59 - 4 = 2.8 s
        // bounds it.
        assert!(longest > 2.3 && longest < 2.8, "{longest}");
        // It arrives, and at rest the governor rejoins the plan.
        assert_eq!(last, 4.0);
        assert_eq!((state.lag, state.speed), (0.0, 1.0));
    }

    /// A rest-to-rest quintic of `d` m in `T` s on x, and its derivatives.
    fn rest_to_rest(t: f64, d: f64, big_t: f64) -> ActuatedReference {
        let u = (t / big_t).clamp(0.0, 1.0);
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let moving = t < big_t;
        let ds = if moving {
            30.0 * u * u * (1.0 - u) * (1.0 - u) / big_t
        } else {
            0.0
        };
        let dds = if moving {
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (big_t * big_t)
        } else {
            0.0
        };
        ActuatedReference {
            position: Vector3::new(d * s, 0.0, 10.0),
            velocity: Vector3::new(d * ds, 0.0, 0.0),
            acceleration: Vector3::new(d * dds, 0.0, 0.0),
        }
    }

    /// A plan far too fast for its bound (40 m in 40 s, a peak 0.144 m/s^2, against 0.002)
    /// reaches the longest lag and is held there: the lag never passes MAX_LAG and the position
    /// moves by no more than the plan's top speed (1.875 m/s) allows in a sample, with no jump
    /// when an entry drops out of the line (a lag clamped to the oldest entry jumped 0.59 m).
    #[test]
    fn a_lag_past_the_line_is_held_without_jumps() {
        let bounds = [0.002, 0.002, 1.0];
        let mut state = GovernorState::START;
        let mut last = 0.0;
        let mut longest: f64 = 0.0;
        let dt = 1e-3;
        for k in 0..60000 {
            let t = k as f64 * dt;
            let x = state.sample(t, &rest_to_rest(t, 40.0, 40.0), &bounds).position.x;
            assert!(
                x - last <= 1.875 * dt * (1.0 + 1e-9) && x >= last,
                "at {t}: {last} -> {x}"
            );
            last = x;
            longest = longest.max(state.lag);
        }
        assert_eq!(longest, MAX_LAG);
    }

    /// The governed time advances with the time between samples, not a nominal period: samples
    /// 1 and 2 ms apart take the same lag over the move (to the speed's sampling, 1e-3 s).
    #[test]
    fn the_lag_follows_the_samples_times() {
        let bounds = [0.5, 0.5, 1.0];
        let lag_at = |dt: f64| {
            let mut state = GovernorState::START;
            let mut lag: f64 = 0.0;
            for k in 0..(4.0 / dt) as usize {
                let t = k as f64 * dt;
                state.sample(t, &rest_to_rest(t, 4.0, 4.0), &bounds);
                lag = lag.max(state.lag);
            }
            lag
        };
        let (fine, coarse) = (lag_at(1e-3), lag_at(2e-3));
        assert!(fine > 1.0 && (fine - coarse).abs() < 1e-2, "{fine} {coarse}");
    }

    /// A clock set back starts the governor over; entries out of order are refused.
    #[test]
    fn a_clock_set_back_starts_over_and_disordered_entries_are_refused() {
        let bounds = [0.1, 0.1, 1.0];
        let mut state = GovernorState::START;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            state.sample(t, &rest_to_rest(t, 4.0, 4.0), &bounds);
        }
        assert!(state.lag > 0.0 && state.filled == 6);
        let planned = rest_to_rest(0.0, 4.0, 4.0);
        assert_eq!(state.sample(0.0, &planned, &bounds), planned);
        assert_eq!((state.lag, state.filled, state.time), (0.0, 1, 0.0));
        let mut out = [0.0; GovernorState::LEN];
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            state.sample(t, &rest_to_rest(t, 4.0, 4.0), &bounds);
        }
        state.write(&mut out);
        assert!(GovernorState::read(&out).is_ok());
        let newest = HEAD + state.newest * ENTRY;
        out[newest] = state.time + 1.0; // the newest entry after the last sample
        assert!(GovernorState::read(&out).is_err());
        out[newest] = -1.0; // the newest entry before the older ones
        assert!(GovernorState::read(&out).is_err());
    }

    #[test]
    fn the_state_round_trips_through_numbers() {
        let mut state = GovernorState::START;
        let bounds = [0.01, 0.01, 0.01];
        for k in 0..700 {
            let t = k as f64 * 1e-3;
            state.sample(t, &quintic(t), &bounds);
        }
        let mut out = [0.0; GovernorState::LEN];
        state.write(&mut out);
        assert_eq!(GovernorState::read(&out).unwrap(), state);
        assert_eq!(state.numbers().collect::<std::vec::Vec<_>>(), out.to_vec());
        out[1] = 1.5;
        assert!(GovernorState::read(&out).is_err());
    }
}
