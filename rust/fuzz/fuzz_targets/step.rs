//! A closed-loop run and an open-loop integration from arbitrary numbers: they may return any
//! error, but must not panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{run_closed_loop, ClosedLoopConfig, ControlTiming, Sample};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::open_loop::{integrate_forces, Disturbances};
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, ReferenceSource, ShipMotion, ShipSource, Signal, State};

mod bytes;

fuzz_target!(|data: &[u8]| {
    let mut f = bytes::Floats(data);
    let [mt, mp, h, g] = f.array::<4>();
    let Ok(params) = CraneParams::new(mt, mp, h, g) else {
        return;
    };
    let state = State::new(f.array(), f.array());
    let ship = ShipMotion::from_array(f.array());
    let (dt, t0) = (f.next(), f.next());
    let force = Vector3::from(f.array::<3>());
    let mut d = Disturbances {
        ship: ShipSource::Sampled(Signal::Constant(ship)),
        payload_force: PayloadForce {
            sampled: Signal::Constant(force),
            parts: &mut [],
        },
    };
    let mut out = [state; 9];
    let _ = integrate_forces(&params, dt, t0, &state, &[force; 8], &mut d, &mut out);
    let reference = ReferenceSource::Sampled(Signal::Constant(Default::default()));
    let mut samples = [Sample::default(); 9];
    for timing in [ControlTiming::Sampled { every: 1 }, ControlTiming::Continuous] {
        let config = ClosedLoopConfig {
            dt,
            t0,
            timing,
            motion_reference_unit: true,
        };
        if let Ok(smc) = TrajectorySlidingMode::new(SlidingModeGains::PAPER, params) {
            let _ = run_closed_loop(&params, &smc, &config, &state, &reference, &mut d, &mut samples);
        }
        if let Ok(asmc) = AdaptiveSlidingMode::new(
            SlidingModeGains::PAPER.surface,
            AdaptiveGainLaw::PAPER,
            0.01,
            params,
        ) {
            let _ = run_closed_loop(&params, &asmc, &config, &state, &reference, &mut d, &mut samples);
        }
    }
});
