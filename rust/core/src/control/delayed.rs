//! Delayed position feedback (DPF, not in the paper): the anti-sway law proposed for
//! ship-mounted cranes by Masoud, Nayfeh and co-workers. The suspension point is commanded to
//! follow the planned reference plus a fraction of the load's horizontal offset from it as it
//! was a delay ago:
//!
//! ```text
//! s = l n_h = [-l cos(theta) sin(delta),  l sin(theta)]     (the load relative to the trolley)
//! x_c(t) = x_r(t) + k s_x(t - tau)        y_c(t) = y_r(t) + k s_y(t - tau)        l_c = l_r
//! tau = phi / w,   w = sqrt(g / l)                            (scheduled on the measured rope)
//! ```
//!
//! Why it damps: with the suspension point following `x_c` exactly, the pendulum's relative
//! coordinate obeys `s'' + w^2 s = -k s''(t - tau)` (the reference at rest), whose roots near
//! `+-i w` move by `-(k w / 2) (sin(w tau) + i cos(w tau))` for small k: a damping ratio of about
//! `(k / 2) sin(phi)`, largest at a quarter period, `phi = pi / 2` (Masoud et al. 2003). The drives
//! follow `x_c` through a computed-force servo on the law's model, as TP-SMC's eq. (10) does:
//!
//! ```text
//! v = [x_c, y_c, l_r]'' + 2 zeta w_s (r' - q_a') + w_s^2 (r_c - q_a),    u = Mbar v + hbar
//! ```
//!
//! with the reference's own acceleration and velocity (`r'`, `r''`; the delayed term enters by
//! position only, its derivatives left to the servo, as the references command a position
//! servo). The servo's phase lag at the pendulum's frequency, `atan2(2 zeta w_s w, w_s^2 - w^2)`,
//! adds to `phi`: the preset's `phi = 1.1` rad with `w_s = 4` rad/s, `zeta = 1` puts the sum near
//! the quarter period on ropes of 5 to 15 m.
//!
//! The delay line keeps `s` every `h_d` (the smallest whole number of control periods of at least
//! [`DELAY_STEP`]) in [`DELAY_ENTRIES`] entries, and `s(t - tau)` is read by linear
//! interpolation between the measurement now and those entries. A rope long enough that `tau`
//! reaches past the line ends the run there as a singular state does (a run's status, not an
//! input error), naming the rope. Before the first sample the
//! line holds the first measurement. The law runs only sampled (its delay line is not an ODE
//! state). `sliding` reports the delayed offsets `[s_x(t - tau), s_y(t - tau), 0]` (m), `gain`
//! the delay tau (s) on each axis.
//!
//! Masoud, Z. N., Nayfeh, A. H., Al-Mousa, A. (2003). Delayed position-feedback controller for
//! the reduction of payload pendulations of rotary cranes. J. Vibration and Control 9, 257-277.
//! Masoud, Z. N., Nayfeh, A. H., Mook, D. T. (2004). Cargo pendulation reduction of
//! ship-mounted cranes. Nonlinear Dynamics 35, 299-311.

use super::smc::given_or_built;
use super::{check_gains, ControlOutput, Controller, Measurement, SAMPLED_ONLY};
use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use nalgebra::Vector3;

/// The delay line's spacing, at least, s (20 Hz: a pendulum of 0.5 m swings at 0.7 Hz).
pub const DELAY_STEP: f64 = 0.05;
/// The delay line's entries: 80 of [`DELAY_STEP`] hold delays up to 79 spacings and a period
/// (3.951 s at 1 ms), a quarter period on a rope of 62 m.
pub const DELAY_ENTRIES: usize = 80;

/// The gains of DPF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayedFeedbackGains {
    /// k: the share of the load's delayed offset added to the commanded position (> 0).
    pub gain: f64,
    /// phi = w tau: the delay as a phase of the pendulum's frequency sqrt(g / l), rad (0 to pi).
    pub delay_phase: f64,
    /// w_s: the position servo's natural frequency on x, y and l, rad/s (each > 0).
    pub servo_frequency: [f64; 3],
    /// zeta: the position servo's damping ratio (> 0).
    pub servo_damping: f64,
}

