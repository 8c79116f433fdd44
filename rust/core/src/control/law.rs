//! The law table: every control law of the core behind one type, [`Law`], with its internal
//! states in a matching enum, [`LawInternal`], and each law's parameters described once
//! ([`LawKind::gains`]: key, count, unit, bound) so that the Python layer, the scenario files
//! and the C interface build their schemas, their parsers and their presets from it.
//!
//! [`Law`] implements [`Controller`] itself, so firmware ([`crate::firmware`]) and every
//! caller that holds "some law" runs it without a `match` of its own. Callers on the hot path
//! that want the concrete law inlined (the simulator's closed loop) go through
//! [`Law::visit`], which calls a generic visitor with the concrete law: one monomorphized loop
//! per law, as if the caller had matched.
//!
//! Adding a law: its module next to this one (the law, its `new`, `Controller` impl,
//! `values`/`from_values` and tests), a variant here in [`LawKind`], [`Law`] and, if it has
//! internal states, [`LawInternal`], then its Python dataclass and its docs.

use super::{
    AdaptiveGainLaw, AdaptiveSlidingMode, AsmcInternal, ControlOutput, Controller, DelayInternal,
    DelayedFeedbackGains, DelayedPositionFeedback, HierarchicalGains, HierarchicalSlidingMode,
    LinearQuadraticIntegral, LqiWeights, Measurement, ModelPredictive, MpcInternal, MpcSettings,
    ProportionalDerivative, ProportionalDerivativeGains, SlidingModeGains, SlidingSurface,
    SuperTwistingGains, SuperTwistingSlidingMode, TrajectorySlidingMode,
};
use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use nalgebra::Vector3;

/// One parameter of a law, as its flat value vector ([`Law::values`]) lays it out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gain {
    /// Its key in scenario files and Python specs, e.g. `"switching_gain"`.
    pub key: &'static str,
    /// How many numbers it is (1, or 3 for one per actuated axis).
    pub count: usize,
    /// Its unit, e.g. `"N"`.
    pub unit: &'static str,
    /// The lower bound the law's validation puts on each number (`None`: any finite number).
    pub lower: Option<f64>,
    /// Whether the lower bound is exclusive.
    pub strict: bool,
}

const fn gain(key: &'static str, count: usize, unit: &'static str, lower: Option<f64>, strict: bool) -> Gain {
    Gain {
        key,
        count,
        unit,
        lower,
        strict,
    }
}

/// The surface of eq. (21), shared by TP-SMC and ASMC.
const LAMBDA: Gain = gain("lambda", 3, "1/s", Some(0.0), true);
const K1: Gain = gain("k1", 1, "m/(s rad)", None, false);
const K2: Gain = gain("k2", 1, "m/(s rad)", None, false);
const BOUNDARY_LAYER: Gain = gain("boundary_layer", 1, "m/s", Some(0.0), true);

const TP_SMC_GAINS: [Gain; 5] = [
    LAMBDA,
    K1,
    K2,
    gain("switching_gain", 3, "N", Some(0.0), true),
    BOUNDARY_LAYER,
];
const ASMC_GAINS: [Gain; 10] = [
    LAMBDA,
    K1,
    K2,
    BOUNDARY_LAYER,
    gain("gamma", 3, "N/m", Some(0.0), true),
    gain("band", 1, "m/s", Some(0.0), true),
    gain("alpha", 3, "N", Some(0.0), false),
    gain("filter_time_constant", 1, "s", Some(0.0), true),
    gain("relaxation_time", 1, "s", Some(0.0), true),
    gain("initial_gain", 3, "N", Some(0.0), true),
];
const TP_PD_GAINS: [Gain; 4] = [
    gain("kp", 3, "N/m", Some(0.0), false),
    gain("kd", 3, "N s/m", Some(0.0), false),
    gain("ku1", 1, "N/rad", None, false),
    gain("ku2", 1, "N/rad", None, false),
];

const ST_SMC_GAINS: [Gain; 5] = [
    LAMBDA,
    K1,
    K2,
    gain("alpha", 3, "N/(m/s)^0.5", Some(0.0), true),
    gain("beta", 3, "N/s", Some(0.0), true),
];

const HSMC_GAINS: [Gain; 6] = [
    gain("alpha", 1, "rad/m", Some(0.0), true),
    LAMBDA,
    gain("sway_gain", 1, "1/s", Some(0.0), true),
    gain("reaching_rate", 3, "1/s", Some(0.0), true),
    gain("switching_gain", 3, "rad/s^2 (x, y), m/s^2 (l)", Some(0.0), true),
    gain("boundary_layer", 3, "rad/s (x, y), m/s (l)", Some(0.0), true),
];

const DPF_GAINS: [Gain; 4] = [
    gain("gain", 1, "", Some(0.0), true),
    gain("delay_phase", 1, "rad", Some(0.0), true),
    gain("servo_frequency", 3, "rad/s", Some(0.0), true),
    gain("servo_damping", 1, "", Some(0.0), true),
];

const fn weight(key: &'static str, unit: &'static str, strict: bool) -> Gain {
    gain(key, 1, unit, Some(0.0), strict)
}

