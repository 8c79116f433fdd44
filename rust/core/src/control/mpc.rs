//! Constrained linear model predictive control (MPC, not in the paper): the law a firmware
//! team deploys when the drives have limits the law must know. Each sample solves, per axis, a
//! quadratic program over a horizon of [`HORIZON_STEPS`] steps of `h = horizon / N` seconds,
//! by ADMM in a fixed iteration budget with a warm start, so that one sample has a known
//! worst-case cost.
//!
//! **Model.** Linearized about the load hanging at rest at the measured rope length l (as LQI,
//! `docs/control.md`), the crane splits into three axes. Each horizontal axis has the state
//! `xi = [p, v, s, w]` (position, velocity, sway, sway rate; s = delta for x, -theta for y):
//!
//! ```text
//! p' = v      v' = (u - m_p g s) / m_t + d_v      s' = w      w' = u / (m_t l) - W^2 s + d_w
//! ```
//!
//! with `W^2 = g (m_t + m_p) / (m_t l)`; the hoist `[p, v]` with `v' = (u + m_p g) / m_p + d_l`.
//! The terms d are the **measured disturbance**: the accelerations of the law's full nonlinear
//! model at the measured state, with the measured ship motion when a motion reference unit
//! gives one (still water otherwise) and the last applied force, minus those of the linear
//! model at the same point. They carry the ship's heave, roll and pitch, the Coriolis terms of
//! hoisting and what the linearization misses. The preset holds them over the horizon (at 1 kHz
//! the problem is solved again 3000 times per horizon, and a held disturbance costs nothing);
//! told the sea's period (`wave_period`), the law predicts each one's wave part, less the
//! observer's estimate, as the harmonic of that period through its present value and rate
//! (`docs/control.md`).
//!
//! **Integral action.** A disturbance observer adds to d the acceleration the law's own model
//! misses on each actuated axis (a wrong payload mass, friction): each sample compares the
//! measured velocities of x, y and l with those the last sample predicted (the full model under
//! the force it applied, plus the estimate) and moves the estimate by the difference over
//! [`OBSERVER_TIME_CONSTANT`]. With the payload believed 5 % wrong the move still ends within
//! 2e-5 m of its target (`tests/test_mpc.py`).
//!
//! The model is discretized exactly (zero-order hold) over h, in closed form (one sine-cosine
//! pair of `W h / 2` per sample, [`horizontal_step`]), at every sample at the measured l: the
//! schedule on the rope length is exact, and no table is stored.
//!
//! **Reference.** The planned reference `(p_r, v_r, a)` of the sample is extrapolated over the
//! horizon at constant acceleration. With `u_r = (m_t + m_p) a` and `s_r = a / g` (horizontal),
//! `u_r = m_p (a - g)` (hoist), `xi_r(t) = [p_r + v_r t + a t^2 / 2, v_r + a t, s_r, 0]` is an
//! exact trajectory of the linear model without disturbance, so the error `xi~ = xi - xi_r`
//! and `u~ = u - u_r` obey the same linear dynamics with the disturbance as the only affine term.
//!
//! **Problem.** Per axis, with `xi~_(k+1) = A xi~_k + B u~_k + E d`:
//!
//! ```text
//! minimize   sum_{k=1..N} xi~_k' Q xi~_k + sum_{k=0..N-1} r u~_k^2 + sum_{k=1..N-1} r_d (u_k - u_(k-1))^2
//! subject to |u_k| <= F                              (the drive's force, every step)
//!            |u_0 - u_prev| <= R T                   (its rate, over the control period T)
//!            |u_k - u_(k-1)| <= R h, k >= 1           (its rate, over the horizon)
//!            |s_k| <= s_max, k = 1..N                 (the sway, horizontal axes)
//! ```
//!
//! condensed onto the N inputs (`docs/control.md` writes out H, g and the rows). It is scaled
//! (inputs by F, rows to unit bounds, the cost to a unit mean diagonal) and solved by ADMM as
//! OSQP states it (Stellato et al. 2020), with `rho = 0.1`, `sigma = 1e-6`, relaxation 1.6: the
//! splitting TinyMPC uses (Nguyen et al. 2024), its linear system solved through a Cholesky
//! factor of the condensed `P + sigma I + rho A'A` (an N x N matrix, 8 x 8, cheaper than the
//! Riccati recursion for one input per axis, and the same iterates). The warm start is the last
//! sample's primal, slack and dual iterates. It stops when the primal and dual residuals are
//! both at most `tolerance` (in the scaled units), or when the budget of `iterations` ends.
//!
//! **Output.** The applied force is the first input clamped to its box (force limit and rate
//! window): feasible whatever the solver reached. `sliding` reports each axis's final residual
//! (the larger of the primal and dual; above `tolerance`: the budget ended unconverged), `gain`
//! its iterations. The law runs only sampled (its problem needs the period).
//!
//! Stellato, B., Banjac, G., Goulart, P., Bemporad, A., Boyd, S. (2020). OSQP: an operator
//! splitting solver for quadratic programs. Mathematical Programming Computation 12, 637-672.
//! Nguyen, K., Schoedel, S., Alavilli, A., Plancher, B., Manchester, Z. (2024). TinyMPC:
//! Model-predictive control on resource-constrained microcontrollers. ICRA 2024.

use super::governor::{acceleration_bounds, GovernorState};
use super::smc::given_or_built;
use super::{ControlOutput, Controller, Measurement, SAMPLED_ONLY};
use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::state::ActuatedReference;
use nalgebra::Vector3;

/// The horizon's steps N.
pub const HORIZON_STEPS: usize = 8;
const N: usize = HORIZON_STEPS;
/// The most constraint rows of one axis: N force rows, N - 1 rate rows, N sway rows.
pub const MPC_ROWS: usize = 3 * N - 1;
/// The largest W h (rad) of the horizon's step: shorter steps on short ropes.
pub const MAX_PHASE_STEP: f64 = 1.2;
/// The disturbance observer's time constant tau, s: the integral action settles a constant
/// acceleration error in a few tau (at least the control period). 1 s took out a wrong payload
/// belief 5 times closer but made the law lose every sea at a 300 ms measurement delay
/// (`docs/robustness.md`); 3 s keeps the margin of the law without an observer.
pub const OBSERVER_TIME_CONSTANT: f64 = 3.0;
/// The time constant of the low-pass whose difference from the measured disturbance gives its
/// rate (`d' = (d - d_f) / WAVE_FILTER`), s.
pub const WAVE_FILTER: f64 = 0.2;
/// The time constant of the measured disturbance's mean, about which its wave part
/// oscillates, s.
pub const WAVE_MEAN: f64 = 15.0;
/// The components of the measured disturbance: x's velocity and sway rows, y's, the hoist's.
const WAVE_PARTS: usize = 5;
/// The longest horizon accepted, s.
pub const MAX_HORIZON: f64 = 60.0;
/// The largest iteration budget accepted.
pub const MAX_ITERATIONS: f64 = 1000.0;

/// ADMM's step (rho), its proximal term (sigma) and over-relaxation (alpha), OSQP's defaults,
/// on the scaled problem (unit bounds, unit mean diagonal of the cost).
const RHO: f64 = 0.1;
/// 1 / rho, multiplied by instead of divided by.
const INVERSE_RHO: f64 = 10.0;
const SIGMA: f64 = 1e-6;
const RELAXATION: f64 = 1.6;

/// The settings of the MPC: its horizon, weights, limits and solver budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcSettings {
    /// The prediction horizon, s (> 0; N = 8 steps of horizon / 8).
    pub horizon: f64,
    /// Q on the position error of x, y, l, 1/m^2 (each > 0).
    pub position_weight: [f64; 3],
    /// Q on their velocity error, s^2/m^2 (each >= 0).
    pub velocity_weight: [f64; 3],
    /// Q on each sway angle's deviation from `a / g`, 1/rad^2 (>= 0).
    pub sway_weight: f64,
    /// Q on each sway rate, s^2/rad^2 (>= 0).
    pub sway_rate_weight: f64,
    /// r on each force's deviation from the reference's rigid-body force, 1/N^2 (each > 0).
    pub force_weight: [f64; 3],
    /// r_d on each force's change from one horizon step to the next, 1/N^2 (each >= 0).
    pub force_rate_weight: [f64; 3],
    /// F: the largest |force| of each drive, N (each > 0 and finite; the hoist's above the
    /// model's payload weight).
    pub force_limit: [f64; 3],
    /// R: the largest rate of change of each force, N/s (each > 0 and finite).
    pub rate_limit: [f64; 3],
    /// s_max: the largest |delta| and |theta| over the horizon, rad (> 0).
    pub sway_limit: f64,
    /// The ADMM iteration budget per axis and sample (a whole number, 1 to 1000).
    pub iterations: f64,
    /// The residual at which ADMM stops early, in the scaled units (> 0).
    pub tolerance: f64,
    /// eta: the share of each drive's spare force (`F` horizontally, `F - m_p g` on the hoist)
    /// that the tracked reference's rigid body may ask; a planned reference asking more is
    /// followed more slowly along its path (the reference governor, [`GovernorState`]).
    /// Above 0 and at most 1.
    pub reference_share: f64,
    /// The period of the sea the measured disturbance is predicted with over the horizon, s: 0
    /// holds it (the preset), a period T > 0 extrapolates its wave part as a harmonic of
    /// `2 pi / T` from its value and rate ([`WAVE_FILTER`], [`WAVE_MEAN`]).
    pub wave_period: f64,
}