impl DelayedFeedbackGains {
    /// Our preset (the references tune k and tau to their cranes): k = 0.4, phi = 1.1 rad, a
    /// critically damped servo of 4 rad/s on every axis. A load released at 0.05 rad on a 10 m
    /// rope in still water sways down with a damping ratio of 0.226, the first-order estimate
    /// 0.200 (`tests/test_dpf.py`).
    pub const STANDARD: DelayedFeedbackGains = DelayedFeedbackGains {
        gain: 0.4,
        delay_phase: 1.1,
        servo_frequency: [4.0, 4.0, 4.0],
        servo_damping: 1.0,
    };

    /// Checks every gain.
    pub fn validate(&self) -> Result<(), Error> {
        check_gains("gain", &[self.gain], "must be finite and > 0", true)?;
        let phase = self.delay_phase;
        if !(phase.is_finite() && phase > 0.0 && phase < core::f64::consts::PI) {
            return Err(Error::InvalidParameter {
                name: "delay_phase",
                value: phase,
                allowed: "must be > 0 and < pi rad (the delay damps the sway only for sin(phi) > 0)",
            });
        }
        check_gains(
            "servo_frequency",
            &self.servo_frequency,
            "each must be finite and > 0 rad/s",
            true,
        )?;
        check_gains(
            "servo_damping",
            &[self.servo_damping],
            "must be finite and > 0",
            true,
        )
    }
}

/// DPF's internal states: whether a sample has been taken, the period the line was recorded at,
/// the samples since its newest entry, and the line (newest first) of the load's offsets
/// [s_x, s_y], m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayInternal {
    /// Whether a sample has been taken (before, the line is filled with the first measurement).
    pub started: bool,
    /// The control period the line was recorded at, s (0 before the first sample): a sample at
    /// another period is refused, its entries' ages would be wrong.
    pub period: f64,
    /// The newest entry's age at this sample, in control periods (1 to the line's spacing once
    /// started).
    pub since: f64,
    /// The recorded offsets, newest first, m.
    pub line: [[f64; 2]; DELAY_ENTRIES],
}

impl DelayInternal {
    /// Whether every number of the states is finite.
    pub fn is_finite(&self) -> bool {
        self.since.is_finite() && self.period.is_finite() && self.line.iter().flatten().all(|v| v.is_finite())
    }

    /// How many numbers [`DelayInternal::values`] gives.
    pub const LEN: usize = 3 + 2 * DELAY_ENTRIES;

    /// The states as numbers: 1 if started (0 if not), the period, the periods since the newest
    /// entry, then the line's entries (s_x, s_y), newest first.
    pub fn values(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        let head = [if self.started { 1.0 } else { 0.0 }, self.period, self.since];
        for (slot, v) in out.iter_mut().zip(head.iter().chain(self.line.iter().flatten())) {
            *slot = *v;
        }
        out
    }

    /// States from numbers laid out as [`DelayInternal::values`] (its length checked before):
    /// every number finite, the started flag 0 or 1; once started, a period > 0 and a count
    /// from 1 to the line's spacing at that period ([`periods_per_entry`]).
    pub fn from_values(values: &[f64]) -> Result<DelayInternal, Error> {
        if let Some((component, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                name: "DPF's internal states",
                component,
                value,
            });
        }
        let at = |i: usize| values.get(i).copied().unwrap_or(f64::NAN);
        let flag = at(0);
        if flag != 0.0 && flag != 1.0 {
            return Err(Error::InvalidParameter {
                name: "DPF's internal states[0] (started)",
                value: flag,
                allowed: "must be 0 (no sample taken yet) or 1",
            });
        }
        let started = flag == 1.0;
        let (period, since) = (at(1), at(2));
        if started && period <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "DPF's internal states[1] (the period the line was recorded at)",
                value: period,
                allowed: "must be > 0 s once started",
            });
        }
        let whole = since == libm::floor(since);
        if started && !(whole && since >= 1.0 && since <= periods_per_entry(period)) {
            return Err(Error::InvalidParameter {
                name: "DPF's internal states[2] (periods since the newest entry)",
                value: since,
                allowed: "must be a whole number from 1 to the line's spacing in periods, ceil(0.05 s / period), once started",
            });
        }
        let mut line = [[0.0; 2]; DELAY_ENTRIES];
        for (i, entry) in line.iter_mut().enumerate() {
            *entry = [at(3 + 2 * i), at(4 + 2 * i)];
        }
        Ok(DelayInternal {
            started,
            period,
            since,
            line,
        })
    }
}

