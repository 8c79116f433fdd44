//! Properties over random inputs (proptest): M is symmetric positive definite and the
//! structured solve equals a general LU solve over the valid domain; no input, finite or not,
//! makes a public function panic; every error names its quantity.
//!
//! The budget is bounded (proptest's default, 256 cases per property) so that CI stays
//! fast; raise it locally with `PROPTEST_CASES=100000 cargo test -p offshore-crane-core --test
//! properties --release`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use nalgebra::{Vector3, Vector5};
use offshore_crane_core::closed_loop::{run_closed_loop, ClosedLoopConfig, ControlTiming, Sample};
use offshore_crane_core::control::{SlidingModeGains, TrajectorySlidingMode};
use offshore_crane_core::metrics::{MetricsAccumulator, MetricsSpec};
use offshore_crane_core::model::{self, EquationsOfMotion};
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::signal::force::{ForcePart, PulseShape};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipMotion, ShipSource, Signal, State};
use proptest::prelude::*;

/// Any f64, with NaN, infinities, zeros, subnormals and huge values well represented.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        1 => proptest::num::f64::ANY,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e308),
        1 => Just(5e-324),
    ]
}

/// The quantity an error names: every variant has one, and its message contains it.
fn named(e: &Error) -> bool {
    let name = match e {
        Error::InvalidParameter { name, .. }
        | Error::NonFiniteInput { name, .. }
        | Error::SingularState { name, .. }
        | Error::NotPositiveDefinite { name }
        | Error::NonFiniteResult { name }
        | Error::LengthMismatch { name, .. } => *name,
        Error::WrongInternalState { law } => law,
        Error::Unsupported { name, .. } => name,
        Error::Diverged(_) => "diverged",
    };
    !name.is_empty() && e.to_string().contains(name)
}

fn valid_state() -> impl Strategy<Value = (State, ShipMotion)> {
    (
        prop::array::uniform5(-1.0..1.0f64),
        prop::array::uniform5(-2.0..2.0f64),
        prop::array::uniform9(-0.5..0.5f64),
        -10.0..10.0f64,
        -10.0..10.0f64,
        0.5..30.0f64,
        -1.2..1.2f64,
        -1.2..1.2f64,
    )
        .prop_map(|(_, qd, ship, x, y, l, d, t)| {
            (State::new([x, y, l, d, t], qd), ShipMotion::from_array(ship))
        })
}