impl MpcSettings {
    /// Our preset (the paper has no MPC): a 3 s horizon; Bryson's rule on 5 cm of position
    /// and 0.1 m/s of velocity error, 0.01 rad of sway and 0.02 rad/s of sway rate, 20 kN of
    /// horizontal and 50 kN of hoist correction force, 5 kN and 10 kN of change per step; drives
    /// of 50 kN (gantry, trolley) and 400 kN (hoist) changing at most 200 and 800 kN/s; sway
    /// within 0.1 rad; 8 iterations to a residual of 1e-4.
    pub const STANDARD: MpcSettings = MpcSettings {
        horizon: 3.0,
        position_weight: [400.0, 400.0, 400.0],
        velocity_weight: [100.0, 100.0, 100.0],
        sway_weight: 1e4,
        sway_rate_weight: 2500.0,
        force_weight: [2.5e-9, 2.5e-9, 4e-10],
        force_rate_weight: [4e-8, 4e-8, 1e-8],
        force_limit: [50e3, 50e3, 400e3],
        rate_limit: [200e3, 200e3, 800e3],
        sway_limit: 0.1,
        iterations: 8.0,
        tolerance: 1e-4,
        reference_share: 0.5,
        wave_period: 0.0,
    };

    fn validate(&self, model: &CraneParams) -> Result<(), Error> {
        let check =
            |name: &'static str, values: &[f64], allowed: &'static str, ok: fn(f64) -> bool| match values
                .iter()
                .find(|v| !ok(**v))
            {
                Some(&value) => Err(Error::InvalidParameter { name, value, allowed }),
                None => Ok(()),
            };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let horizon = |v: f64| v > 0.0 && v <= MAX_HORIZON;
        check(
            "horizon",
            &[self.horizon],
            "must be > 0 and at most 60 s",
            horizon,
        )?;
        check(
            "position_weight",
            &self.position_weight,
            "must be finite and > 0",
            positive,
        )?;
        check(
            "velocity_weight",
            &self.velocity_weight,
            "must be finite and >= 0",
            non_negative,
        )?;
        check(
            "sway_weight",
            &[self.sway_weight],
            "must be finite and >= 0",
            non_negative,
        )?;
        let rate = [self.sway_rate_weight];
        check("sway_rate_weight", &rate, "must be finite and >= 0", non_negative)?;
        check(
            "force_weight",
            &self.force_weight,
            "must be finite and > 0",
            positive,
        )?;
        let allowed = "must be finite and >= 0";
        check(
            "force_rate_weight",
            &self.force_rate_weight,
            allowed,
            non_negative,
        )?;
        check(
            "force_limit",
            &self.force_limit,
            "must be finite and > 0 N",
            positive,
        )?;
        check(
            "rate_limit",
            &self.rate_limit,
            "must be finite and > 0 N/s",
            positive,
        )?;
        check(
            "sway_limit",
            &[self.sway_limit],
            "must be finite and > 0 rad",
            positive,
        )?;
        let whole = |v: f64| (1.0..=MAX_ITERATIONS).contains(&v) && v == libm::floor(v);
        check(
            "iterations",
            &[self.iterations],
            "must be a whole number from 1 to 1000",
            whole,
        )?;
        check("tolerance", &[self.tolerance], "must be finite and > 0", positive)?;
        check(
            "reference_share",
            &[self.reference_share],
            "must be > 0 and at most 1",
            |v| v > 0.0 && v <= 1.0,
        )?;
        check(
            "wave_period",
            &[self.wave_period],
            "must be 0 (the disturbance held) or a sea's period, from 1 to 60 s",
            |v| v == 0.0 || (1.0..=60.0).contains(&v),
        )?;
        let weight = model.payload_mass() * model.gravity();
        if self.force_limit[2] <= weight {
            return Err(Error::InvalidParameter {
                name: "force_limit",
                value: self.force_limit[2],
                allowed: "the hoist's (third) must exceed the model's payload weight m_p g",
            });
        }
        Ok(())
    }
}

/// One axis's ADMM iterates, kept from sample to sample as the warm start (scaled units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisIterates {
    /// The inputs u~ / F over the horizon.
    pub x: [f64; N],
    /// The slack of each constraint row.
    pub z: [f64; MPC_ROWS],
    /// The dual of each constraint row.
    pub y: [f64; MPC_ROWS],
}

impl AxisIterates {
    const ZERO: AxisIterates = AxisIterates {
        x: [0.0; N],
        z: [0.0; MPC_ROWS],
        y: [0.0; MPC_ROWS],
    };
}

/// The MPC's internal states: the force it applied last and its warm start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcInternal {
    /// The force applied at the last sample, N (its rate window's centre).
    pub applied: [f64; 3],
    /// Whether a sample has been taken (the first has no rate window: the drives' force
    /// before the run is not known).
    pub started: bool,
    /// x, y, l.
    pub axes: [AxisIterates; 3],
    /// The observer's estimate of the acceleration the law's model misses on x, y and l,
    /// m/s^2 (a wrong payload mass, friction): the integral action.
    pub disturbance: [f64; 3],
    /// The velocities of x, y and l the last sample predicted for this one, m/s.
    pub predicted: [f64; 3],
    /// The measured disturbance low-passed over [`WAVE_FILTER`] and over [`WAVE_MEAN`] (x's
    /// velocity and sway rows, y's, the hoist's), for its prediction.
    pub wave: [[f64; WAVE_PARTS]; 2],
    /// How many samples the low-passes have seen (the mean is their running average until
    /// [`WAVE_MEAN`] is longer than the samples' span).
    pub wave_samples: f64,
    /// The reference governor's lag, speed and line of the planned reference.
    pub governor: GovernorState,
}

impl MpcInternal {
    /// How many numbers [`MpcInternal::values`] gives.
    pub const LEN: usize = 4 + 3 * (N + 2 * MPC_ROWS) + 6 + 2 * WAVE_PARTS + 1 + GovernorState::LEN;

    /// The states as numbers: the applied force, 1 if started (0 if not), per axis x, z, y, then
    /// the estimated disturbance, the predicted velocities, the disturbance's two low-passes (5
    /// each) and their sample count, and the governor's state.
    pub fn values(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        let started = [if self.started { 1.0 } else { 0.0 }];
        let parts = self
            .applied
            .iter()
            .chain(started.iter())
            .chain(
                self.axes
                    .iter()
                    .flat_map(|a| a.x.iter().chain(a.z.iter()).chain(a.y.iter())),
            )
            .chain(self.disturbance.iter())
            .chain(self.predicted.iter())
            .chain(self.wave.iter().flatten())
            .chain(core::iter::once(&self.wave_samples))
            .copied()
            .chain(self.governor.numbers());
        for (slot, v) in out.iter_mut().zip(parts) {
            *slot = v;
        }
        out
    }

    /// States from numbers laid out as [`MpcInternal::values`] (its length checked before):
    /// every number finite, and the started flag 0 or 1.
    pub fn from_values(values: &[f64]) -> Result<MpcInternal, Error> {
        if let Some((component, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                name: "the MPC's internal states",
                component,
                value,
            });
        }
        let mut it = values.iter().copied();
        let mut next = || it.next().unwrap_or(f64::NAN);
        let applied = [next(), next(), next()];
        let flag = next();
        if flag != 0.0 && flag != 1.0 {
            return Err(Error::InvalidParameter {
                name: "the MPC's internal states[3] (started)",
                value: flag,
                allowed: "must be 0 (no sample taken yet) or 1",
            });
        }
        let started = flag == 1.0;
        let mut axes = [AxisIterates::ZERO; 3];
        for axis in axes.iter_mut() {
            for v in axis
                .x
                .iter_mut()
                .chain(axis.z.iter_mut())
                .chain(axis.y.iter_mut())
            {
                *v = next();
            }
        }
        let disturbance = [next(), next(), next()];
        let predicted = [next(), next(), next()];
        let mut wave = [[0.0; WAVE_PARTS]; 2];
        for v in wave.iter_mut().flatten() {
            *v = next();
        }
        let wave_samples = next();
        if !(wave_samples >= 0.0 && wave_samples == libm::floor(wave_samples)) {
            return Err(Error::InvalidParameter {
                name: "the MPC's internal states (wave samples)",
                value: wave_samples,
                allowed: "must be a whole number of samples, >= 0",
            });
        }
        let start = Self::LEN - GovernorState::LEN;
        let governor = GovernorState::read(values.get(start..).unwrap_or_default())
            .map_err(|(name, value, allowed)| Error::InvalidParameter { name, value, allowed })?;
        Ok(MpcInternal {
            applied,
            started,
            axes,
            disturbance,
            predicted,
            wave,
            wave_samples,
            governor,
        })
    }

    /// The first number that is not finite, with its place in [`MpcInternal::values`].
    pub fn first_non_finite(&self) -> Option<(usize, f64)> {
        fn scan(values: &[f64], at: &mut usize) -> Option<(usize, f64)> {
            for v in values {
                if !v.is_finite() {
                    return Some((*at, *v));
                }
                *at += 1;
            }
            None
        }
        let mut at = 0;
        if let Some(found) = scan(&self.applied, &mut at) {
            return Some(found);
        }
        at += 1; // the started flag
        for axis in &self.axes {
            for part in [&axis.x[..], &axis.z[..], &axis.y[..]] {
                if let Some(found) = scan(part, &mut at) {
                    return Some(found);
                }
            }
        }
        scan(&self.disturbance, &mut at)
            .or_else(|| scan(&self.predicted, &mut at))
            .or_else(|| scan(self.wave.as_flattened(), &mut at))
            .or_else(|| scan(&[self.wave_samples], &mut at))
            .or_else(|| {
                self.governor
                    .numbers()
                    .enumerate()
                    .find(|(_, v)| !v.is_finite())
                    .map(|(k, v)| (at + k, v))
            })
    }

    /// Whether every number is finite (checked after every firmware sample, so summed rather
    /// than tested one by one: `v * 0` is 0 for a finite v and NaN for an infinite or NaN
    /// one, and the sums of four lanes are 0 only if every product was).
    pub fn is_finite(&self) -> bool {
        fn lanes(acc: &mut [f64; 4], values: &[f64]) {
            let mut chunks = values.chunks_exact(4);
            for c in chunks.by_ref() {
                for (a, v) in acc.iter_mut().zip(c) {
                    *a += v * 0.0;
                }
            }
            for (a, v) in acc.iter_mut().zip(chunks.remainder()) {
                *a += v * 0.0;
            }
        }
        let mut acc = [0.0; 4];
        lanes(&mut acc, &self.applied);
        for a in &self.axes {
            lanes(&mut acc, &a.x);
            lanes(&mut acc, &a.z);
            lanes(&mut acc, &a.y);
        }
        lanes(&mut acc, &self.disturbance);
        lanes(&mut acc, &self.predicted);
        lanes(&mut acc, self.wave.as_flattened());
        lanes(&mut acc, &[self.wave_samples]);
        let g = &self.governor;
        lanes(&mut acc, &[g.lag, g.speed, g.time]);
        lanes(&mut acc, g.entries.as_flattened());
        acc.iter().all(|a| *a == 0.0)
    }
}

