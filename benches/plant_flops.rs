//! N plant RK4 steps on a moving ship (`benches/rk4_step.rs`, the criterion benchmark
//! `rk4 step`), for callgrind to count their instructions and flops:
//!
//! ```text
//! cargo build --release --example plant_flops
//! valgrind --tool=callgrind --dump-instr=yes target/release/examples/plant_flops 20000
//! ```
//!
//! `benches/run_all.py` runs it at two step counts, sums the executed instructions that are
//! floating-point arithmetic (from `objdump`'s disassembly), and compares the step's time with
//! the floor of `benches/floor.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

#[path = "rk4_step.rs"]
mod rk4_step;

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let step = rk4_step::MovingShipStep::new();
    for _ in 0..steps {
        std::hint::black_box(step.step().unwrap());
    }
}
