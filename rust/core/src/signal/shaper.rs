//! The input shapers of `docs/trajectory.md` (ZV, ZVD, ZVDD, EI), computed as the Python
//! planner (`offshore_crane.trajectory.shaper`) computes them, operation for operation, so that
//! firmware that plans its own move gets the same impulses to the bit.
//!
//! With the damped period `T_d = 2 pi / (omega sqrt(1 - zeta^2))` and
//! `K = exp(-zeta pi / sqrt(1 - zeta^2))`:
//!
//! ```text
//! ZV    [1, K] / (1 + K)                              at [0, T_d/2]
//! ZVD   [1, 2K, K^2] / (1 + K)^2                      at [0, T_d/2, T_d]          (eqs. 17-18)
//! ZVDD  [1, 3K, 3K^2, K^3] / (1 + K)^3                at [0, T_d/2, T_d, 3T_d/2]
//! EI    [(1+V)/4, K (1-V)/2, K^2 (1+V)/4], normalised  at [0, T_d/2, T_d]
//! ```

use crate::error::Error;
use crate::math::exp;
use core::f64::consts::PI;

/// Which shaper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaperKind {
    /// One unit impulse at 0 (the move unshaped).
    None,
    /// Zero vibration.
    Zv,
    /// Zero vibration and derivative (the paper's).
    Zvd,
    /// Zero vibration, derivative and second derivative.
    Zvdd,
    /// Extra-insensitive (Singhose, Seering and Singer 1994) for a tolerance V.
    Ei,
}

impl ShaperKind {
    /// The kind of a name: `"none"`, `"zv"`, `"zvd"`, `"zvdd"` or `"ei"`.
    pub fn from_name(name: &str) -> Option<ShaperKind> {
        Some(match name {
            "none" => ShaperKind::None,
            "zv" => ShaperKind::Zv,
            "zvd" => ShaperKind::Zvd,
            "zvdd" => ShaperKind::Zvdd,
            "ei" => ShaperKind::Ei,
            _ => return None,
        })
    }
}

/// A shaper's impulses: the first `count` of `amplitudes` (summing to 1) and `times` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impulses {
    /// Amplitudes.
    pub amplitudes: [f64; 4],
    /// Times, s.
    pub times: [f64; 4],
    /// How many are used (1 to 4).
    pub count: usize,
}

/// The impulses of shaper `kind` for a mode of natural frequency `omega` (rad/s, > 0) and
/// damping ratio `zeta` (in [0, 1)); `tolerance` is EI's V (in (0, 1); the others ignore it).
pub fn shaper(kind: ShaperKind, omega: f64, zeta: f64, tolerance: f64) -> Result<Impulses, Error> {
    let unit = Impulses {
        amplitudes: [1.0, 0.0, 0.0, 0.0],
        times: [0.0; 4],
        count: 1,
    };
    if kind == ShaperKind::None {
        return Ok(unit);
    }
    if !(omega.is_finite() && omega > 0.0) {
        return Err(Error::InvalidParameter {
            name: "natural frequency omega",
            value: omega,
            allowed: "must be finite and > 0 rad/s",
        });
    }
    if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
        return Err(Error::InvalidParameter {
            name: "damping_ratio",
            value: zeta,
            allowed: "must be in [0, 1)",
        });
    }
    let root = libm::sqrt(1.0 - zeta * zeta);
    let period = 2.0 * PI / (omega * root);
    let k = exp(-zeta * PI / root);
    let half = period / 2.0;
    Ok(match kind {
        ShaperKind::None => unit,
        ShaperKind::Zv => {
            let d = 1.0 + k;
            Impulses {
                amplitudes: [1.0 / d, k / d, 0.0, 0.0],
                times: [0.0, half, 0.0, 0.0],
                count: 2,
            }
        }
        ShaperKind::Zvd => {
            let d = (1.0 + k) * (1.0 + k);
            Impulses {
                amplitudes: [1.0 / d, 2.0 * k / d, k * k / d, 0.0],
                times: [0.0, half, period, 0.0],
                count: 3,
            }
        }
        ShaperKind::Zvdd => {
            let d = (1.0 + k) * (1.0 + k) * (1.0 + k);
            Impulses {
                amplitudes: [1.0 / d, 3.0 * k / d, 3.0 * (k * k) / d, k * k * k / d],
                times: [0.0, half, period, 1.5 * period],
                count: 4,
            }
        }
        ShaperKind::Ei => {
            if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
                return Err(Error::InvalidParameter {
                    name: "tolerance",
                    value: tolerance,
                    allowed: "must be in (0, 1)",
                });
            }
            let a = [
                (1.0 + tolerance) / 4.0,
                k * (1.0 - tolerance) / 2.0,
                (k * k) * (1.0 + tolerance) / 4.0,
            ];
            let [a0, a1, a2] = a;
            let sum = (a0 + a1) + a2;
            Impulses {
                amplitudes: [a0 / sum, a1 / sum, a2 / sum, 0.0],
                times: [0.0, half, period, 0.0],
                count: 3,
            }
        }
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn every_shaper_sums_to_one_and_zvd_is_eq_17() {
        for kind in [ShaperKind::Zv, ShaperKind::Zvd, ShaperKind::Zvdd, ShaperKind::Ei] {
            let s = shaper(kind, 1.0, 0.05, 0.05).unwrap();
            let sum: f64 = s.amplitudes[..s.count].iter().sum();
            assert!((sum - 1.0).abs() < 1e-15, "{kind:?}: {sum}");
        }
        // Undamped ZVD: 1/4, 1/2, 1/4 at 0, T/2, T.
        let s = shaper(ShaperKind::Zvd, 2.0, 0.0, 0.0).unwrap();
        assert_eq!(s.amplitudes, [0.25, 0.5, 0.25, 0.0]);
        assert_eq!(s.times[..3], [0.0, PI / 2.0, PI]);
        assert!(shaper(ShaperKind::Zv, 0.0, 0.0, 0.0).is_err());
        assert!(shaper(ShaperKind::Zv, 1.0, 1.0, 0.0).is_err());
        assert!(shaper(ShaperKind::Ei, 1.0, 0.0, 1.0).is_err());
    }
}
