//! The run descriptions' signals from arbitrary numbers: wave components, shaped quintics,
//! force parts and metrics specs may be refused, but nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::Sample;
use offshore_crane_core::metrics::{MetricsAccumulator, MetricsSpec};
use offshore_crane_core::signal::force::{ForcePart, PulseShape};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::ReferenceSource;

mod bytes;

fuzz_target!(|data: &[u8]| {
    let mut f = bytes::Floats(data);
    let n = (f.next().abs() as usize).min(8);
    let comps: Vec<Harmonic<3>> = (0..n)
        .map(|_| Harmonic {
            omega: f.next(),
            weight: [f.array(), f.array(), f.array()],
        })
        .collect();
    let times: [f64; 6] = f.array();
    if let Ok(sum) = HarmonicSum::new(&comps) {
        let mut store = vec![PhasorSlot::EMPTY; comps.len()];
        let mut state = CursorState::EMPTY;
        if let Ok(mut c) = HarmonicCursor::new(sum, &mut store, &mut state) {
            for t in times {
                let _ = c.at(t);
            }
        }
    }
    let k = (f.next().abs() as usize).min(20);
    let amplitudes: Vec<f64> = (0..k).map(|_| f.next()).collect();
    let delays: Vec<f64> = (0..k).map(|_| f.next()).collect();
    let (start, target, duration) = (f.array(), f.array(), f.next());
    let shaped = ShapedQuintic::new(
        start,
        target,
        duration,
        f.next(),
        &amplitudes,
        &delays,
        [true, false, true],
    );
    if let Ok(q) = shaped {
        for t in times {
            let _ = q.at(t);
        }
        let spec = MetricsSpec {
            target,
            arrival_time: q.end_time(),
            move_start_time: f.next(),
            position_tolerance: f.next(),
            sway_tolerance: f.next(),
        };
        if let Ok(mut m) = MetricsAccumulator::new(spec, ReferenceSource::Shaped(q), f.next(), f.next()) {
            for (i, t) in times.iter().enumerate() {
                let _ = m.add(i, *t, &Sample::default());
            }
            let _ = m.finish(true);
        }
    }
    let series_t: [f64; 3] = f.array();
    let series_f = [
        Vector3::from(f.array::<3>()),
        Vector3::zeros(),
        Vector3::from(f.array::<3>()),
    ];
    let mut parts = [
        ForcePart::Pulse {
            time: f.next(),
            duration: f.next(),
            force: Vector3::from(f.array::<3>()),
            shape: PulseShape::HalfSine,
        },
        ForcePart::Step {
            time: f.next(),
            force: Vector3::from(f.array::<3>()),
        },
        ForcePart::Series {
            times: &series_t,
            forces: &series_f,
        },
    ];
    for p in parts.iter_mut() {
        if p.check(times[0], times[1]).is_ok() {
            for t in times {
                let _ = p.at(t);
            }
        }
    }
});