/// What a sample's problems read of the internal states before it: copied out, so that the
/// sample can advance the states in place while it builds and solves them.
#[derive(Clone, Copy, Debug)]
struct Before {
    started: bool,
    applied: [f64; 3],
    wave: [[f64; WAVE_PARTS]; 2],
    wave_samples: f64,
}

impl Before {
    /// The part of `internal` the problems read, after checking every number is finite.
    fn of(internal: &MpcInternal) -> Result<Before, Error> {
        if !internal.is_finite() {
            let (component, value) = internal.first_non_finite().unwrap_or((0, f64::NAN));
            return Err(Error::NonFiniteInput {
                name: "the MPC's internal states",
                component,
                value,
            });
        }
        Ok(Before {
            started: internal.started,
            applied: internal.applied,
            wave: internal.wave,
            wave_samples: internal.wave_samples,
        })
    }
}

/// The disturbance's low-passes after a sample that measured `measured` (started at the first
/// value): over [`WAVE_FILTER`] and over [`WAVE_MEAN`], the mean the running average of the
/// samples until its time constant is shorter, so that it does not keep the first sample's
/// crest or trough for tens of seconds. Each time constant is at least the period.
fn advanced_wave(
    before: &Before,
    measured: &[f64; WAVE_PARTS],
    period: f64,
) -> ([[f64; WAVE_PARTS]; 2], f64) {
    if !before.started {
        return ([*measured, *measured], 1.0);
    }
    let mut wave = before.wave;
    let [filtered, mean] = &mut wave;
    let running = 1.0 / (before.wave_samples + 1.0);
    for ((f, mn), d) in filtered.iter_mut().zip(mean.iter_mut()).zip(measured.iter()) {
        *f += (d - *f) * (period / WAVE_FILTER.max(period));
        *mn += (d - *mn) * (period / WAVE_MEAN.max(period)).max(running);
    }
    (wave, before.wave_samples + 1.0)
}

/// The MPC has no continuous dynamics: its states change only at its samples.
impl OdeState for MpcInternal {
    #[inline]
    fn add_scaled(&self, _k: &Self, _h: f64) -> Self {
        *self
    }
}

/// One axis's condensed, scaled quadratic program `min 1/2 x'Px + q'x, lo <= A x <= hi`
/// (x = u~ / F), with the rows `A = [I; D F / (R h); S F / s_max]` kept by their structure: D
/// the first differences, S the lower triangular Toeplitz matrix of the sway's impulse
/// response (`S_kj = sway_k-1-j`, horizontal axes only). [`AxisProblem::constraint_matrix`]
/// spells A out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisProblem {
    /// P, scaled to a unit mean diagonal.
    pub p: [[f64; N]; N],
    /// q, scaled as P.
    pub q: [f64; N],
    /// F / (R h): the rate rows' scale.
    pub rate: f64,
    /// The sway's response to a unit x_0 at steps 1..N, scaled by 1 / s_max (zero on the hoist).
    pub sway: [f64; N],
    /// Whether the axis has sway rows.
    pub has_sway: bool,
    /// The rows' lower bounds (force rows, rate rows, sway rows).
    pub lo: [f64; MPC_ROWS],
    /// Their upper bounds.
    pub hi: [f64; MPC_ROWS],
    /// How many rows: 3N - 1 horizontal, 2N - 1 hoist.
    pub rows: usize,
    /// F: the scale of x, N.
    pub force_scale: f64,
    /// u_r, N: the force of x = 0.
    pub feedforward: f64,
    /// The first input's box in newtons (force limit and rate window).
    pub first: (f64, f64),
    /// The mean of the unscaled P's diagonal (the cost's scale; finite and > 0 for weights that
    /// floating point can hold).
    pub mean: f64,
}

impl AxisProblem {
    const EMPTY: AxisProblem = AxisProblem {
        mean: 1.0,
        p: [[0.0; N]; N],
        q: [0.0; N],
        rate: 0.0,
        sway: [0.0; N],
        has_sway: false,
        lo: [0.0; MPC_ROWS],
        hi: [0.0; MPC_ROWS],
        rows: 0,
        force_scale: 1.0,
        feedforward: 0.0,
        first: (0.0, 0.0),
    };

    /// A, row by row (the first `rows` rows).
    pub fn constraint_matrix(&self) -> [[f64; N]; MPC_ROWS] {
        let mut a = [[0.0; N]; MPC_ROWS];
        for (j, row) in a.iter_mut().enumerate().take(N) {
            set_row(row, j, 1.0);
        }
        for (i, row) in a.iter_mut().skip(N).take(N - 1).enumerate() {
            set_row(row, i, -self.rate);
            set_row(row, i + 1, self.rate);
        }
        if self.has_sway {
            for (k, row) in a.iter_mut().skip(2 * N - 1).take(N).enumerate() {
                for (j, v) in row.iter_mut().enumerate().take(k + 1) {
                    *v = self.sway.get(k - j).copied().unwrap_or(0.0);
                }
            }
        }
        a
    }

    /// `A x`, by the rows' structure.
    #[inline]
    fn times(&self, x: &[f64; N], out: &mut [f64; MPC_ROWS]) {
        let mut rows = out.iter_mut();
        for (xi, o) in x.iter().zip(rows.by_ref()) {
            *o = *xi;
        }
        for (pair, o) in x.windows(2).zip(rows.by_ref()) {
            if let [a, b] = pair {
                *o = self.rate * (b - a);
            }
        }
        if self.has_sway {
            // Row k is sum_(j <= k) sway_(k-j) x_j, summed over j in order; accumulated column
            // by column so that the rows are independent lanes (the same sums, vectorizable).
            let mut sway = [0.0; N];
            for (j, xj) in x.iter().enumerate() {
                for (o, s) in sway.iter_mut().skip(j).zip(self.sway.iter()) {
                    *o += s * xj;
                }
            }
            for (o, v) in rows.zip(sway.iter()) {
                *o = *v;
            }
        }
    }

    /// `A' w`, by the rows' structure.
    #[inline]
    fn transposed(&self, w: &[f64; MPC_ROWS], out: &mut [f64; N]) {
        let (force, rest) = w.split_at(N);
        let (rate, sway) = rest.split_at(N - 1);
        let before = core::iter::once(&0.0).chain(rate.iter());
        let after = rate.iter().chain(core::iter::once(&0.0));
        for (((o, f), a), b) in out.iter_mut().zip(force.iter()).zip(before).zip(after) {
            *o = f + self.rate * (a - b);
        }
        if self.has_sway {
            // Entry j adds sum_m sway_m w_(j+m), over m in order, as independent lanes.
            let mut acc = [0.0; N];
            for (m, s) in self.sway.iter().enumerate() {
                for (o, w) in acc.iter_mut().zip(sway.iter().skip(m)) {
                    *o += s * w;
                }
            }
            for (o, a) in out.iter_mut().zip(acc.iter()) {
                *o += a;
            }
        }
    }
}

fn set_row(row: &mut [f64; N], j: usize, v: f64) {
    if let Some(x) = row.get_mut(j) {
        *x = v;
    }
}

/// What ADMM reached on one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisSolution {
    /// The iterations taken.
    pub iterations: usize,
    /// The larger of the final primal and dual residuals (scaled units).
    pub residual: f64,
    /// The force applied: the first input clamped to its box, N.
    pub force: f64,
}

/// MPC: tracks the planned reference under the drives' force and rate limits and a sway limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelPredictive {
    settings: MpcSettings,
    model: CraneParams,
}

