//! Issue 22's four-lane kernel, measured before it is built: what four runs in the lanes of one
//! AVX register gain over the same four runs one after the other, on the plant's RK4 step.
//!
//! ```text
//! cargo run --release --example lanes_feasibility [steps]
//! ```
//!
//! The plant's step (`deriv` below: the core's equations of motion in still water through a
//! general rail frame, its Schur-complement solve and the sine-cosine kernel of `math.rs`,
//! without the core's checks) is written once, generic over a lane type, and run three ways in
//! interleaved rounds: four scalar runs in turn (`f64`), four runs in `[f64; 4]` arrays left to
//! the compiler's vectorizer, and four runs in one `__m256d` through AVX intrinsics (chosen at
//! run time). The core's own `disturbance::advance` runs beside them, four runs in turn, to show
//! that the generic scalar step stands for the core's. Each way's four results are checked equal
//! bit for bit to the scalar's: the lanes do the same operations in the same order, and Rust
//! never contracts a multiply and an add into one fused instruction.
//!
//! This is a measurement for the design, not the kernel: the kernel must carry the core's own
//! model, laws, sea and checks over the lanes (benches/README.md, "Four runs a core").
#![allow(clippy::indexing_slicing)]

use core::ops::{Add, Div, Mul, Neg, Sub};
use offshore_crane_core::disturbance::{advance, StageInputs};
use offshore_crane_core::{CraneParams, State};
use std::time::Instant;

/// What the generic step needs of a lane type: arithmetic and a broadcast constant.
trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    fn splat(x: f64) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
}

/// Four lanes as an array, each operation written per element (the vectorizer's case).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Array4([f64; 4]);

macro_rules! array_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for Array4 {
            type Output = Array4;
            #[inline(always)]
            fn $f(self, b: Array4) -> Array4 {
                let (a, b) = (self.0, b.0);
                Array4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
array_op!(Add, add, +);
array_op!(Sub, sub, -);
array_op!(Mul, mul, *);
array_op!(Div, div, /);

impl Neg for Array4 {
    type Output = Array4;
    #[inline(always)]
    fn neg(self) -> Array4 {
        Array4(self.0.map(|x| -x))
    }
}

impl Lane for Array4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Array4([x; 4])
    }
}

/// libm's sine and cosine kernels on |x| <= pi/4, as `math::sin_cos` writes them.
#[inline(always)]
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
fn sin_cos<T: Lane>(x: T) -> (T, T) {
    let c = T::splat;
    let z = x * x;
    let w = z * z;
    let r = c(8.33333333332248946124e-03)
        + z * (c(-1.98412698298579493134e-04) + z * c(2.75573137070700676789e-06))
        + z * w * (c(-2.50507602534068634195e-08) + z * c(1.58969099521155010221e-10));
    let v = z * x;
    let sin = x + v * (c(-1.66666666666666324348e-01) + z * r);
    let r = z
        * (c(4.16666666666666019037e-02)
            + z * (c(-1.38888888888741095749e-03) + z * c(2.48015872894767294178e-05)))
        + w * w
            * (c(-2.75573143513906633035e-07)
                + z * (c(2.08757232129817482790e-09) + z * c(-1.13596475577881948265e-11)));
    let hz = c(0.5) * z;
    let one_minus = c(1.0) - hz;
    let cos = one_minus + (((c(1.0) - one_minus) - hz) + (z * r - x * c(0.0)));
    (sin, cos)
}

#[derive(Clone, Copy)]
struct V3<T>(T, T, T);

impl<T: Lane> V3<T> {
    #[inline(always)]
    fn dot(self, o: V3<T>) -> T {
        self.0 * o.0 + self.1 * o.1 + self.2 * o.2
    }
    #[inline(always)]
    fn scaled(self, k: T) -> V3<T> {
        V3(self.0 * k, self.1 * k, self.2 * k)
    }
    #[inline(always)]
    fn plus(self, o: V3<T>) -> V3<T> {
        V3(self.0 + o.0, self.1 + o.1, self.2 + o.2)
    }
}

/// The rail frame: axes, apparent gravity, transport and Coriolis terms (kinematics.rs).
#[derive(Clone, Copy)]
struct Rail<T> {
    c1: V3<T>,
    c2: V3<T>,
    gravity: V3<T>,
    transport_x: V3<T>,
    transport_y: V3<T>,
    coriolis_x: V3<T>,
    coriolis_y: V3<T>,
}