/// DPF has no continuous dynamics: its states change only at its samples.
impl OdeState for DelayInternal {
    #[inline]
    fn add_scaled(&self, _k: &Self, _h: f64) -> Self {
        *self
    }
}

/// DPF: tracks the planned reference with its delayed sway feedback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayedPositionFeedback {
    gains: DelayedFeedbackGains,
    model: CraneParams,
}

/// The load's horizontal offset from the trolley, [s_x, s_y] = l [-cos(theta) sin(delta), sin(theta)].
pub fn load_offset(l: f64, delta: f64, theta: f64) -> [f64; 2] {
    [-l * libm::cos(theta) * libm::sin(delta), l * libm::sin(theta)]
}

/// The number of control periods between the delay line's entries.
pub fn periods_per_entry(period: f64) -> f64 {
    libm::ceil(DELAY_STEP / period - 1e-9).max(1.0)
}

impl DelayedPositionFeedback {
    /// A DPF with validated gains and the model the controller uses.
    pub fn new(gains: DelayedFeedbackGains, model: CraneParams) -> Result<Self, Error> {
        gains.validate()?;
        Ok(DelayedPositionFeedback { gains, model })
    }

    /// The gains.
    pub fn gains(&self) -> &DelayedFeedbackGains {
        &self.gains
    }

    /// The delay at rope length `l`, s: `phi / sqrt(g / l)`.
    pub fn delay(&self, l: f64) -> f64 {
        self.gains.delay_phase * libm::sqrt(l / self.model.gravity())
    }

    /// The offset `s(t - tau)` from the offset now (age 0) and the line, whose newest entry is
    /// `since` periods old and the others `every` periods apart, by linear interpolation in age;
    /// `l` the rope the delay came from, for the refusal.
    fn delayed(
        &self,
        l: f64,
        now: [f64; 2],
        internal: &DelayInternal,
        tau: f64,
        period: f64,
    ) -> Result<[f64; 2], Error> {
        let every = periods_per_entry(period);
        let newest = internal.since * period;
        let spacing = every * period;
        // The oldest entry is between 79 spacings and a period and 80 spacings old, by the
        // phase of the count: refused past the smaller, so that the limit does not move.
        if tau > spacing * (DELAY_ENTRIES - 1) as f64 + period {
            // A state the law cannot serve, as a singular one: a run ends there with its status
            // (diverged, naming this), the other runs of a batch go on.
            return Err(Error::SingularState {
                name: "rope length l (DPF's delay delay_phase sqrt(l / g) outgrew its delay line)",
                value: l,
                allowed: "the delay must stay within 79 spacings of the line, each the smallest whole number of control periods of at least 50 ms, and a period (3.951 s at 1 ms: a rope of 126 m at the preset's phase, 1.1 rad, 62 m at a quarter period); give a smaller delay_phase, a longer control period or a shorter rope",
            });
        }
        let lerp = |a: [f64; 2], b: [f64; 2], w: f64| [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])];
        if tau <= newest {
            let first = internal.line.first().copied().unwrap_or(now);
            return Ok(if newest > 0.0 {
                lerp(now, first, tau / newest)
            } else {
                first
            });
        }
        let x = (tau - newest) / spacing;
        let k = libm::floor(x);
        let i = k as usize;
        let a = internal.line.get(i).copied().unwrap_or(now);
        let b = internal.line.get(i + 1).copied().unwrap_or(a);
        Ok(lerp(a, b, x - k))
    }
}