const LQI_GAINS: [Gain; 12] = [
    weight("horizontal_position_weight", "1/m^2", true),
    weight("horizontal_velocity_weight", "s^2/m^2", false),
    weight("horizontal_integral_weight", "1/(m s)^2", true),
    weight("sway_weight", "1/rad^2", true),
    weight("sway_rate_weight", "s^2/rad^2", false),
    weight("horizontal_force_weight", "1/N^2", true),
    weight("hoist_position_weight", "1/m^2", true),
    weight("hoist_velocity_weight", "s^2/m^2", false),
    weight("hoist_integral_weight", "1/(m s)^2", true),
    weight("hoist_force_weight", "1/N^2", true),
    weight("shortest_rope", "m", true),
    weight("longest_rope", "m", true),
];

const MPC_GAINS: [Gain; 14] = [
    gain("horizon", 1, "s", Some(0.0), true),
    gain("position_weight", 3, "1/m^2", Some(0.0), true),
    gain("velocity_weight", 3, "s^2/m^2", Some(0.0), false),
    gain("sway_weight", 1, "1/rad^2", Some(0.0), false),
    gain("sway_rate_weight", 1, "s^2/rad^2", Some(0.0), false),
    gain("force_weight", 3, "1/N^2", Some(0.0), true),
    gain("force_rate_weight", 3, "1/N^2", Some(0.0), false),
    gain("force_limit", 3, "N", Some(0.0), true),
    gain("rate_limit", 3, "N/s", Some(0.0), true),
    gain("sway_limit", 1, "rad", Some(0.0), true),
    gain("iterations", 1, "", Some(1.0), false),
    gain("tolerance", 1, "", Some(0.0), true),
    gain("reference_share", 1, "", Some(0.0), true),
    gain("wave_period", 1, "s", Some(0.0), false),
];

/// The most numbers any law's parameters take ([`Law::values`]).
pub const MAX_VALUES: usize = 26;

/// Which law: the key of the law table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LawKind {
    /// TP-SMC, eqs. (20)-(26).
    TpSmc,
    /// ASMC, eqs. (33)-(37).
    Asmc,
    /// TP-PD, the paper's comparison law, eq. (32).
    TpPd,
    /// ST-SMC: TP-SMC's surface with the super-twisting algorithm (not in the paper).
    StSmc,
    /// LQI: LQR with integral action, gain-scheduled on the rope length (not in the paper).
    Lqi,
    /// HSMC: hierarchical sliding mode, the drive's and the sway's surfaces in two layers (not
    /// in the paper).
    Hsmc,
    /// MPC: constrained linear model predictive control, solved by ADMM in a fixed budget (not
    /// in the paper).
    Mpc,
    /// DPF: delayed position feedback of the load's offset, the ship-mounted cranes' anti-sway
    /// law of Masoud and Nayfeh (not in the paper).
    Dpf,
}

impl LawKind {
    /// Every law, in the table's order.
    pub const ALL: [LawKind; 8] = [
        LawKind::TpSmc,
        LawKind::Asmc,
        LawKind::TpPd,
        LawKind::StSmc,
        LawKind::Lqi,
        LawKind::Hsmc,
        LawKind::Mpc,
        LawKind::Dpf,
    ];

    /// Its name in scenario files, Python specs and the C interface: `"tp-smc"`, `"asmc"`,
    /// `"tp-pd"`, `"st-smc"`, `"lqi"` (MATLAB's name for this design), `"hsmc"`, `"mpc"`, `"dpf"`.
    pub const fn name(self) -> &'static str {
        match self {
            LawKind::TpSmc => "tp-smc",
            LawKind::Asmc => "asmc",
            LawKind::TpPd => "tp-pd",
            LawKind::StSmc => "st-smc",
            LawKind::Lqi => "lqi",
            LawKind::Hsmc => "hsmc",
            LawKind::Mpc => "mpc",
            LawKind::Dpf => "dpf",
        }
    }

    /// The kind of a name ([`LawKind::name`]), if it is one.
    pub fn from_name(name: &str) -> Option<LawKind> {
        LawKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its parameters, in the order of [`Law::values`].
    pub const fn gains(self) -> &'static [Gain] {
        match self {
            LawKind::TpSmc => &TP_SMC_GAINS,
            LawKind::Asmc => &ASMC_GAINS,
            LawKind::TpPd => &TP_PD_GAINS,
            LawKind::StSmc => &ST_SMC_GAINS,
            LawKind::Lqi => &LQI_GAINS,
            LawKind::Hsmc => &HSMC_GAINS,
            LawKind::Mpc => &MPC_GAINS,
            LawKind::Dpf => &DPF_GAINS,
        }
    }

    /// How many numbers its parameters take.
    pub fn value_count(self) -> usize {
        self.gains().iter().map(|g| g.count).sum()
    }

    /// Whether the law carries a crane model of its own (M and h built from it; LQI's is the
    /// one it is designed on).
    pub const fn has_model(self) -> bool {
        !matches!(self, LawKind::TpPd)
    }

    /// Whether the law follows the planned reference (TP-SMC, TP-PD) or regulates to the
    /// move's target (ASMC, as in the paper).
    pub const fn tracks_reference(self) -> bool {
        !matches!(self, LawKind::Asmc)
    }

    /// Its named presets ([`Law::preset`]), the first the default a law of this kind gets
    /// when no preset is named: `"paper"` is Table 2 (with our documented reading where the
    /// paper leaves a value open), TP-SMC's `"sea-state-4"` the tuned surface of
    /// `docs/control.md` and `"envelope"` its gains tuned over the leaderboard's envelope, TP-PD's `"stable"` the gains that make its printed law stable (its
    /// default; `"paper"` is Table 2 as printed).
    pub const fn presets(self) -> &'static [&'static str] {
        match self {
            LawKind::TpSmc => &["paper", "sea-state-4", "envelope"],
            LawKind::Asmc => &["paper"],
            LawKind::TpPd => &["stable", "paper"],
            LawKind::StSmc => &["standard"],
            LawKind::Lqi => &["bryson"],
            LawKind::Hsmc => &["standard"],
            LawKind::Mpc => &["standard"],
            LawKind::Dpf => &["standard"],
        }
    }
}