impl ModelPredictive {
    /// An MPC with `settings` on the linearization of `model`.
    pub fn new(settings: MpcSettings, model: CraneParams) -> Result<Self, Error> {
        settings.validate(&model)?;
        Ok(ModelPredictive { settings, model })
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// The three axes' problems at a measurement, with the internal states before the sample
    /// and the control period `period` (for the rate window), and `eom` the law's model at the
    /// measurement if the caller built it.
    pub fn problems(
        &self,
        m: &Measurement,
        internal: &MpcInternal,
        period: f64,
        eom: Option<&EquationsOfMotion>,
    ) -> Result<[AxisProblem; 3], Error> {
        let mut slot = None;
        let eom = given_or_built(eom, &mut slot, &self.model, m)?;
        let mut out = [AxisProblem::EMPTY; 3];
        let observed = self.observed(m, internal, period);
        let before = Before::of(internal)?;
        let mut governor = internal.governor;
        let tracked = Measurement {
            reference: self.governed(m, &mut governor)?,
            ..*m
        };
        self.for_each_problem(&tracked, &before, &observed, period, eom, |axis, problem| {
            if let Some(slot) = out.get_mut(axis) {
                *slot = *problem;
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// Builds the problems of x, y and l in turn and hands each to `visit` (one at a time: the
    /// sample solves each as it is built, without keeping three); `m`'s reference is the one
    /// tracked, the governor's.
    fn for_each_problem(
        &self,
        m: &Measurement,
        internal: &Before,
        observed: &[f64; 3],
        period: f64,
        eom: &EquationsOfMotion,
        mut visit: impl FnMut(usize, &AxisProblem) -> Result<(), Error>,
    ) -> Result<[f64; WAVE_PARTS], Error> {
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::InvalidParameter {
                name: "control period",
                value: period,
                allowed: "the MPC runs sampled: its period must be finite and > 0 s",
            });
        }
        m.reference.validate()?;
        let p = &self.model;
        let (mt, mp, g) = (p.trolley_mass(), p.payload_mass(), p.gravity());
        let [_, _, l, delta, theta] = m.state.q_array();
        let [_, _, _, ddelta, dtheta] = m.state.qd_array();
        let r = &m.reference;
        let u_r = [
            (mt + mp) * r.acceleration.x,
            (mt + mp) * r.acceleration.y,
            mp * (r.acceleration.z - g),
        ];
        // The force the disturbance is measured at: the last applied (the feedforward before
        // the first sample).
        let u = if internal.started { internal.applied } else { u_r };
        let qdd: [f64; 5] = eom.accelerations(&Vector3::from(u), &Vector3::zeros())?.into();
        let [x_acc, y_acc, l_acc, delta_acc, theta_acc] = qdd;
        let [_, _, u_hoist] = u;
        let [_, _, u_r_hoist] = u_r;
        let w2 = g * (mt + mp) / (mt * l);
        let linear_v = |u: f64, s: f64| (u - mp * g * s) / mt;
        let linear_w = |u: f64, s: f64| u / (mt * l) - w2 * s;
        let s = &self.settings;
        // The horizon's step, shortened on short ropes to keep W h <= MAX_PHASE_STEP: a step
        // longer than about a fifth of the pendulum's period cannot damp it (a limit cycle of
        // 0.25 rad at a 1 m rope with h = 0.375 s; 1.2 rad and less was stable on every rope).
        let h = (s.horizon / N as f64).min(MAX_PHASE_STEP / libm::sqrt(w2));
        let step = horizontal_step(mt, mp, g, l, h);
        let e = m.state.q.fixed_rows::<3>(0) - r.position;
        let e_dot = m.state.qd.fixed_rows::<3>(0) - r.velocity;
        let sway_ref = [r.acceleration.x / g, r.acceleration.y / g];
        let sways = [(delta, ddelta, delta_acc), (-theta, -dtheta, -theta_acc)];
        // The measured disturbance without the observer's estimate (held: it is the integral
        // action, not the sea), per component: x's velocity and sway rows, y's, the hoist's.
        let mut measured = [0.0; WAVE_PARTS];
        for (axis, (sway, _, sway_acc)) in sways.iter().enumerate() {
            let ua = u.get(axis).copied().unwrap_or(f64::NAN);
            let a = [x_acc, y_acc].get(axis).copied().unwrap_or(f64::NAN);
            if let Some(slot) = measured.get_mut(2 * axis..2 * axis + 2) {
                slot.copy_from_slice(&[a - linear_v(ua, *sway), sway_acc - linear_w(ua, *sway)]);
            }
        }
        if let Some(slot) = measured.get_mut(4) {
            *slot = l_acc - (u_hoist + mp * g) / mp;
        }
        let factors = self.wave_factors(h);
        let wave = match (&factors, internal.started) {
            (Some(_), true) => Some(self.wave_parts(&measured, &internal.wave, period)),
            _ => None,
        };
        let part = |j: usize| {
            let at = |a: &[f64; WAVE_PARTS]| a.get(j).copied().unwrap_or(f64::NAN);
            wave.as_ref().map(|(dev, rate)| (at(dev), at(rate)))
        };
        let at = |j: usize| measured.get(j).copied().unwrap_or(f64::NAN);
        for axis in 0..2 {
            let (sway, sway_rate, _) = sways.get(axis).copied().unwrap_or_default();
            let d = [
                at(2 * axis) + observed.get(axis).copied().unwrap_or(f64::NAN),
                at(2 * axis + 1),
            ];
            let sr = sway_ref.get(axis).copied().unwrap_or(f64::NAN);
            let xi = [
                e.get(axis).copied().unwrap_or(f64::NAN),
                e_dot.get(axis).copied().unwrap_or(f64::NAN),
                sway - sr,
                sway_rate,
            ];
            let axis_settings = self.axis(axis, period, h, internal, u_r.get(axis).copied().unwrap_or(0.0));
            let parts = match (part(2 * axis), part(2 * axis + 1), &factors) {
                (Some((dv, rv)), Some((dw, rw)), Some(f)) => Some(([dv, dw], [rv, rw], f)),
                _ => None,
            };
            let wave = parts.as_ref().map(|(dev, rate, f)| (&dev[..], &rate[..], *f));
            visit(
                axis,
                &condense::<4>(&step, &xi, &d, wave, &axis_settings, Some((s.sway_limit, sr))),
            )?;
        }
        let hoist_step = hoist_step(mp, h);
        let [_, _, observed_hoist] = *observed;
        let d = [at(4) + observed_hoist];
        let xi = [e.z, e_dot.z];
        let settings = self.axis(2, period, h, internal, u_r_hoist);
        let parts = match (part(4), &factors) {
            (Some((dev, rate)), Some(f)) => Some(([dev], [rate], f)),
            _ => None,
        };
        let wave = parts.as_ref().map(|(dev, rate, f)| (&dev[..], &rate[..], *f));
        visit(2, &condense::<2>(&hoist_step, &xi, &d, wave, &settings, None))?;
        Ok(measured)
    }

    /// The prediction's factors over the horizon's steps of `h`, `[a_k - 1, b_k]` with
    /// `a_k = cos(w t_k)`, `b_k = sin(w t_k) / w`, `w = 2 pi / wave_period` and `t_k` the
    /// middle of step k: a harmonic of the sea's frequency through the disturbance's present
    /// value and rate. None when the disturbance is held (`wave_period` 0).
    fn wave_factors(&self, h: f64) -> Option<[[f64; 2]; N]> {
        let period = self.settings.wave_period;
        if period <= 0.0 {
            return None;
        }
        let w = 2.0 * core::f64::consts::PI / period;
        // The angle at the middle of step k is w h (k + 1/2): start at w h / 2 and turn by w h
        // (two sines and cosines a sample, not eight).
        let (mut sin, mut cos) = crate::math::sin_cos(0.5 * w * h);
        let (turn_sin, turn_cos) = crate::math::sin_cos(w * h);
        let mut out = [[0.0; 2]; N];
        for f in out.iter_mut() {
            *f = [cos - 1.0, sin / w];
            (sin, cos) = (sin * turn_cos + cos * turn_sin, cos * turn_cos - sin * turn_sin);
        }
        Some(out)
    }

    /// Each component's wave part `dev` and rate from its low-passes (before this sample):
    /// `dev~ = d - d_m` and `r~ = (d - d_f) / tau_f` see the harmonic of `w` through the two
    /// filters, `1 - 1 / (1 + i w tau_m)` and `i w / (1 + i w tau_f)`, so the two are solved
    /// for the harmonic's value and rate: `[dev~, r~ / w] = M [dev, rate / w]` with
    /// `M = [[Re(1 - H_m), Im(1 - H_m)], [Re(G), Im(G)]]`, `G = i / (1 + i w tau_f)` (for a
    /// value x and quadrature y = rate / w, a filter F gives Re(F) x + Im(F) y). Without it the
    /// 15 s mean keeps 8 % of a 7.5 s wave and the 0.2 s filter's rate lags 10 degrees.
    fn wave_parts(
        &self,
        measured: &[f64; WAVE_PARTS],
        wave: &[[f64; WAVE_PARTS]; 2],
        period: f64,
    ) -> ([f64; WAVE_PARTS], [f64; WAVE_PARTS]) {
        let w = 2.0 * core::f64::consts::PI / self.settings.wave_period;
        let tau_f = WAVE_FILTER.max(period);
        let (wm, wf) = (w * WAVE_MEAN.max(period), w * tau_f);
        let (dm, df) = (1.0 + wm * wm, 1.0 + wf * wf);
        let (a11, a12, a21, a22) = (wm * wm / dm, wm / dm, wf / df, 1.0 / df);
        let det = a11 * a22 - a12 * a21;
        let [filtered, mean] = wave;
        let (mut dev, mut rate) = ([0.0; WAVE_PARTS], [0.0; WAVE_PARTS]);
        for (j, d) in measured.iter().enumerate() {
            let at = |a: &[f64; WAVE_PARTS]| a.get(j).copied().unwrap_or(f64::NAN);
            let seen_dev = d - at(mean);
            let seen_quadrature = (d - at(filtered)) / tau_f / w;
            if let (Some(x), Some(r)) = (dev.get_mut(j), rate.get_mut(j)) {
                *x = (a22 * seen_dev - a12 * seen_quadrature) / det;
                *r = w * (a11 * seen_quadrature - a21 * seen_dev) / det;
            }
        }
        (dev, rate)
    }

    /// The disturbance observer's estimate at this sample: the last estimate moved by
    /// `(v - v_predicted) / tau` on each actuated axis, `v_predicted` the last sample's
    /// prediction of this velocity from the full model and the last estimate (a first-order
    /// observer of a constant acceleration error, time constant [`OBSERVER_TIME_CONSTANT`];
    /// zero before the first sample). It is the law's integral action.
    fn observed(&self, m: &Measurement, internal: &MpcInternal, period: f64) -> [f64; 3] {
        if !internal.started {
            return [0.0; 3];
        }
        let qd = m.state.qd_array();
        let mut out = internal.disturbance;
        for ((o, v), p) in out.iter_mut().zip(qd.iter()).zip(internal.predicted.iter()) {
            *o += (v - p) / OBSERVER_TIME_CONSTANT.max(period);
        }
        out
    }

    /// The reference governor's sample ([`super::governor`]): the reference this sample
    /// tracks, with `governor` advanced (the planned reference checked first: it enters the
    /// governor's line).
    fn governed(&self, m: &Measurement, governor: &mut GovernorState) -> Result<ActuatedReference, Error> {
        m.reference.validate()?;
        if !m.time.is_finite() {
            return Err(Error::NonFiniteInput {
                name: "measurement time",
                component: 0,
                value: m.time,
            });
        }
        let p = &self.model;
        let s = &self.settings;
        let bounds = acceleration_bounds(
            s.reference_share,
            &s.force_limit,
            p.trolley_mass(),
            p.payload_mass(),
            p.gravity(),
        );
        Ok(governor.sample(m.time, &m.reference, &bounds))
    }

    /// The settings of axis `i` for [`condense`].
    fn axis(&self, i: usize, period: f64, h: f64, internal: &Before, feedforward: f64) -> AxisSettings {
        let s = &self.settings;
        let at = |v: &[f64; 3]| v.get(i).copied().unwrap_or(f64::NAN);
        let horizontal = i < 2;
        AxisSettings {
            q: if horizontal {
                [
                    at(&s.position_weight),
                    at(&s.velocity_weight),
                    s.sway_weight,
                    s.sway_rate_weight,
                ]
            } else {
                [at(&s.position_weight), at(&s.velocity_weight), 0.0, 0.0]
            },
            r: at(&s.force_weight),
            r_rate: at(&s.force_rate_weight),
            force_limit: at(&s.force_limit),
            rate_limit: at(&s.rate_limit),
            h,
            window: internal
                .started
                .then(|| (at(&internal.applied), at(&s.rate_limit) * period)),
            feedforward,
        }
    }
}

/// One axis's discrete model over a step h: `xi' = A xi + B u + E d` (n states, up to two
/// disturbance channels).
#[derive(Clone, Copy, Debug)]
struct AxisStep<const NX: usize> {
    a: [[f64; NX]; NX],
    b: [f64; NX],
    e: [[f64; NX]; 2],
}

/// The horizontal axis's exact zero-order hold over h at rope length l. With `c0 = cos Wh`,
/// `c1 = sin(Wh) / W`, `c2 = (1 - cos Wh) / W^2`, `c3 = (h - c1) / W^2`, `c4 = (h^2/2 - c2) / W^2`
/// and the constant accelerations `a_v` (of v, u / m_t + d_v) and `a_w` (of w, u / (m_t l) + d_w):
///
/// ```text
/// s(h) = c0 s + c1 w + c2 a_w             p(h) = p + h v + h^2/2 a_v - k (c2 s + c3 w + c4 a_w)
/// w(h) = -W^2 c1 s + c0 w + c1 a_w        v(h) = v + h a_v - k (c1 s + c2 w + c3 a_w)
/// ```
///
/// (k = m_p g / m_t; p and v integrate the sway's pull `-k s`). `1 - cos Wh` is formed as
/// `2 sin^2(Wh/2)`; c3 and c4 lose about `(Wh)^2` of their relative precision to cancellation
/// (1e-14 at a 30 m rope and h = 0.15 s).
fn horizontal_step(mt: f64, mp: f64, g: f64, l: f64, h: f64) -> AxisStep<4> {
    let w2 = g * (mt + mp) / (mt * l);
    let w = libm::sqrt(w2);
    let (sh, ch) = (libm::sin(0.5 * w * h), libm::cos(0.5 * w * h));
    let c0 = 1.0 - 2.0 * sh * sh;
    let c1 = 2.0 * sh * ch / w;
    let c2 = 2.0 * sh * sh / w2;
    let c3 = (h - c1) / w2;
    let c4 = (0.5 * h * h - c2) / w2;
    let k = mp * g / mt;
    // Columns: the response to a unit a_v, and to a unit a_w.
    let by_av = [0.5 * h * h, h, 0.0, 0.0];
    let by_aw = [-k * c4, -k * c3, c2, c1];
    #[rustfmt::skip]
    let a = [
        [1.0, h,   -k * c2,  -k * c3],
        [0.0, 1.0, -k * c1,  -k * c2],
        [0.0, 0.0, c0,       c1],
        [0.0, 0.0, -w2 * c1, c0],
    ];
    let mut b = [0.0; 4];
    for (bi, (v, w)) in b.iter_mut().zip(by_av.iter().zip(by_aw.iter())) {
        *bi = v / mt + w / (mt * l);
    }
    AxisStep {
        a,
        b,
        e: [by_av, by_aw],
    }
}

/// The hoist over h: a double integrator of `u / m_p + d`.
fn hoist_step(mp: f64, h: f64) -> AxisStep<2> {
    let by_a = [0.5 * h * h, h];
    AxisStep {
        a: [[1.0, h], [0.0, 1.0]],
        b: [by_a[0] / mp, by_a[1] / mp],
        e: [by_a, [0.0; 2]],
    }
}

/// What [`condense`] needs of an axis besides its model.
#[derive(Clone, Copy, Debug)]
struct AxisSettings {
    /// Q's diagonal (the first n entries).
    q: [f64; 4],
    r: f64,
    r_rate: f64,
    force_limit: f64,
    rate_limit: f64,
    h: f64,
    /// The last applied force and the rate window's half width R T (None at the first sample).
    window: Option<(f64, f64)>,
    feedforward: f64,
}

/// A disturbance's prediction for [`condense`]: its wave part and rate per component, and the
/// factors `[a_k - 1, b_k]` of each horizon step.
type WavePrediction<'a> = (&'a [f64], &'a [f64], &'a [[f64; 2]; N]);

/// The condensed problem of one axis: with `s_i = A^i B` and the free response
/// `f_k = A^k xi~_0 + sum_(i<k) A^i E d_(k-1-i)` (`d_k = d` held, or its prediction over step k:
/// `wave`), the state is `xi~_k = f_k + sum_(j<k) s_(k-1-j) u~_j`, so
/// `H_ij = sum_(k > max(i,j)) s_(k-1-i)' Q s_(k-1-j) + r [i=j] + r_d (D'D)_ij` and
/// `g_j = sum_(k > j) s_(k-1-j)' Q f_k`, the cost being `u~'H u~ + 2 g'u~` (+ a constant). In
/// x = u~ / F: `P = 2 F^2 H`, `q = 2 F g`, both divided by the mean of P's diagonal. `sway`: the
/// sway limit and reference, for the sway rows (horizontal axes).
///
/// The sum in H has Toeplitz structure: `H_ij = H_(i+1)(j+1) + c(N-1-i, N-1-j)` with
/// `c(a, b) = s_a' Q s_b`, so each diagonal is a running sum from the bottom right.
fn condense<const NX: usize>(
    step: &AxisStep<NX>,
    xi0: &[f64; NX],
    d: &[f64],
    wave: Option<WavePrediction>,
    s: &AxisSettings,
    sway: Option<(f64, f64)>,
) -> AxisProblem {
    let matvec = |m: &[[f64; NX]; NX], v: &[f64; NX]| {
        let mut out = [0.0; NX];
        for (o, row) in out.iter_mut().zip(m.iter()) {
            *o = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
        }
        out
    };
    // The affine term of one step, E d; predicted, E d_k = E d + (a_k - 1) E dev + b_k E rate.
    let e_times = |v: &[f64]| {
        let mut c = [0.0; NX];
        for (column, vj) in step.e.iter().zip(v.iter()) {
            for (ci, ej) in c.iter_mut().zip(column.iter()) {
                *ci += ej * vj;
            }
        }
        c
    };
    let c = e_times(d);
    let predicted = wave.map(|(dev, rate, factors)| (e_times(dev), e_times(rate), factors));
    // Impulse responses s_i and free responses f_k (k = 1..N, index k - 1).
    let mut impulse = [[0.0; NX]; N];
    let mut free = [[0.0; NX]; N];
    let (mut si, mut fk) = (step.b, *xi0);
    for (k, (imp, fr)) in impulse.iter_mut().zip(free.iter_mut()).enumerate() {
        *imp = si;
        si = matvec(&step.a, &si);
        fk = matvec(&step.a, &fk);
        for (f, ci) in fk.iter_mut().zip(c.iter()) {
            *f += ci;
        }
        if let Some((c_dev, c_rate, factors)) = &predicted {
            let [a, b] = factors.get(k).copied().unwrap_or([0.0; 2]);
            for ((f, cd), cr) in fk.iter_mut().zip(c_dev.iter()).zip(c_rate.iter()) {
                *f += a * cd + b * cr;
            }
        }
        *fr = fk;
    }
    let dot_q = |a: &[f64; NX], b: &[f64; NX]| -> f64 {
        a.iter()
            .zip(b.iter())
            .zip(s.q.iter())
            .map(|((x, y), q)| x * q * y)
            .sum()
    };
    let mut out = AxisProblem::EMPTY;
    let scale = s.force_limit;
    let (limit, reference) = sway.unwrap_or((1.0, 0.0));
    out.has_sway = sway.is_some();
    if out.has_sway {
        for (o, imp) in out.sway.iter_mut().zip(impulse.iter()) {
            *o = imp.get(2).copied().unwrap_or(0.0) * scale / limit;
        }
    }
    // H along its diagonals (d = i - j), from the bottom right; P = 2 F^2 H.
    let p_scale = 2.0 * scale * scale;
    for diagonal in 0..N {
        let mut sum = 0.0;
        for (a, (sa, sb)) in impulse.iter().zip(impulse.iter().skip(diagonal)).enumerate() {
            sum += dot_q(sa, sb);
            let i = N - 1 - a;
            if let Some(j) = i.checked_sub(diagonal) {
                set(&mut out.p, i, j, p_scale * sum);
                set(&mut out.p, j, i, p_scale * sum);
            }
        }
    }
    for i in 0..N {
        let ends = if i == 0 || i == N - 1 { 1.0 } else { 2.0 };
        let diagonal = get(&out.p, i, i) + p_scale * (s.r + s.r_rate * ends);
        set(&mut out.p, i, i, diagonal);
        if i > 0 {
            let off = get(&out.p, i, i - 1) - p_scale * s.r_rate;
            set(&mut out.p, i, i - 1, off);
            set(&mut out.p, i - 1, i, off);
        }
    }
    // g_j = sum_(m >= 0) s_m' Q f_(j+1+m) (index j + m).
    for (j, qj) in out.q.iter_mut().enumerate() {
        let g: f64 = impulse
            .iter()
            .zip(free.iter().skip(j))
            .map(|(sm, f)| dot_q(sm, f))
            .sum();
        *qj = 2.0 * scale * g;
    }
    let mean = (0..N).map(|i| get(&out.p, i, i)).sum::<f64>() / N as f64;
    out.mean = mean;
    for v in out.p.iter_mut().flatten() {
        *v /= mean;
    }
    for v in out.q.iter_mut() {
        *v /= mean;
    }
    // Bounds: force rows, rate rows, sway rows.
    let (f, ff) = (s.force_limit, s.feedforward);
    let mut first = (-f, f);
    if let Some((applied, half)) = s.window {
        first = (first.0.max(applied - half), first.1.min(applied + half));
    }
    out.first = first;
    out.force_scale = scale;
    out.feedforward = ff;
    out.rate = scale / (s.rate_limit * s.h);
    let mut rows = out.lo.iter_mut().zip(out.hi.iter_mut());
    for (i, (lo, hi)) in rows.by_ref().take(N).enumerate() {
        let (l, h) = if i == 0 { first } else { (-f, f) };
        (*lo, *hi) = ((l - ff) / scale, (h - ff) / scale);
    }
    for (lo, hi) in rows.by_ref().take(N - 1) {
        (*lo, *hi) = (-1.0, 1.0);
    }
    out.rows = 2 * N - 1;
    if out.has_sway {
        for (f, (lo, hi)) in free.iter().zip(rows.take(N)) {
            let offset = f.get(2).copied().unwrap_or(f64::NAN);
            (*lo, *hi) = (
                (-limit - reference - offset) / limit,
                (limit - reference - offset) / limit,
            );
        }
        out.rows = MPC_ROWS;
    }
    out
}

fn get(m: &[[f64; N]; N], i: usize, j: usize) -> f64 {
    m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(f64::NAN)
}

fn set(m: &mut [[f64; N]; N], i: usize, j: usize, v: f64) {
    if let Some(x) = m.get_mut(i).and_then(|r| r.get_mut(j)) {
        *x = v;
    }
}

/// The lower Cholesky factor of an N x N symmetric positive definite matrix.
fn cholesky(m: &[[f64; N]; N]) -> Result<[[f64; N]; N], Error> {
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = get(m, i, j);
            for k in 0..j {
                sum -= get(&l, i, k) * get(&l, j, k);
            }
            if i == j {
                if sum.is_nan() || sum <= 0.0 {
                    return Err(Error::NotPositiveDefinite {
                        name: "the MPC's condensed system",
                    });
                }
                set(&mut l, i, i, libm::sqrt(sum));
            } else {
                let diagonal = get(&l, j, j);
                set(&mut l, i, j, sum / diagonal);
            }
        }
    }
    Ok(l)
}

