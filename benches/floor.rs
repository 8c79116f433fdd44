//! The floating-point floor of this CPU: how many scalar double-precision additions and
//! multiplications it retires a nanosecond when nothing else is in the way.
//!
//! Fourteen independent chains, seven of `x = x * m` and seven of `x = x + a`, written in
//! assembly so that the compiler can neither pack them into vector instructions nor fuse them
//! (`mulsd` and `addsd` on fourteen xmm registers the allocator picks, m and a in two more).
//! Seven chains of each kind keep two pipes of each busy for a latency of up to 3.5 cycles; a
//! round is 14 flops and 14 arithmetic instructions (`benches/run_all.py` checks both by
//! callgrind). The model's step is compared with this rate (`benches/run_all.py`).

/// `rounds` rounds of the fourteen chains (14 flops a round); the chains' ends, so that nothing is dropped.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
pub fn mixed_add_mul(rounds: u64, start: f64, m: f64, a: f64) -> f64 {
    let mut x = [start; 14];
    if rounds == 0 {
        return start;
    }
    // SAFETY: the block reads and writes only the xmm registers it declares and the counter
    // it is given; no memory, no stack, flags clobbered as declared by default.
    unsafe {
        core::arch::asm!(
            "2:",
            "mulsd {x0}, {m}",
            "addsd {x1}, {a}",
            "mulsd {x2}, {m}",
            "addsd {x3}, {a}",
            "mulsd {x4}, {m}",
            "addsd {x5}, {a}",
            "mulsd {x6}, {m}",
            "addsd {x7}, {a}",
            "mulsd {x8}, {m}",
            "addsd {x9}, {a}",
            "mulsd {x10}, {m}",
            "addsd {x11}, {a}",
            "mulsd {x12}, {m}",
            "addsd {x13}, {a}",
            "dec {n}",
            "jnz 2b",
            n = inout(reg) rounds => _,
            m = in(xmm_reg) m,
            a = in(xmm_reg) a,
            x0 = inout(xmm_reg) x[0],
            x1 = inout(xmm_reg) x[1],
            x2 = inout(xmm_reg) x[2],
            x3 = inout(xmm_reg) x[3],
            x4 = inout(xmm_reg) x[4],
            x5 = inout(xmm_reg) x[5],
            x6 = inout(xmm_reg) x[6],
            x7 = inout(xmm_reg) x[7],
            x8 = inout(xmm_reg) x[8],
            x9 = inout(xmm_reg) x[9],
            x10 = inout(xmm_reg) x[10],
            x11 = inout(xmm_reg) x[11],
            x12 = inout(xmm_reg) x[12],
            x13 = inout(xmm_reg) x[13],
            options(nomem, nostack),
        );
    }
    x.iter().sum()
}