proptest! {
    #[test]
    fn mass_matrix_is_spd_and_the_structured_solve_equals_lu((state, ship) in valid_state(), rhs in prop::array::uniform5(-1e5..1e5f64)) {
        let p = CraneParams::PAPER;
        let eom = EquationsOfMotion::new(&p, &state, &ship).unwrap();
        let m = eom.mass();
        prop_assert!((m - m.transpose()).amax() <= 1e-12 * m.amax());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {eig}");
        let b = Vector5::from(rhs);
        let fast = eom.solve(&b).unwrap();
        let lu = m.lu().solve(&b).unwrap();
        let gap = (fast - lu).amax() / lu.amax().max(1e-300);
        if std::env::var_os("PRINT_SOLVE_GAP").is_some() {
            println!("solve gap {gap:e}");
        }
        // Measured at most 1.1e-14 relative over 20 000 cases: about ten times that.
        prop_assert!(gap <= 1e-13, "{fast} vs {lu}: relative gap {gap:e}");
    }

    #[test]
    fn the_model_never_panics_and_names_its_errors(
        q in prop::array::uniform5(any_f64()),
        qd in prop::array::uniform5(any_f64()),
        ship in prop::array::uniform9(any_f64()),
        u in prop::array::uniform3(any_f64()),
        f in prop::array::uniform3(any_f64()),
    ) {
        let p = CraneParams::PAPER;
        let (state, ship) = (State::new(q, qd), ShipMotion::from_array(ship));
        let results = [
            model::accelerations(&p, &state, &Vector3::from(u), &ship, &Vector3::from(f)).map(|_| ()),
            model::energy(&p, &state, &ship).map(|_| ()),
            model::payload_motion(&p, &state, &ship).map(|_| ()),
            EquationsOfMotion::new(&p, &state, &ship).and_then(|e| e.solve(&Vector5::from(qd))).map(|_| ()),
        ];
        for r in results {
            if let Err(e) = r {
                prop_assert!(named(&e), "{e:?} does not name its quantity: {e}");
            }
        }
    }

    #[test]
    fn generators_never_panic_and_name_their_errors(
        omegas in prop::collection::vec(any_f64(), 0..6),
        weight in any_f64(),
        times in prop::collection::vec(any_f64(), 1..8),
        start in prop::array::uniform3(any_f64()),
        target in prop::array::uniform3(any_f64()),
        duration in any_f64(),
        impulses in prop::collection::vec((any_f64(), any_f64()), 0..5),
        pulse in (any_f64(), any_f64(), prop::array::uniform3(any_f64())),
    ) {
        let comps: Vec<Harmonic<3>> = omegas.iter().map(|&omega| Harmonic { omega, weight: [[weight, 0.0]; 3] }).collect();
        match HarmonicSum::new(&comps) {
            Ok(sum) => {
                let mut store = vec![PhasorSlot::EMPTY; comps.len()];
                let mut state = CursorState::EMPTY;
                let mut cursor = HarmonicCursor::new(sum, &mut store, &mut state).unwrap();
                for &t in &times {
                    match cursor.at(t) {
                        // An accepted sum's values are finite (its scale is bounded).
                        Ok(v) => prop_assert!(v.iter().flatten().all(|x| x.is_finite()), "{v:?}"),
                        Err(e) => prop_assert!(named(&e), "{e}"),
                    }
                }
            }
            Err(e) => prop_assert!(named(&e), "{e}"),
        }
        let (a, t): (Vec<f64>, Vec<f64>) = impulses.into_iter().unzip();
        match ShapedQuintic::new(start, target, duration, 0.0, &a, &t, [true, false, true]) {
            Ok(q) => {
                for &ti in &times {
                    let _ = q.at(ti);
                }
            }
            Err(e) => prop_assert!(named(&e), "{e}"),
        }
        let mut part = ForcePart::Pulse { time: pulse.0, duration: pulse.1, force: Vector3::from(pulse.2), shape: PulseShape::HalfSine };
        match part.check(0.0, 1.0) {
            Ok(()) => {
                for &ti in &times {
                    let _ = part.at(ti);
                }
            }
            Err(e) => prop_assert!(named(&e), "{e}"),
        }
        let spec = MetricsSpec { target, arrival_time: duration, move_start_time: 0.0, position_tolerance: weight, sway_tolerance: 0.01 };
        if let Err(e) = MetricsAccumulator::new(spec, ReferenceSource::Sampled(Signal::Constant(Default::default())), 0.0, 1e-3) {
            prop_assert!(named(&e), "{e}");
        }
    }

    #[test]
    fn a_closed_loop_run_never_panics_whatever_it_is_given(
        q in prop::array::uniform5(any_f64()),
        ship in prop::array::uniform9(any_f64()),
        dt in any_f64(),
        t0 in any_f64(),
        every in 0usize..3,
        force in prop::array::uniform3(any_f64()),
    ) {
        let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, CraneParams::PAPER).unwrap();
        let config = ClosedLoopConfig { dt, t0, timing: ControlTiming::Sampled { every }, motion_reference_unit: true };
        let mut parts = [ForcePart::Step { time: 0.0, force: Vector3::from(force) }];
        let mut d = Disturbances {
            ship: ShipSource::Sampled(Signal::Constant(ShipMotion::from_array(ship))),
            payload_force: PayloadForce { sampled: Signal::Constant(Vector3::zeros()), parts: &mut parts },
        };
        let mut out = [Sample::default(); 21];
        let reference = ReferenceSource::Sampled(Signal::Constant(Default::default()));
        if let Err(e) = run_closed_loop(&CraneParams::PAPER, &smc, &config, &State::new(q, [0.0; 5]), &reference, &mut d, &mut out) {
            prop_assert!(named(&e), "{e}");
        }
    }
}