/// The inverse of an N x N symmetric positive definite matrix, `K^-1 = X' X` with
/// `X = L^-1` from its Cholesky factor L (forward substitution on whole rows, then the rows'
/// outer products: row operations, so each is N independent lanes), so that each ADMM
/// iteration's solve is one dense product.
fn inverse_spd(m: &[[f64; N]; N]) -> Result<[[f64; N]; N], Error> {
    let l = cholesky(m)?;
    // Row i of X: (e_i - sum_(k<i) L_ik X_k) / L_ii.
    let mut x = [[0.0; N]; N];
    for (i, l_row) in l.iter().enumerate() {
        let mut row = [0.0; N];
        set_row(&mut row, i, 1.0);
        for (lik, xk) in l_row.iter().zip(x.iter()).take(i) {
            for (r, v) in row.iter_mut().zip(xk.iter()) {
                *r -= lik * v;
            }
        }
        let inverse_diagonal = 1.0 / l_row.get(i).copied().unwrap_or(f64::NAN);
        for r in row.iter_mut() {
            *r *= inverse_diagonal;
        }
        if let Some(xi) = x.get_mut(i) {
            *xi = row;
        }
    }
    let mut inverse = [[0.0; N]; N];
    for xk in x.iter() {
        for (out_row, xki) in inverse.iter_mut().zip(xk.iter()) {
            for (o, xkj) in out_row.iter_mut().zip(xk.iter()) {
                *o += xki * xkj;
            }
        }
    }
    Ok(inverse)
}