/// One of the core's control laws, with its gains and the model it believes in.
///
/// LQI's variant, with its gain schedule, is the largest; the others are not boxed to match
/// because the core allocates nothing (a firmware keeps one `Law`).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// TP-SMC, eqs. (20)-(26): tracks the planned reference.
    Smc(TrajectorySlidingMode),
    /// ASMC, eqs. (33)-(37) as `docs/control.md` reads them: regulates to the move's target
    /// with an adaptive switching gain (its internal states).
    Asmc(AdaptiveSlidingMode),
    /// TP-PD (`docs/control.md`): tracks the planned reference; no model.
    Pd(ProportionalDerivative),
    /// ST-SMC: tracks the planned reference; the super-twisting integral term is its internal
    /// state.
    StSmc(SuperTwistingSlidingMode),
    /// LQI: tracks the planned reference; the integrated tracking error is its internal state.
    Lqi(LinearQuadraticIntegral),
    /// HSMC: tracks the planned reference; no internal states.
    Hsmc(HierarchicalSlidingMode),
    /// MPC: tracks the planned reference within its limits; its last applied force and warm
    /// start are its internal states. Runs only sampled.
    Mpc(ModelPredictive),
    /// DPF: tracks the planned reference with the load's delayed offset; its delay line is its
    /// internal state. Runs only sampled.
    Dpf(DelayedPositionFeedback),
}

/// The internal states of a [`Law`], one variant per law (`Static` for the laws without).
///
/// The MPC's warm start (1.3 kB) is the largest; not boxed because the core allocates nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawInternal {
    /// TP-SMC, TP-PD and HSMC have none.
    Static,
    /// ASMC's adaptive gain and filtered sign.
    Asmc(AsmcInternal),
    /// ST-SMC's integral term w, N.
    StSmc(Vector3<f64>),
    /// LQI's integrated tracking error of x, y, l, m s.
    Lqi(Vector3<f64>),
    /// The MPC's last applied force and warm start.
    Mpc(MpcInternal),
    /// DPF's delay line.
    Dpf(DelayInternal),
}

impl LawInternal {
    /// Whether every internal state is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            LawInternal::Static => true,
            LawInternal::Asmc(i) => i.is_finite(),
            LawInternal::StSmc(w) | LawInternal::Lqi(w) => w.iter().all(|v| v.is_finite()),
            LawInternal::Mpc(i) => i.is_finite(),
            LawInternal::Dpf(i) => i.is_finite(),
        }
    }

    /// The internal states as numbers (ASMC: the gain K then eta; ST-SMC: w; LQI: the
    /// integrated errors; MPC: [`MpcInternal::values`]), in the first `len` entries.
    pub fn values(&self) -> ([f64; MAX_INTERNAL], usize) {
        let mut out = [0.0; MAX_INTERNAL];
        let mpc;
        let dpf;
        let values: &[f64] = match self {
            LawInternal::Static => &[],
            LawInternal::Asmc(i) => &[i.gain.x, i.gain.y, i.gain.z, i.eta.x, i.eta.y, i.eta.z],
            LawInternal::StSmc(w) | LawInternal::Lqi(w) => w.as_slice(),
            LawInternal::Mpc(i) => {
                mpc = i.values();
                &mpc
            }
            LawInternal::Dpf(i) => {
                dpf = i.values();
                &dpf
            }
        };
        for (v, slot) in values.iter().zip(out.iter_mut()) {
            *slot = *v;
        }
        (out, values.len())
    }

    /// States of the same law as `self`, from numbers laid out as [`LawInternal::values`].
    pub fn with_values(&self, values: &[f64]) -> Result<LawInternal, Error> {
        let expected = self.values().1;
        let v = |i: usize| values.get(i).copied().unwrap_or(f64::NAN);
        if values.len() != expected {
            return Err(Error::LengthMismatch {
                name: "the law's internal states",
                expected,
                found: values.len(),
            });
        }
        Ok(match self {
            LawInternal::Static => LawInternal::Static,
            LawInternal::Asmc(_) => LawInternal::Asmc(AsmcInternal {
                gain: Vector3::new(v(0), v(1), v(2)),
                eta: Vector3::new(v(3), v(4), v(5)),
            }),
            LawInternal::StSmc(_) => LawInternal::StSmc(Vector3::new(v(0), v(1), v(2))),
            LawInternal::Lqi(_) => LawInternal::Lqi(Vector3::new(v(0), v(1), v(2))),
            LawInternal::Mpc(_) => LawInternal::Mpc(MpcInternal::from_values(values)?),
            LawInternal::Dpf(_) => LawInternal::Dpf(DelayInternal::from_values(values)?),
        })
    }
}