#[derive(Clone, Copy)]
struct Plant<T> {
    q: [T; 5],
    qd: [T; 5],
}

/// `(n . v, n_delta . v, n_theta . v)`, as `RopeGeometry::project`.
#[inline(always)]
fn project<T: Lane>([sd, cd, st, ct]: [T; 4], v: V3<T>) -> (T, T, T) {
    let radial = sd * v.0 + cd * v.2;
    (
        -ct * radial + st * v.1,
        ct * (sd * v.2 - cd * v.0),
        st * radial + ct * v.1,
    )
}

/// The state's derivative: `EquationsOfMotion::on_rail` and `accelerations` without checks.
#[inline(always)]
fn deriv<T: Lane>(masses: (f64, f64), rail: &Rail<T>, s: &Plant<T>, u: [T; 3]) -> Plant<T> {
    let [x, y, l, delta, theta] = s.q;
    let [dx, dy, dl, ddelta, dtheta] = s.qd;
    let ((sd, cd), (st, ct)) = (sin_cos(delta), sin_cos(theta));
    let rope = [sd, cd, st, ct];
    let (m_t, m_p) = (T::splat(masses.0), T::splat(masses.1));
    let (c1_n, c1_nd, c1_nt) = project(rope, rail.c1);
    let (c2_n, c2_nd, c2_nt) = project(rope, rail.c2);
    let m55 = m_p * l * l;
    let mpl = m_p * l;
    let a_t = rail
        .gravity
        .plus(rail.transport_x.scaled(x))
        .plus(rail.transport_y.scaled(y))
        .plus(rail.coriolis_x.scaled(dx))
        .plus(rail.coriolis_y.scaled(dy));
    let rate = V3(
        -ct * cd * ddelta + st * sd * dtheta,
        ct * dtheta,
        ct * sd * ddelta + st * cd * dtheta,
    );
    let speed2 = ddelta * ddelta + dtheta * dtheta;
    let cross = T::splat(2.0) * ddelta * dtheta;
    let curvature = V3(
        ct * sd * speed2 + st * cd * cross,
        -st * dtheta * dtheta,
        ct * cd * speed2 - st * sd * cross,
    );
    let f_l = a_t
        .plus(rate.scaled(T::splat(2.0) * dl).plus(curvature.scaled(l)))
        .scaled(m_p);
    let f_both = a_t.scaled(m_t).plus(f_l);
    let (fl_n, fl_nd, fl_nt) = project(rope, f_l);
    let (m11, m13, m23, m33) = (m_t + m_p, m_p * c1_n, m_p * c2_n, m_p);
    let (m14, m15, m24, m25) = (mpl * c1_nd, mpl * c1_nt, mpl * c2_nd, mpl * c2_nt);
    let m44 = m55 * ct * ct;
    let r = [
        u[0] - rail.c1.dot(f_both),
        u[1] - rail.c2.dot(f_both),
        u[2] - fl_n,
        -(l * fl_nd),
        -(l * fl_nt),
    ];
    // The Schur complement of the sway block and the adjugate solve (model.rs).
    let (inv4, inv5) = (T::splat(1.0) / m44, T::splat(1.0) / m55);
    let (k14, k15, k24, k25) = (m14 * inv4, m15 * inv5, m24 * inv4, m25 * inv5);
    let a = m11 - (k14 * m14 + k15 * m15);
    let b = -(k14 * m24 + k15 * m25);
    let d = m11 - (k24 * m24 + k25 * m25);
    let (c, e, f) = (m13, m23, m33);
    let reduced = [
        r[0] - k14 * r[3] - k15 * r[4],
        r[1] - k24 * r[3] - k25 * r[4],
        r[2],
    ];
    let (c11, c12, c13) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c22, c23, c33) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let inv_det = T::splat(1.0) / (a * c11 + b * c12 + c * c13);
    let [r1, r2, r3] = reduced;
    let qdd_x = (c11 * r1 + c12 * r2 + c13 * r3) * inv_det;
    let qdd_y = (c12 * r1 + c22 * r2 + c23 * r3) * inv_det;
    let qdd_l = (c13 * r1 + c23 * r2 + c33 * r3) * inv_det;
    let qdd4 = (r[3] - m14 * qdd_x - m24 * qdd_y) * inv4;
    let qdd5 = (r[4] - m15 * qdd_x - m25 * qdd_y) * inv5;
    Plant {
        q: s.qd,
        qd: [qdd_x, qdd_y, qdd_l, qdd4, qdd5],
    }
}