/// `M v` for a symmetric M: entry i is `sum_j M_ij v_j` in order of j, accumulated column by
/// column (column j is row j) so that the entries are independent lanes.
#[inline]
fn symmetric_times(m: &[[f64; N]; N], v: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for (column, vj) in m.iter().zip(v.iter()) {
        for (o, mij) in out.iter_mut().zip(column.iter()) {
            *o += mij * vj;
        }
    }
    out
}

/// The larger of two residuals, NaN if either is (f64::max drops a NaN).
#[inline]
fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// How often ADMM computes its residuals (each check costs about as much as an iteration's
/// products; OSQP checks every 25).
const CHECK_EVERY: usize = 8;

/// ADMM on one axis's problem from the warm start `it` (updated in place), for at most
/// `budget` iterations or until both residuals are at most `tolerance` (checked every
/// 8 iterations and at the last).
pub fn solve_axis(
    p: &AxisProblem,
    it: &mut AxisIterates,
    budget: usize,
    tolerance: f64,
) -> Result<AxisSolution, Error> {
    // K = P + sigma I + rho A'A, with A'A = I + rate^2 D'D + S'S (S'S Toeplitz as H is).
    let mut k = p.p;
    let r2 = p.rate * p.rate;
    for i in 0..N {
        let ends = if i == 0 || i == N - 1 { 1.0 } else { 2.0 };
        let diagonal = get(&k, i, i) + SIGMA + RHO * (1.0 + r2 * ends);
        set(&mut k, i, i, diagonal);
        if i > 0 {
            let off = get(&k, i, i - 1) - RHO * r2;
            set(&mut k, i, i - 1, off);
            set(&mut k, i - 1, i, off);
        }
    }
    if p.has_sway {
        for diagonal in 0..N {
            let mut sum = 0.0;
            for (a, (sa, sb)) in p.sway.iter().zip(p.sway.iter().skip(diagonal)).enumerate() {
                sum += sa * sb;
                let i = N - 1 - a;
                if let Some(j) = i.checked_sub(diagonal) {
                    let v = get(&k, i, j) + RHO * sum;
                    set(&mut k, i, j, v);
                    if i != j {
                        set(&mut k, j, i, v);
                    }
                }
            }
        }
    }
    if !(p.mean.is_finite() && p.mean > 0.0) {
        return Err(Error::InvalidParameter {
            name: "the MPC's weights",
            value: p.mean,
            allowed: "their condensed cost must be finite and > 0: weights too large or too small for floating point",
        });
    }
    let inverse = inverse_spd(&k)?;
    let rows = p.rows;
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    let (mut ax, mut w, mut rhs) = ([0.0; MPC_ROWS], [0.0; MPC_ROWS], [0.0; N]);
    while iterations < budget {
        iterations += 1;
        // x~ = K^-1 (sigma x - q + A'(rho z - y)).
        for ((wi, zi), yi) in w.iter_mut().zip(it.z.iter()).zip(it.y.iter()).take(rows) {
            *wi = RHO * zi - yi;
        }
        p.transposed(&w, &mut rhs);
        for ((r, xi), qi) in rhs.iter_mut().zip(it.x.iter()).zip(p.q.iter()) {
            *r += SIGMA * xi - qi;
        }
        let x_tilde = symmetric_times(&inverse, &rhs);
        p.times(&x_tilde, &mut ax);
        for (xi, xt) in it.x.iter_mut().zip(x_tilde.iter()) {
            *xi = RELAXATION * xt + (1.0 - RELAXATION) * *xi;
        }
        let bounds = p.lo.iter().zip(p.hi.iter());
        let slack = it.z.iter_mut().zip(it.y.iter_mut());
        for ((axi, (zi, yi)), (lo, hi)) in ax.iter().zip(slack).zip(bounds).take(rows) {
            let relaxed = RELAXATION * axi + (1.0 - RELAXATION) * *zi;
            let next = (relaxed + *yi * INVERSE_RHO).max(*lo).min(*hi);
            *yi += RHO * (relaxed - next);
            *zi = next;
        }
        if iterations % CHECK_EVERY != 0 && iterations < budget {
            continue;
        }
        // Residuals: primal |A x - z|, dual |P x + q + A'y|.
        p.times(&it.x, &mut ax);
        let mut primal = 0.0f64;
        for (a, z) in ax.iter().zip(it.z.iter()).take(rows) {
            primal = worse(primal, (a - z).abs());
        }
        p.transposed(&it.y, &mut rhs);
        let px = symmetric_times(&p.p, &it.x);
        let mut dual = 0.0f64;
        for ((r, px), qi) in rhs.iter().zip(px.iter()).zip(p.q.iter()) {
            dual = worse(dual, (px + qi + r).abs());
        }
        residual = worse(primal, dual);
        if !residual.is_finite() {
            return Err(Error::NonFiniteResult {
                name: "the MPC's iterates",
            });
        }
        if residual <= tolerance {
            break;
        }
    }
    let first = it.x.first().copied().unwrap_or(f64::NAN);
    let force = (p.feedforward + p.force_scale * first)
        .max(p.first.0)
        .min(p.first.1);
    Ok(AxisSolution {
        iterations,
        residual,
        force,
    })
}