/// The most numbers any law's internal states take ([`LawInternal::values`]).
pub const MAX_INTERNAL: usize = if MpcInternal::LEN > DelayInternal::LEN {
    MpcInternal::LEN
} else {
    DelayInternal::LEN
};

impl OdeState for LawInternal {
    /// The states of one law advanced by the rates of the same law. States and rates of two
    /// different laws cannot meet: [`Law`] makes both and refuses another law's
    /// ([`Error::WrongInternalState`]); the state is then returned as it was.
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        match (self, k) {
            (LawInternal::Asmc(i), LawInternal::Asmc(r)) => LawInternal::Asmc(i.add_scaled(r, h)),
            (LawInternal::StSmc(w), LawInternal::StSmc(r)) => LawInternal::StSmc(w.add_scaled(r, h)),
            (LawInternal::Lqi(z), LawInternal::Lqi(r)) => LawInternal::Lqi(z.add_scaled(r, h)),
            (LawInternal::Mpc(i), LawInternal::Mpc(r)) => LawInternal::Mpc(i.add_scaled(r, h)),
            _ => *self,
        }
    }
}

/// Reads a law's flat parameter vector in order (its length checked before).
struct Values<'a> {
    values: &'a [f64],
    at: usize,
}

impl Values<'_> {
    fn one(&mut self) -> f64 {
        self.at += 1;
        self.values.get(self.at - 1).copied().unwrap_or(f64::NAN)
    }

    fn three(&mut self) -> [f64; 3] {
        [self.one(), self.one(), self.one()]
    }
}

/// A computation generic over the concrete law, run by [`Law::visit`].
pub trait LawVisitor {
    /// What it returns.
    type Output;
    /// Runs on the concrete law.
    fn visit<C: Controller>(self, law: &C) -> Self::Output;
}

/// The law's name for [`Error::WrongInternalState`].
const fn wrong(kind: LawKind) -> Error {
    Error::WrongInternalState { law: kind.name() }
}

