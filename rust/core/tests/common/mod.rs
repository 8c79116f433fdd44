//! What the core's tests and benches share: the Fig. 5 move and a moving ship. Included with
//! `#[path]` (benches/firmware_jitter.rs) or `mod common;` (the tests).
#![allow(dead_code, clippy::unwrap_used)]

use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::ShipMotion;

/// The Fig. 5 move, (0, 0, 10) to (5, 10, 8) in 15 s, shaped by a ZVD-like 1/4, 1/2, 1/4 at
/// 0, 3 and 6 s.
pub fn fig5_plan() -> ShapedQuintic {
    ShapedQuintic::new(
        [0.0, 0.0, 10.0],
        [5.0, 10.0, 8.0],
        15.0,
        0.0,
        &[0.25, 0.5, 0.25],
        &[0.0, 3.0, 6.0],
        [true; 3],
    )
    .unwrap()
}

/// A ship heaving 0.2 m, rolling 8 mrad and pitching 12 mrad at three frequencies (rad/s),
/// with the exact derivatives.
pub fn rolling_ship(t: f64) -> ShipMotion {
    let (w1, w2, w3) = (0.84, 0.52, 1.05);
    let (z, phi, psi) = (0.2, 0.008, 0.012);
    ShipMotion::from_array([
        z * (w1 * t).sin(),
        z * w1 * (w1 * t).cos(),
        -z * w1 * w1 * (w1 * t).sin(),
        phi * (w2 * t).sin(),
        phi * w2 * (w2 * t).cos(),
        -phi * w2 * w2 * (w2 * t).sin(),
        psi * (w3 * t).cos(),
        -psi * w3 * (w3 * t).sin(),
        -psi * w3 * w3 * (w3 * t).cos(),
    ])
}