impl Controller for DelayedPositionFeedback {
    type Internal = DelayInternal;

    fn initial_internal(&self) -> DelayInternal {
        DelayInternal {
            started: false,
            period: 0.0,
            since: 0.0,
            line: [[0.0; 2]; DELAY_ENTRIES],
        }
    }

    /// Refused: the delay line needs the sample period (the law runs only sampled).
    fn output(&self, _m: &Measurement, _internal: &DelayInternal) -> Result<ControlOutput, Error> {
        Err(SAMPLED_ONLY)
    }

    fn internal_rate(&self, _m: &Measurement, _internal: &DelayInternal) -> Result<DelayInternal, Error> {
        Err(SAMPLED_ONLY)
    }

    fn model(&self) -> Option<&CraneParams> {
        Some(&self.model)
    }

    /// The servo's `e' = -w_s e`-like decay is held by a sampled law only for w_s times the
    /// period below 2 (as the other laws' rates).
    fn check_period(&self, period: f64) -> Result<(), Error> {
        super::smc::check_sampled_rates(
            "servo_frequency",
            &self.gains.servo_frequency,
            period,
            "times the control period must be below 2 (a sampled law cannot hold a decay faster than that)",
        )
    }

    fn sample(
        &self,
        m: &Measurement,
        internal: &mut DelayInternal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::InvalidParameter {
                name: "control period",
                value: period,
                allowed: "DPF runs sampled: its period must be finite and > 0 s",
            });
        }
        m.reference.validate()?;
        let mut slot = None;
        let eom = given_or_built(model, &mut slot, &self.model, m)?;
        let g = &self.gains;
        let [_, _, l, delta, theta] = m.state.q_array();
        let now = load_offset(l, delta, theta);
        let mut next = *internal;
        if !next.started {
            // The load hung as it is now before the first sample: the newest entry is this
            // measurement, a spacing old, so the count starts where a recording leaves it.
            next.line = [now; DELAY_ENTRIES];
            next.since = periods_per_entry(period);
            next.period = period;
            next.started = true;
        } else if next.period != period {
            return Err(Error::InvalidParameter {
                name: "control period (DPF's delay line was recorded at another)",
                value: period,
                allowed: "must be the period of the samples before (the line's entries are a whole number of those periods apart)",
            });
        }
        let tau = self.delay(l);
        let [sx, sy] = self.delayed(l, now, &next, tau, period)?;
        let r = &m.reference;
        let commanded = r.position + Vector3::new(g.gain * sx, g.gain * sy, 0.0);
        let e = m.state.q.fixed_rows::<3>(0) - commanded;
        let e_dot = m.state.qd.fixed_rows::<3>(0) - r.velocity;
        let ws = Vector3::from(g.servo_frequency);
        let v = r.acceleration
            - (2.0 * g.servo_damping * ws).component_mul(&e_dot)
            - ws.component_mul(&ws).component_mul(&e);
        let act = eom.actuated();
        let force = act.mbar * v + act.hbar;
        // The entries are a whole spacing apart: record the offset now when the newest entry is
        // that old; `since` is then the newest entry's age in periods at the next sample.
        if next.since >= periods_per_entry(period) {
            next.line.copy_within(0..DELAY_ENTRIES - 1, 1);
            if let Some(first) = next.line.first_mut() {
                *first = now;
            }
            next.since = 1.0;
        } else {
            next.since += 1.0;
        }
        *internal = next;
        Ok(ControlOutput {
            force,
            sliding: Vector3::new(sx, sy, 0.0),
            gain: Vector3::new(tau, tau, tau),
        })
    }
}