impl Law {
    /// A law from its kind's preset (`LawKind::presets`), with the model it believes in (TP-PD
    /// has none and ignores it). `None` for a preset the kind does not have.
    pub fn preset(kind: LawKind, preset: &str, model: CraneParams) -> Option<Result<Law, Error>> {
        Some(match (kind, preset) {
            (LawKind::TpSmc, "paper") => {
                TrajectorySlidingMode::new(SlidingModeGains::PAPER, model).map(Law::Smc)
            }
            (LawKind::TpSmc, "sea-state-4") => {
                TrajectorySlidingMode::new(SlidingModeGains::SEA_STATE_4, model).map(Law::Smc)
            }
            (LawKind::TpSmc, "envelope") => {
                TrajectorySlidingMode::new(SlidingModeGains::ENVELOPE, model).map(Law::Smc)
            }
            (LawKind::Asmc, "paper") => AdaptiveSlidingMode::new(
                SlidingModeGains::PAPER.surface,
                AdaptiveGainLaw::PAPER,
                SlidingModeGains::PAPER.boundary_layer,
                model,
            )
            .map(Law::Asmc),
            (LawKind::TpPd, "paper") => {
                ProportionalDerivative::new(ProportionalDerivativeGains::PAPER).map(Law::Pd)
            }
            (LawKind::TpPd, "stable") => {
                ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).map(Law::Pd)
            }
            (LawKind::StSmc, "standard") => {
                SuperTwistingSlidingMode::new(SuperTwistingGains::STANDARD, model).map(Law::StSmc)
            }
            (LawKind::Lqi, "bryson") => LinearQuadraticIntegral::new(LqiWeights::BRYSON, model).map(Law::Lqi),
            (LawKind::Hsmc, "standard") => {
                HierarchicalSlidingMode::new(HierarchicalGains::STANDARD, model).map(Law::Hsmc)
            }
            (LawKind::Mpc, "standard") => ModelPredictive::new(MpcSettings::STANDARD, model).map(Law::Mpc),
            (LawKind::Dpf, "standard") => {
                DelayedPositionFeedback::new(DelayedFeedbackGains::STANDARD, model).map(Law::Dpf)
            }
            _ => return None,
        })
    }

    /// A law from its parameters laid out as [`LawKind::gains`] says (the inverse of
    /// [`Law::values`]), validated as the law's `new` validates them.
    pub fn from_values(kind: LawKind, values: &[f64], model: CraneParams) -> Result<Law, Error> {
        let expected = kind.value_count();
        if values.len() != expected {
            return Err(Error::LengthMismatch {
                name: "the law's parameters",
                expected,
                found: values.len(),
            });
        }
        let mut r = Values { values, at: 0 };
        Ok(match kind {
            LawKind::TpSmc => {
                let surface = SlidingSurface {
                    lambda: r.three(),
                    k1: r.one(),
                    k2: r.one(),
                };
                let gains = SlidingModeGains {
                    surface,
                    switching: r.three(),
                    boundary_layer: r.one(),
                };
                Law::Smc(TrajectorySlidingMode::new(gains, model)?)
            }
            LawKind::Asmc => {
                let surface = SlidingSurface {
                    lambda: r.three(),
                    k1: r.one(),
                    k2: r.one(),
                };
                let boundary_layer = r.one();
                let law = AdaptiveGainLaw {
                    gamma: r.three(),
                    band: r.one(),
                    alpha: r.three(),
                    filter_time_constant: r.one(),
                    relaxation_time: r.one(),
                    initial_gain: r.three(),
                };
                Law::Asmc(AdaptiveSlidingMode::new(surface, law, boundary_layer, model)?)
            }
            LawKind::TpPd => Law::Pd(ProportionalDerivative::new(ProportionalDerivativeGains {
                proportional: r.three(),
                derivative: r.three(),
                ku1: r.one(),
                ku2: r.one(),
            })?),
            LawKind::StSmc => {
                let surface = SlidingSurface {
                    lambda: r.three(),
                    k1: r.one(),
                    k2: r.one(),
                };
                let gains = SuperTwistingGains {
                    surface,
                    alpha: r.three(),
                    beta: r.three(),
                };
                Law::StSmc(SuperTwistingSlidingMode::new(gains, model)?)
            }
            LawKind::Lqi => Law::Lqi(LinearQuadraticIntegral::new(
                LqiWeights {
                    horizontal_position: r.one(),
                    horizontal_velocity: r.one(),
                    horizontal_integral: r.one(),
                    sway: r.one(),
                    sway_rate: r.one(),
                    horizontal_force: r.one(),
                    hoist_position: r.one(),
                    hoist_velocity: r.one(),
                    hoist_integral: r.one(),
                    hoist_force: r.one(),
                    shortest_rope: r.one(),
                    longest_rope: r.one(),
                },
                model,
            )?),
            LawKind::Hsmc => Law::Hsmc(HierarchicalSlidingMode::new(
                HierarchicalGains {
                    alpha: r.one(),
                    lambda: r.three(),
                    sway_gain: r.one(),
                    reaching_rate: r.three(),
                    switching_gain: r.three(),
                    boundary_layer: r.three(),
                },
                model,
            )?),
            LawKind::Mpc => Law::Mpc(ModelPredictive::new(
                MpcSettings {
                    horizon: r.one(),
                    position_weight: r.three(),
                    velocity_weight: r.three(),
                    sway_weight: r.one(),
                    sway_rate_weight: r.one(),
                    force_weight: r.three(),
                    force_rate_weight: r.three(),
                    force_limit: r.three(),
                    rate_limit: r.three(),
                    sway_limit: r.one(),
                    iterations: r.one(),
                    tolerance: r.one(),
                    reference_share: r.one(),
                    wave_period: r.one(),
                },
                model,
            )?),
            LawKind::Dpf => Law::Dpf(DelayedPositionFeedback::new(
                DelayedFeedbackGains {
                    gain: r.one(),
                    delay_phase: r.one(),
                    servo_frequency: r.three(),
                    servo_damping: r.one(),
                },
                model,
            )?),
        })
    }

    /// The law's parameters laid out as [`LawKind::gains`] says, in the first
    /// `kind().value_count()` entries.
    pub fn values(&self) -> [f64; MAX_VALUES] {
        let mut out = [0.0; MAX_VALUES];
        let mut slots = out.iter_mut();
        let mut put = |values: &[f64]| {
            // `values` first: zip pulls its first iterator before it knows the second is done.
            for (v, slot) in values.iter().zip(slots.by_ref()) {
                *slot = *v;
            }
        };
        match self {
            Law::Smc(c) => {
                let g = c.gains();
                let s = &g.surface;
                put(&s.lambda);
                put(&[s.k1, s.k2]);
                put(&g.switching);
                put(&[g.boundary_layer]);
            }
            Law::Asmc(c) => {
                let (s, law, mu) = (c.surface(), c.gain_law(), c.boundary_layer());
                put(&s.lambda);
                put(&[s.k1, s.k2, mu]);
                put(&law.gamma);
                put(&[law.band]);
                put(&law.alpha);
                put(&[law.filter_time_constant, law.relaxation_time]);
                put(&law.initial_gain);
            }
            Law::Pd(c) => {
                let g = c.gains();
                put(&g.proportional);
                put(&g.derivative);
                put(&[g.ku1, g.ku2]);
            }
            Law::StSmc(c) => {
                let g = c.gains();
                put(&g.surface.lambda);
                put(&[g.surface.k1, g.surface.k2]);
                put(&g.alpha);
                put(&g.beta);
            }
            Law::Lqi(c) => {
                let w = c.weights();
                put(&[
                    w.horizontal_position,
                    w.horizontal_velocity,
                    w.horizontal_integral,
                    w.sway,
                    w.sway_rate,
                    w.horizontal_force,
                    w.hoist_position,
                    w.hoist_velocity,
                    w.hoist_integral,
                    w.hoist_force,
                    w.shortest_rope,
                    w.longest_rope,
                ]);
            }
            Law::Hsmc(c) => {
                let g = c.gains();
                put(&[g.alpha]);
                put(&g.lambda);
                put(&[g.sway_gain]);
                put(&g.reaching_rate);
                put(&g.switching_gain);
                put(&g.boundary_layer);
            }
            Law::Mpc(c) => {
                let s = c.settings();
                put(&[s.horizon]);
                put(&s.position_weight);
                put(&s.velocity_weight);
                put(&[s.sway_weight, s.sway_rate_weight]);
                put(&s.force_weight);
                put(&s.force_rate_weight);
                put(&s.force_limit);
                put(&s.rate_limit);
                put(&[
                    s.sway_limit,
                    s.iterations,
                    s.tolerance,
                    s.reference_share,
                    s.wave_period,
                ]);
            }
            Law::Dpf(c) => {
                let g = c.gains();
                put(&[g.gain, g.delay_phase]);
                put(&g.servo_frequency);
                put(&[g.servo_damping]);
            }
        }
        out
    }

    /// Which law it is.
    pub const fn kind(&self) -> LawKind {
        match self {
            Law::Smc(_) => LawKind::TpSmc,
            Law::Asmc(_) => LawKind::Asmc,
            Law::Pd(_) => LawKind::TpPd,
            Law::StSmc(_) => LawKind::StSmc,
            Law::Lqi(_) => LawKind::Lqi,
            Law::Hsmc(_) => LawKind::Hsmc,
            Law::Mpc(_) => LawKind::Mpc,
            Law::Dpf(_) => LawKind::Dpf,
        }
    }

    /// Whether the law follows the planned reference ([`LawKind::tracks_reference`]).
    pub const fn tracks_reference(&self) -> bool {
        self.kind().tracks_reference()
    }

    /// Runs `visitor` on the concrete law (one monomorphized copy of it per law).
    #[inline]
    pub fn visit<V: LawVisitor>(&self, visitor: V) -> V::Output {
        match self {
            Law::Smc(c) => visitor.visit(c),
            Law::Asmc(c) => visitor.visit(c),
            Law::Pd(c) => visitor.visit(c),
            Law::StSmc(c) => visitor.visit(c),
            Law::Lqi(c) => visitor.visit(c),
            Law::Hsmc(c) => visitor.visit(c),
            Law::Mpc(c) => visitor.visit(c),
            Law::Dpf(c) => visitor.visit(c),
        }
    }
}