#[inline(always)]
fn add_scaled<T: Lane>(y: &Plant<T>, k: &Plant<T>, h: T) -> Plant<T> {
    Plant {
        q: core::array::from_fn(|i| y.q[i] + k.q[i] * h),
        qd: core::array::from_fn(|i| y.qd[i] + k.qd[i] * h),
    }
}

/// One RK4 step, as `integrate::rk4_step` orders it.
#[inline(always)]
fn rk4<T: Lane>(dt: f64, masses: (f64, f64), rail: &Rail<T>, y: &Plant<T>, u: [T; 3]) -> Plant<T> {
    let half = T::splat(0.5 * dt);
    let k1 = deriv(masses, rail, y, u);
    let k2 = deriv(masses, rail, &add_scaled(y, &k1, half), u);
    let k3 = deriv(masses, rail, &add_scaled(y, &k2, half), u);
    let k4 = deriv(masses, rail, &add_scaled(y, &k3, T::splat(dt)), u);
    let sixth = T::splat(dt / 6.0);
    let two = T::splat(2.0) * sixth;
    add_scaled(
        &add_scaled(&add_scaled(&add_scaled(y, &k1, sixth), &k2, two), &k3, two),
        &k4,
        sixth,
    )
}

/// A slightly tilted, turning ship's frame (every term non-zero, as in a sea).
fn rail<T: Lane>() -> Rail<T> {
    let v = |a: f64, b: f64, c: f64| V3(T::splat(a), T::splat(b), T::splat(c));
    Rail {
        c1: v(0.9998, 0.01, -0.02),
        c2: v(-0.01, 0.9995, 0.03),
        gravity: v(0.01, -0.02, 9.81),
        transport_x: v(0.001, 0.002, -0.001),
        transport_y: v(0.002, -0.001, 0.001),
        coriolis_x: v(0.0, 0.01, 0.02),
        coriolis_y: v(-0.01, 0.0, 0.01),
    }
}

/// The four runs' initial sway and their held forces (the forces hold the payload near
/// equilibrium, so that the runs stay finite over millions of steps).
const SWAY: [f64; 4] = [0.0, 0.01, 0.02, 0.03];
const FORCE: [f64; 3] = [20.0, -10.0, -19_620.0];

fn masses() -> (f64, f64) {
    let p = CraneParams::PAPER;
    (p.trolley_mass(), p.payload_mass())
}

/// The four runs one after the other; each run's final sway.
#[inline(never)]
fn scalar(steps: usize) -> [f64; 4] {
    let (rail, m) = (rail::<f64>(), masses());
    SWAY.map(|sway| {
        let mut y = Plant {
            q: [0.0, 0.0, 10.0, sway, 0.02],
            qd: [0.0; 5],
        };
        for _ in 0..steps {
            y = rk4(1e-3, m, &rail, &y, FORCE);
        }
        y.q[3]
    })
}

/// The four runs in `[f64; 4]` lanes.
#[inline(never)]
fn arrays(steps: usize) -> [f64; 4] {
    let (rail, m) = (rail::<Array4>(), masses());
    let s = Array4::splat;
    let mut y = Plant {
        q: [s(0.0), s(0.0), s(10.0), Array4(SWAY), s(0.02)],
        qd: [s(0.0); 5],
    };
    let u = FORCE.map(s);
    for _ in 0..steps {
        y = rk4(1e-3, m, &rail, &y, u);
    }
    y.q[3].0
}

