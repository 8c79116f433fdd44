//! N plant RK4 steps on a moving ship (`benches/rk4_step.rs`, the source of the criterion
//! benchmark `rk4 step`), or with `floor` first N rounds of the floor kernel
//! (`benches/floor.rs`), for callgrind to count their instructions and flops:
//!
//! ```text
//! cargo build --release --example plant_flops
//! valgrind --tool=callgrind --dump-instr=yes target/release/examples/plant_flops 20000
//! ```
//!
//! `benches/run_all.py` runs it at two counts, counts the floating-point arithmetic executed
//! (`benches/flops.py`), checks that the floor kernel's is 14 a round, and compares the step's
//! time with the floor.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

#[path = "floor.rs"]
mod floor;
#[path = "rk4_step.rs"]
mod rk4_step;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kernel = args.get(1).is_some_and(|a| a == "floor");
    let n: u64 = args
        .get(if kernel { 2 } else { 1 })
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    if kernel {
        #[cfg(target_arch = "x86_64")]
        std::hint::black_box(floor::mixed_add_mul(
            n,
            std::hint::black_box(1.0),
            1.000_000_1,
            1e-9,
        ));
        return;
    }
    let step = rk4_step::MovingShipStep::new();
    for _ in 0..n {
        std::hint::black_box(step.step().unwrap());
    }
}