impl Controller for ModelPredictive {
    type Internal = MpcInternal;

    fn initial_internal(&self) -> MpcInternal {
        MpcInternal {
            applied: [0.0; 3],
            started: false,
            axes: [AxisIterates::ZERO; 3],
            disturbance: [0.0; 3],
            predicted: [0.0; 3],
            wave: [[0.0; WAVE_PARTS]; 2],
            wave_samples: 0.0,
            governor: GovernorState::START,
        }
    }

    /// Refused: the MPC's problem needs its sample period (it runs only sampled).
    fn output(&self, _m: &Measurement, _internal: &MpcInternal) -> Result<ControlOutput, Error> {
        Err(SAMPLED_ONLY)
    }

    fn internal_rate(&self, _m: &Measurement, _internal: &MpcInternal) -> Result<MpcInternal, Error> {
        Err(SAMPLED_ONLY)
    }

    fn model(&self) -> Option<&CraneParams> {
        Some(&self.model)
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        let h = self.settings.horizon / N as f64;
        if !(period > 0.0 && period <= h) {
            return Err(Error::InvalidParameter {
                name: "control period",
                value: period,
                allowed: "the MPC's period must be > 0 and at most its horizon step (horizon / 8)",
            });
        }
        Ok(())
    }

    fn sample(
        &self,
        m: &Measurement,
        internal: &mut MpcInternal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        let mut next = *internal;
        let out = self.sample_unguarded(m, &mut next, period, model)?;
        *internal = next;
        Ok(out)
    }

    /// The sample in place: the problems read a copy of the few states they need while the
    /// warm starts, the governor and the observer advance.
    fn sample_unguarded(
        &self,
        m: &Measurement,
        next: &mut MpcInternal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        let budget = self.settings.iterations as usize;
        let mut slot = None;
        let eom = given_or_built(model, &mut slot, &self.model, m)?;
        let before = Before::of(next)?;
        let observed = self.observed(m, next, period);
        let tracked = Measurement {
            reference: self.governed(m, &mut next.governor)?,
            ..*m
        };
        let mut out = ControlOutput::default();
        let measured = self.for_each_problem(&tracked, &before, &observed, period, eom, |axis, p| {
            let Some(it) = next.axes.get_mut(axis) else {
                return Ok(());
            };
            let solution = solve_axis(p, it, budget, self.settings.tolerance)?;
            let slots = (next.applied.get_mut(axis), out.force.get_mut(axis));
            if let (Some(applied), Some(force)) = slots {
                (*applied, *force) = (solution.force, solution.force);
            }
            if let (Some(sliding), Some(gain)) = (out.sliding.get_mut(axis), out.gain.get_mut(axis)) {
                (*sliding, *gain) = (solution.residual, solution.iterations as f64);
            }
            Ok(())
        })?;
        // The velocities the next sample should see, by the full model under the force just
        // applied and the estimated disturbance (a zero-order hold over the period).
        let qdd: [f64; 5] = eom.accelerations(&out.force, &Vector3::zeros())?.into();
        let qd = m.state.qd_array();
        for (i, p) in next.predicted.iter_mut().enumerate() {
            let at = |a: &[f64]| a.get(i).copied().unwrap_or(f64::NAN);
            *p = at(&qd) + period * (at(&qdd) + at(&observed));
        }
        next.disturbance = observed;
        (next.wave, next.wave_samples) = advanced_wave(&before, &measured, period);
        next.started = true;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
    use super::*;
    use crate::state::{ActuatedReference, State};

    /// The closed-form zero-order hold against the matrix exponential of the augmented
    /// continuous system `[[A, B], [0, 0]]` (Taylor series, scaled and squared), at a short and a
    /// long rope: agrees to 1e-13 (it reaches 1e-15; the long rope's c3, c4 cancel).
    #[test]
    fn the_closed_form_hold_is_the_matrix_exponential() {
        let model = CraneParams::default();
        let (mt, mp, g) = (model.trolley_mass(), model.payload_mass(), model.gravity());
        for l in [2.0, 10.0, 30.0] {
            let h = 0.15;
            let step = horizontal_step(mt, mp, g, l, h);
            let w2 = g * (mt + mp) / (mt * l);
            // States p, v, s, w; inputs u, d_v, d_w.
            let mut c = nalgebra::SMatrix::<f64, 7, 7>::zeros();
            c[(0, 1)] = 1.0;
            c[(1, 2)] = -mp * g / mt;
            c[(1, 4)] = 1.0 / mt;
            c[(1, 5)] = 1.0;
            c[(2, 3)] = 1.0;
            c[(3, 2)] = -w2;
            c[(3, 4)] = 1.0 / (mt * l);
            c[(3, 6)] = 1.0;
            let scaled = c * (h / 1024.0);
            let mut term = nalgebra::SMatrix::<f64, 7, 7>::identity();
            let mut e = term;
            for n in 1..20 {
                term = term * scaled / n as f64;
                e += term;
            }
            for _ in 0..10 {
                e = e * e;
            }
            for i in 0..4 {
                for j in 0..4 {
                    let scale = e[(i, j)].abs().max(1.0);
                    assert!(
                        (step.a[i][j] - e[(i, j)]).abs() <= 1e-13 * scale,
                        "l {l} A {i}{j}"
                    );
                }
                let expect = [e[(i, 4)], e[(i, 5)], e[(i, 6)]];
                let got = [step.b[i], step.e[0][i], step.e[1][i]];
                for (g, x) in got.iter().zip(expect) {
                    assert!(
                        (g - x).abs() <= 1e-13 * x.abs().max(1e-9),
                        "l {l} input {i}: {g} {x}"
                    );
                }
            }
        }
    }

    fn at_rest(l: f64) -> Measurement {
        Measurement {
            time: 0.0,
            state: State::at_rest([0.0, 0.0, l, 0.0, 0.0]),
            reference: ActuatedReference {
                position: Vector3::new(0.5, -0.3, l + 0.2),
                velocity: Vector3::zeros(),
                acceleration: Vector3::zeros(),
            },
            ship: None,
        }
    }

    /// With a long budget the solver converges, and its applied force lies in the box.
    #[test]
    fn a_long_budget_converges_inside_the_limits() {
        let mut settings = MpcSettings::STANDARD;
        settings.iterations = 1000.0;
        settings.tolerance = 1e-9;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let mut internal = law.initial_internal();
        let out = law.sample(&at_rest(10.0), &mut internal, 1e-3, None).unwrap();
        for i in 0..3 {
            assert!(out.sliding[i] <= 1e-9, "axis {i}: {out:?}");
            assert!(out.gain[i] < 1000.0);
            assert!(out.force[i].abs() <= settings.force_limit[i]);
        }
        // A reference 0.5 m ahead pulls the gantry towards +x, the trolley's -0.3 m towards -y,
        // and one 0.2 m lower lets the hoist pay out (less than the weight m_p g).
        assert!(out.force.x > 0.0 && out.force.y < 0.0, "{out:?}");
        let weight = CraneParams::default().payload_mass() * CraneParams::default().gravity();
        assert!(out.force.z > -weight, "{out:?}");
    }

    /// The warm start: a second sample at the same measurement starts at the solution and
    /// takes fewer iterations than the first.
    #[test]
    fn the_warm_start_takes_fewer_iterations() {
        let mut settings = MpcSettings::STANDARD;
        settings.iterations = 1000.0;
        settings.tolerance = 1e-9;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let mut internal = law.initial_internal();
        let m = at_rest(10.0);
        let cold = law.sample(&m, &mut internal, 1e-3, None).unwrap();
        let warm = law.sample(&m, &mut internal, 1e-3, None).unwrap();
        for i in 0..3 {
            assert!(
                warm.gain[i] < cold.gain[i],
                "axis {i}: {} then {}",
                cold.gain[i],
                warm.gain[i]
            );
        }
    }

    /// The internal states after a sample come back from their numbers unchanged, every part
    /// in its place (the governor's state last).
    #[test]
    fn the_internal_states_round_trip_through_numbers() {
        let mut settings = MpcSettings::STANDARD;
        settings.wave_period = 7.5;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let mut internal = law.initial_internal();
        // Samples whose sway changes, so that every part (the two low-passes apart) differs.
        for k in 0..700 {
            let mut m = at_rest(10.0);
            m.time = k as f64 * 1e-3;
            m.state = State::at_rest([0.0, 0.0, 10.0, 0.02 * (3.0 * m.time).sin(), 0.0]);
            law.sample(&m, &mut internal, 1e-3, None).unwrap();
        }
        let [filtered, mean] = internal.wave;
        assert!(filtered != mean && internal.wave_samples == 700.0);
        let values = internal.values();
        let back = MpcInternal::from_values(&values).unwrap();
        assert_eq!(back, internal);
        assert_eq!(back.values(), values);
    }

    /// Through the law table, a refused sample leaves the MPC's states as they were (the MPC
    /// samples its states in place under the rollback's copy).
    #[test]
    fn a_refused_sample_changes_nothing() {
        let mpc = ModelPredictive::new(MpcSettings::STANDARD, CraneParams::default()).unwrap();
        let law = crate::control::Law::Mpc(mpc);
        let mut internal = law.initial_internal();
        let m = at_rest(10.0);
        law.sample_if(&m, &mut internal, 1e-3, |_| Ok(())).unwrap();
        let before = internal;
        let mut later = m;
        later.time = 1e-3;
        let refused = law.sample_if(&later, &mut internal, 1e-3, |_| {
            Err(Error::NonFiniteResult { name: "a refusal" })
        });
        assert!(refused.is_err());
        assert_eq!(internal, before);
        later.state = State::at_rest([0.0, 0.0, -1.0, 0.0, 0.0]); // a rope the model refuses
        assert!(law.sample_if(&later, &mut internal, 1e-3, |_| Ok(())).is_err());
        assert_eq!(internal, before);
    }

    /// The summed finiteness check finds one NaN or infinity in any part, the governor's line
    /// included, and passes a state of large finite numbers.
    #[test]
    fn one_number_not_finite_anywhere_is_found() {
        let law = ModelPredictive::new(MpcSettings::STANDARD, CraneParams::default()).unwrap();
        let mut internal = law.initial_internal();
        law.sample(&at_rest(10.0), &mut internal, 1e-3, None).unwrap();
        let start = MpcInternal::LEN - GovernorState::LEN;
        let wave = 4 + 3 * (N + 2 * MPC_ROWS) + 6;
        let places = [
            0,
            5,
            wave - 1,
            wave,
            wave + 9,
            wave + 10,
            start,
            start + 1,
            start + 2,
            MpcInternal::LEN - 1,
        ];
        let mut large = internal;
        for k in places {
            set_number(&mut large, k, 1e300);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut changed = internal;
                set_number(&mut changed, k, bad);
                assert!(!changed.is_finite(), "number {k} = {bad}");
                assert_eq!(changed.first_non_finite().map(|(i, _)| i), Some(k));
            }
        }
        assert!(internal.is_finite());
        assert!(large.is_finite());
    }