/// The core's own plant step (`disturbance::advance`, still water), four runs in turn.
#[inline(never)]
fn core_steps(steps: usize) -> [f64; 4] {
    let p = CraneParams::PAPER;
    let still = StageInputs::still(&p);
    let u = nalgebra::Vector3::from(FORCE);
    SWAY.map(|sway| {
        let mut y = State::at_rest([0.0, 0.0, 10.0, sway, 0.02]);
        for _ in 0..steps {
            match advance(&p, 1e-3, &y, &u, [&still; 3]) {
                Ok(next) => y = next,
                Err(_) => return f64::NAN,
            }
        }
        y.q[3]
    })
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx {
    //! Four lanes in one `__m256d`. Every function here is reached only through [`runs`],
    //! which is called only when the CPU has AVX (`is_x86_feature_detected!`): that is the
    //! whole safety argument of the `unsafe` blocks.
    use super::{masses, rail, rk4, Lane, Plant, FORCE, SWAY};
    use core::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_div_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd,
        _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    use core::ops::{Add, Div, Mul, Neg, Sub};

    #[derive(Clone, Copy)]
    pub struct Avx4(__m256d);

    macro_rules! avx_op {
        ($trait:ident, $f:ident, $intrinsic:ident) => {
            impl $trait for Avx4 {
                type Output = Avx4;
                #[inline(always)]
                fn $f(self, b: Avx4) -> Avx4 {
                    // SAFETY: AVX is present (module docs).
                    Avx4(unsafe { $intrinsic(self.0, b.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);
    avx_op!(Div, div, _mm256_div_pd);

    impl Neg for Avx4 {
        type Output = Avx4;
        #[inline(always)]
        fn neg(self) -> Avx4 {
            // SAFETY: AVX is present (module docs). -x flips the sign bit, as f64's negation.
            Avx4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Lane for Avx4 {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: AVX is present (module docs).
            Avx4(unsafe { _mm256_set1_pd(x) })
        }
    }

    #[target_feature(enable = "avx")]
    unsafe fn runs_avx(steps: usize) -> [f64; 4] {
        let (rail, m) = (rail::<Avx4>(), masses());
        let s = Avx4::splat;
        let mut y = Plant {
            q: [
                s(0.0),
                s(0.0),
                s(10.0),
                Avx4(_mm256_loadu_pd(SWAY.as_ptr())),
                s(0.02),
            ],
            qd: [s(0.0); 5],
        };
        let u = FORCE.map(s);
        for _ in 0..steps {
            y = rk4(1e-3, m, &rail, &y, u);
        }
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), y.q[3].0);
        out
    }

    /// The four runs in AVX lanes, or `None` on a CPU without AVX.
    #[inline(never)]
    pub fn runs(steps: usize) -> Option<[f64; 4]> {
        if is_x86_feature_detected!("avx") {
            // SAFETY: AVX was just detected.
            Some(unsafe { runs_avx(steps) })
        } else {
            None
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod avx {
    /// No AVX off x86_64.
    pub fn runs(_steps: usize) -> Option<[f64; 4]> {
        None
    }
}

fn bits(v: [f64; 4]) -> [u64; 4] {
    v.map(f64::to_bits)
}

/// A way to make the four runs: their final sways, or `None` where the CPU cannot.
type Runs = fn(usize) -> Option<[f64; 4]>;

/// Nanoseconds a step of one run, and the runs' results.
fn timed(steps: usize, f: impl Fn(usize) -> Option<[f64; 4]>) -> Option<(f64, [f64; 4])> {
    let start = Instant::now();
    let out = f(steps)?;
    Some((start.elapsed().as_secs_f64() * 1e9 / (4 * steps) as f64, out))
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(500_000);
    println!("{steps} RK4 steps of four runs, ns a step of one run (interleaved rounds):");
    for round in 1..=3 {
        let Some((t_scalar, reference)) = timed(steps, |n| Some(scalar(n))) else {
            return;
        };
        let mut line = format!("  round {round}: four scalar runs in turn {t_scalar:.1}");
        let ways: [(&str, Runs); 3] = [
            ("the core's advance in turn", |n| Some(core_steps(n))),
            ("[f64; 4] arrays", |n| Some(arrays(n))),
            ("AVX lanes", avx::runs),
        ];
        for (name, way) in ways {
            match timed(steps, way) {
                Some((t, out)) => {
                    let same = if name.starts_with("the core") {
                        // Another model's arithmetic order (nalgebra's dot products, its checks).
                        String::new()
                    } else {
                        format!(
                            ", bits {}",
                            if bits(out) == bits(reference) {
                                "equal"
                            } else {
                                "DIFFER"
                            }
                        )
                    };
                    line += &format!("; {name} {t:.1} ({:.2}x{same})", t_scalar / t);
                }
                None => line += &format!("; {name}: not on this CPU"),
            }
        }
        println!("{line}");
    }
    let finite = scalar(steps).iter().all(|v| v.is_finite());
    println!("  the runs' final sways finite: {finite}");
}