/// One sample on a copy of the running law's own internal states, kept only if `accept` takes
/// the output and they are finite; otherwise `internal` is left as it was (firmware's rollback
/// of a refused sample). Only the variant that runs is copied, not the whole [`LawInternal`]:
/// the MPC's 2.8 kB (its warm start and governor line) would otherwise be copied twice at
/// every sample of every law, some 330 instructions a TP-SMC sample (callgrind, the AMD EPYC).
fn kept_if<C: Controller>(
    law: &C,
    m: &Measurement,
    internal: &mut C::Internal,
    period: f64,
    finite: impl FnOnce(&C::Internal) -> bool,
    accept: impl FnOnce(&ControlOutput) -> Result<(), Error>,
) -> Result<ControlOutput, Error> {
    let mut next = *internal;
    let out = law.sample_unguarded(m, &mut next, period, None)?;
    accept(&out)?;
    if !finite(&next) {
        return Err(Error::NonFiniteResult {
            name: "the law's internal states",
        });
    }
    *internal = next;
    Ok(out)
}

impl Law {
    /// One sample of the law as firmware runs it ([`crate::firmware::CraneController`]): the
    /// output, with the internal states advanced by `period` only if `accept` takes the output
    /// and the advanced states are all finite ([`LawInternal::is_finite`]); a refused sample
    /// leaves `internal` unchanged and returns the refusal.
    #[inline]
    pub fn sample_if(
        &self,
        m: &Measurement,
        internal: &mut LawInternal,
        period: f64,
        accept: impl FnOnce(&ControlOutput) -> Result<(), Error>,
    ) -> Result<ControlOutput, Error> {
        let none = |_: &()| true;
        let vector = |w: &Vector3<f64>| w.iter().all(|v| v.is_finite());
        match (self, internal) {
            (Law::Smc(c), LawInternal::Static) => kept_if(c, m, &mut (), period, none, accept),
            (Law::Pd(c), LawInternal::Static) => kept_if(c, m, &mut (), period, none, accept),
            (Law::Hsmc(c), LawInternal::Static) => kept_if(c, m, &mut (), period, none, accept),
            (Law::Asmc(c), LawInternal::Asmc(i)) => kept_if(c, m, i, period, AsmcInternal::is_finite, accept),
            (Law::StSmc(c), LawInternal::StSmc(w)) => kept_if(c, m, w, period, vector, accept),
            (Law::Lqi(c), LawInternal::Lqi(z)) => kept_if(c, m, z, period, vector, accept),
            (Law::Mpc(c), LawInternal::Mpc(i)) => kept_if(c, m, i, period, MpcInternal::is_finite, accept),
            (Law::Dpf(c), LawInternal::Dpf(i)) => kept_if(c, m, i, period, DelayInternal::is_finite, accept),
            _ => Err(wrong(self.kind())),
        }
    }
}