    /// Sets the `k`-th number of [`MpcInternal::values`] in the state itself.
    fn set_number(state: &mut MpcInternal, k: usize, value: f64) {
        let axes = 3 * (N + 2 * MPC_ROWS);
        let start = MpcInternal::LEN - GovernorState::LEN;
        if k < 3 {
            state.applied[k] = value;
        } else if k >= 4 + axes && k < 4 + axes + 3 {
            state.disturbance[k - 4 - axes] = value;
        } else if k >= 4 + axes + 3 && k < 4 + axes + 6 {
            state.predicted[k - 4 - axes - 3] = value;
        } else if k >= 4 + axes + 6 && k < 4 + axes + 6 + 2 * WAVE_PARTS {
            let j = k - 4 - axes - 6;
            state.wave[j / WAVE_PARTS][j % WAVE_PARTS] = value;
        } else if k == 4 + axes + 6 + 2 * WAVE_PARTS {
            state.wave_samples = value;
        } else if k >= 4 && k < 4 + axes {
            let j = k - 4;
            let (axis, r) = (j / (N + 2 * MPC_ROWS), j % (N + 2 * MPC_ROWS));
            let it = &mut state.axes[axis];
            if r < N {
                it.x[r] = value;
            } else if r < N + MPC_ROWS {
                it.z[r - N] = value;
            } else {
                it.y[r - N - MPC_ROWS] = value;
            }
        } else if k == start {
            state.governor.lag = value;
        } else if k == start + 1 {
            state.governor.speed = value;
        } else if k == start + 2 {
            state.governor.time = value;
        } else if k > start + 4 {
            let e = k - start - 5;
            state.governor.entries[e / 10][e % 10] = value;
        } else {
            panic!("number {k} is not set here");
        }
    }

    /// The prediction's factors are the harmonic's at the middle of each step: the turned
    /// sines and cosines against direct ones to 1e-14 (measured 2e-16), and a disturbance
    /// `A sin(w t)` given by its value and rate is predicted exactly, `A sin(w (t + t_k))`.
    #[test]
    fn the_wave_prediction_is_the_harmonic_through_the_value_and_rate() {
        let mut settings = MpcSettings::STANDARD;
        settings.wave_period = 7.5;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let h = 0.375;
        let factors = law.wave_factors(h).unwrap();
        let w = 2.0 * core::f64::consts::PI / 7.5;
        let (amplitude, t) = (0.3, 1.7);
        let (value, rate) = (amplitude * (w * t).sin(), amplitude * w * (w * t).cos());
        for (k, [a, b]) in factors.iter().enumerate() {
            let tk = (k as f64 + 0.5) * h;
            assert!((a + 1.0 - (w * tk).cos()).abs() < 1e-14, "{k}");
            assert!((b - (w * tk).sin() / w).abs() < 1e-14, "{k}");
            let predicted = value + a * value + b * rate;
            assert!(
                (predicted - amplitude * (w * (t + tk)).sin()).abs() < 1e-14,
                "{k}"
            );
        }
        let held = ModelPredictive::new(MpcSettings::STANDARD, CraneParams::default()).unwrap();
        assert!(held.wave_factors(h).is_none());
    }

    /// The low-passes and their inversion at the sea's frequency recover a harmonic's wave part
    /// and rate from the measured values alone, `d = 0.4 + 0.3 sin(w t + 0.7)`, to a share of
    /// its amplitude. Measured at 1 ms: 4.1 % at 20 s (the running-average start), 0.28 % at
    /// 60 s (what the continuous-time inversion misses of the discrete filters); at 0.3 s, past
    /// the rate filter's 0.2 s (a backward difference, its half-sample lag not inverted): 13.6 %
    /// and 3.8 %. Without the inversion it was 21 % at the peak in steady state (a review).
    #[test]
    fn the_wave_parts_recover_a_harmonic() {
        let mut settings = MpcSettings::STANDARD;
        settings.wave_period = 7.5;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let w = 2.0 * core::f64::consts::PI / 7.5;
        let (mean, amplitude, phase) = (0.4, 0.3, 0.7);
        for (period, allowed_at) in [(1e-3, [0.1, 0.02]), (0.3, [0.3, 0.1])] {
            for (end, allowed) in [20.0, 60.0].into_iter().zip(allowed_at) {
                let mut before = Before {
                    started: false,
                    applied: [0.0; 3],
                    wave: [[0.0; WAVE_PARTS]; 2],
                    wave_samples: 0.0,
                };
                let samples = (end / period) as usize;
                let mut worst: f64 = 0.0;
                for k in 0..=samples {
                    let t = k as f64 * period;
                    let d = mean + amplitude * (w * t + phase).sin();
                    let measured = [d; WAVE_PARTS];
                    if k == samples {
                        let (dev, rate) = law.wave_parts(&measured, &before.wave, period);
                        let true_dev = amplitude * (w * t + phase).sin();
                        let true_rate = amplitude * w * (w * t + phase).cos();
                        worst = worst
                            .max((dev[0] - true_dev).abs())
                            .max((rate[0] - true_rate).abs() / w);
                    }
                    (before.wave, before.wave_samples) = advanced_wave(&before, &measured, period);
                    before.started = true;
                }
                assert!(worst < allowed * amplitude, "period {period}, {end} s: {worst}");
            }
        }
    }

    /// A budget of one iteration ends unconverged, says so (residual above the tolerance) and
    /// still applies a force inside its box.
    #[test]
    fn an_exhausted_budget_says_so() {
        let mut settings = MpcSettings::STANDARD;
        settings.iterations = 1.0;
        let law = ModelPredictive::new(settings, CraneParams::default()).unwrap();
        let mut internal = law.initial_internal();
        let out = law.sample(&at_rest(10.0), &mut internal, 1e-3, None).unwrap();
        assert_eq!(out.gain, Vector3::new(1.0, 1.0, 1.0));
        assert!(out.sliding.x > settings.tolerance && out.sliding.y > settings.tolerance);
        for i in 0..3 {
            assert!(out.force[i].abs() <= settings.force_limit[i]);
        }
    }

    #[test]
    fn bad_settings_are_named() {
        let model = CraneParams::default();
        type Change = fn(&mut MpcSettings);
        let cases: [(Change, &str); 8] = [
            (|s| s.horizon = 0.0, "horizon"),
            (|s| s.iterations = 2.5, "iterations"),
            (|s| s.force_limit[2] = 1e5, "force_limit"),
            (|s| s.rate_limit[0] = f64::INFINITY, "rate_limit"),
            (|s| s.sway_limit = f64::NAN, "sway_limit"),
            (|s| s.reference_share = 0.0, "reference_share"),
            (|s| s.reference_share = 1.0 + 1e-12, "reference_share"),
            (|s| s.wave_period = -1.0, "wave_period"),
        ];
        for (change, expected) in cases {
            let mut s = MpcSettings::STANDARD;
            change(&mut s);
            match ModelPredictive::new(s, model) {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, expected),
                other => panic!("{expected}: {other:?}"),
            }
        }
        let law = ModelPredictive::new(MpcSettings::STANDARD, model).unwrap();
        assert!(law.check_period(0.5).is_err());
        assert!(law.check_period(1e-3).is_ok());
        assert!(matches!(
            law.output(&at_rest(10.0), &law.initial_internal()),
            Err(Error::Unsupported { .. })
        ));
    }
}
