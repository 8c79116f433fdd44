//! Firmware-style use of the core: no std, no allocator, a panic handler of our own.
#![no_std]

use core::panic::PanicInfo;
use nalgebra::Vector3;
use offshore_crane_core::open_loop::{integrate_forces, Disturbances};
use offshore_crane_core::{CraneParams, State};

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

/// Ten 1 ms steps of a swinging load held by its hoist; returns the final lateral sway, or
/// NaN if the core reported an error. Everything lives on the stack.
#[no_mangle]
pub extern "C" fn offshore_crane_swing(initial_sway: f64) -> f64 {
    let params = CraneParams::PAPER;
    let start = State::new([0.0, 0.0, 10.0, initial_sway, 0.0], [0.0; 5]);
    let hold = Vector3::new(0.0, 0.0, -params.payload_mass() * params.gravity());
    let forces = [hold; 10];
    let mut out = [start; 11];
    match integrate_forces(&params, 1e-3, 0.0, &start, &forces, &mut Disturbances::none(), &mut out) {
        Ok(()) => out.last().map_or(f64::NAN, |s| s.q[3]),
        Err(_) => f64::NAN,
    }
}