impl Controller for Law {
    type Internal = LawInternal;

    fn initial_internal(&self) -> LawInternal {
        match self {
            Law::Asmc(c) => LawInternal::Asmc(c.initial_internal()),
            Law::StSmc(c) => LawInternal::StSmc(c.initial_internal()),
            Law::Lqi(c) => LawInternal::Lqi(c.initial_internal()),
            Law::Mpc(c) => LawInternal::Mpc(c.initial_internal()),
            Law::Dpf(c) => LawInternal::Dpf(c.initial_internal()),
            Law::Smc(_) | Law::Pd(_) | Law::Hsmc(_) => LawInternal::Static,
        }
    }

    #[inline]
    fn output(&self, m: &Measurement, internal: &LawInternal) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Law::Smc(c), LawInternal::Static) => c.output(m, &()),
            (Law::Asmc(c), LawInternal::Asmc(i)) => c.output(m, i),
            (Law::Pd(c), LawInternal::Static) => c.output(m, &()),
            (Law::StSmc(c), LawInternal::StSmc(w)) => c.output(m, w),
            (Law::Lqi(c), LawInternal::Lqi(z)) => c.output(m, z),
            (Law::Hsmc(c), LawInternal::Static) => c.output(m, &()),
            (Law::Mpc(c), LawInternal::Mpc(i)) => c.output(m, i),
            (Law::Dpf(c), LawInternal::Dpf(i)) => c.output(m, i),
            _ => Err(wrong(self.kind())),
        }
    }

    #[inline]
    fn internal_rate(&self, m: &Measurement, internal: &LawInternal) -> Result<LawInternal, Error> {
        match (self, internal) {
            (Law::Smc(_) | Law::Pd(_) | Law::Hsmc(_), LawInternal::Static) => Ok(LawInternal::Static),
            (Law::Asmc(c), LawInternal::Asmc(i)) => c.internal_rate(m, i).map(LawInternal::Asmc),
            (Law::StSmc(c), LawInternal::StSmc(w)) => c.internal_rate(m, w).map(LawInternal::StSmc),
            (Law::Lqi(c), LawInternal::Lqi(z)) => c.internal_rate(m, z).map(LawInternal::Lqi),
            (Law::Mpc(c), LawInternal::Mpc(i)) => c.internal_rate(m, i).map(LawInternal::Mpc),
            (Law::Dpf(c), LawInternal::Dpf(i)) => c.internal_rate(m, i).map(LawInternal::Dpf),
            _ => Err(wrong(self.kind())),
        }
    }

    /// One match for the whole sample (the concrete law's output, rate and Euler step inlined
    /// together), not one per call.
    #[inline]
    fn sample(
        &self,
        m: &Measurement,
        internal: &mut LawInternal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Law::Smc(c), LawInternal::Static) => c.sample(m, &mut (), period, model),
            (Law::Asmc(c), LawInternal::Asmc(i)) => c.sample(m, i, period, model),
            (Law::Pd(c), LawInternal::Static) => c.sample(m, &mut (), period, model),
            (Law::StSmc(c), LawInternal::StSmc(w)) => c.sample(m, w, period, model),
            (Law::Lqi(c), LawInternal::Lqi(z)) => c.sample(m, z, period, model),
            (Law::Hsmc(c), LawInternal::Static) => c.sample(m, &mut (), period, model),
            (Law::Mpc(c), LawInternal::Mpc(i)) => c.sample(m, i, period, model),
            (Law::Dpf(c), LawInternal::Dpf(i)) => c.sample(m, i, period, model),
            _ => Err(wrong(self.kind())),
        }
    }

    fn model(&self) -> Option<&CraneParams> {
        match self {
            Law::Smc(c) => c.model(),
            Law::Asmc(c) => c.model(),
            Law::Pd(c) => c.model(),
            Law::StSmc(c) => c.model(),
            Law::Lqi(c) => c.model(),
            Law::Hsmc(c) => c.model(),
            Law::Mpc(c) => c.model(),
            Law::Dpf(c) => c.model(),
        }
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        match self {
            Law::Smc(c) => c.check_period(period),
            Law::Asmc(c) => c.check_period(period),
            Law::Pd(c) => c.check_period(period),
            Law::StSmc(c) => c.check_period(period),
            Law::Lqi(c) => c.check_period(period),
            Law::Hsmc(c) => c.check_period(period),
            Law::Mpc(c) => c.check_period(period),
            Law::Dpf(c) => c.check_period(period),
        }
    }

    #[inline]
    fn output_with_model(
        &self,
        m: &Measurement,
        internal: &LawInternal,
        model: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Law::Smc(c), LawInternal::Static) => c.output_with_model(m, &(), model),
            (Law::Asmc(c), LawInternal::Asmc(i)) => c.output_with_model(m, i, model),
            (Law::Pd(c), LawInternal::Static) => c.output_with_model(m, &(), model),
            (Law::StSmc(c), LawInternal::StSmc(w)) => c.output_with_model(m, w, model),
            _ => Err(wrong(self.kind())),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    #![allow(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )]
    use super::*;
    use crate::state::{ActuatedReference, State};
    use nalgebra::Vector3;

    /// A measurement off the reference on every axis, for the laws' tests.
    pub(crate) fn measurement() -> Measurement {
        Measurement {
            time: 0.3,
            state: State::new([0.1, -0.2, 9.5, 0.02, -0.03], [0.3, 0.1, -0.2, 0.05, 0.01]),
            reference: ActuatedReference {
                position: Vector3::new(0.5, 0.4, 9.0),
                velocity: Vector3::new(0.2, 0.1, 0.0),
                acceleration: Vector3::new(0.01, -0.02, 0.03),
            },
            ship: None,
        }
    }

    #[test]
    fn values_round_trip_every_preset_and_count_matches_the_table() {
        let model = CraneParams::default();
        for kind in LawKind::ALL {
            assert!(kind.value_count() <= MAX_VALUES);
            assert_eq!(LawKind::from_name(kind.name()), Some(kind));
            for preset in kind.presets() {
                let law = Law::preset(kind, preset, model).unwrap().unwrap();
                assert_eq!(law.kind(), kind);
                let values = law.values();
                let back = Law::from_values(kind, &values[..kind.value_count()], model).unwrap();
                assert_eq!(back, law, "{} {preset}", kind.name());
            }
        }
        assert!(Law::preset(LawKind::Asmc, "sea-state-4", model).is_none());
        assert_eq!(LawKind::from_name("tp-smc-sea-state-4"), None);
    }

    #[test]
    fn from_values_refuses_a_wrong_length_and_validates() {
        let model = CraneParams::default();
        assert_eq!(
            Law::from_values(LawKind::TpPd, &[1.0; 7], model),
            Err(Error::LengthMismatch {
                name: "the law's parameters",
                expected: 8,
                found: 7
            })
        );
        let mut v = Law::preset(LawKind::TpSmc, "paper", model)
            .unwrap()
            .unwrap()
            .values();
        v[0] = -1.0;
        assert!(matches!(
            Law::from_values(LawKind::TpSmc, &v[..9], model),
            Err(Error::InvalidParameter { name: "lambda", .. })
        ));
    }

    /// The enum's output and rate are the concrete law's, to the bit.
    #[test]
    fn the_enum_is_the_concrete_law() {
        let model = CraneParams::default();
        let m = measurement();
        for kind in LawKind::ALL {
            let law = Law::preset(kind, kind.presets()[0], model).unwrap().unwrap();
            let internal = law.initial_internal();
            if let (Law::Mpc(c), LawInternal::Mpc(i)) = (&law, internal) {
                // It runs only sampled: the enum's sample is the concrete law's.
                let (mut a, mut b) = (internal, i);
                let out = law.sample(&m, &mut a, 1e-3, None).unwrap();
                assert_eq!(out, c.sample(&m, &mut b, 1e-3, None).unwrap());
                assert_eq!(a, LawInternal::Mpc(b));
                continue;
            }
            if let (Law::Dpf(c), LawInternal::Dpf(i)) = (&law, internal) {
                let (mut a, mut b) = (internal, i);
                let out = law.sample(&m, &mut a, 1e-3, None).unwrap();
                assert_eq!(out, c.sample(&m, &mut b, 1e-3, None).unwrap());
                assert_eq!(a, LawInternal::Dpf(b));
                continue;
            }
            let out = law.output(&m, &internal).unwrap();
            let rate = law.internal_rate(&m, &internal).unwrap();
            match (&law, rate) {
                (Law::Smc(c), LawInternal::Static) => assert_eq!(out, c.output(&m, &()).unwrap()),
                (Law::Pd(c), LawInternal::Static) => assert_eq!(out, c.output(&m, &()).unwrap()),
                (Law::Hsmc(c), LawInternal::Static) => assert_eq!(out, c.output(&m, &()).unwrap()),
                (Law::Asmc(c), LawInternal::Asmc(r)) => {
                    let i = c.initial_internal();
                    assert_eq!(out, c.output(&m, &i).unwrap());
                    assert_eq!(r, c.internal_rate(&m, &i).unwrap());
                }
                (Law::StSmc(c), LawInternal::StSmc(r)) => {
                    let w = c.initial_internal();
                    assert_eq!(out, c.output(&m, &w).unwrap());
                    assert_eq!(r, c.internal_rate(&m, &w).unwrap());
                }
                (Law::Lqi(c), LawInternal::Lqi(r)) => {
                    let z = c.initial_internal();
                    assert_eq!(out, c.output(&m, &z).unwrap());
                    assert_eq!(r, c.internal_rate(&m, &z).unwrap());
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn another_laws_internal_state_is_refused() {
        let model = CraneParams::default();
        let asmc = Law::preset(LawKind::Asmc, "paper", model).unwrap().unwrap();
        let smc = Law::preset(LawKind::TpSmc, "paper", model).unwrap().unwrap();
        let m = measurement();
        assert_eq!(
            asmc.output(&m, &LawInternal::Static),
            Err(Error::WrongInternalState { law: "asmc" })
        );
        assert_eq!(
            smc.internal_rate(&m, &asmc.initial_internal()),
            Err(Error::WrongInternalState { law: "tp-smc" })
        );
    }
}
