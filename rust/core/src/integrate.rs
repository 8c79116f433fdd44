//! The classical fixed-step Runge-Kutta method of order 4.
//!
//! ```text
//! k1 = f(t,        y)
//! k2 = f(t + dt/2, y + dt/2 k1)
//! k3 = f(t + dt/2, y + dt/2 k2)
//! k4 = f(t + dt,   y + dt k3)
//! y(t + dt) = y + dt/6 (k1 + 2 k2 + 2 k3 + k4)
//! ```
//!
//! Inputs that a digital controller computes are held over the step (zero-order hold);
//! prescribed signals are read at the stage times, which is why `f` receives the stage as a
//! half-step offset (0 = t, 1 = t + dt/2, 2 = t + dt) rather than a time.

use crate::error::Error;
use crate::state::{State, Vector5};
use nalgebra::SVector;

/// The plant state as one vector `[q; qd]`.
pub type PlantVector = SVector<f64, 10>;

/// `[q; qd]` from a [`State`].
pub fn to_vector(state: &State) -> PlantVector {
    let mut y = PlantVector::zeros();
    y.fixed_rows_mut::<5>(0).copy_from(&state.q);
    y.fixed_rows_mut::<5>(5).copy_from(&state.qd);
    y
}

/// A [`State`] from `[q; qd]`.
pub fn to_state(y: &PlantVector) -> State {
    State {
        q: Vector5::from(y.fixed_rows::<5>(0)),
        qd: Vector5::from(y.fixed_rows::<5>(5)),
    }
}

/// Checks a step size: finite and > 0.
pub fn check_step(dt: f64) -> Result<f64, Error> {
    crate::params::positive("dt", dt, "the time step must be finite and > 0 s")
}

/// One RK4 step of `dy/dt = f(stage, y)`, `stage` the half-step offset of the evaluation.
#[inline]
pub fn rk4_step<const N: usize, F>(
    dt: f64,
    y: &SVector<f64, N>,
    mut f: F,
) -> Result<SVector<f64, N>, Error>
where
    F: FnMut(usize, &SVector<f64, N>) -> Result<SVector<f64, N>, Error>,
{
    let half = 0.5 * dt;
    let k1 = f(0, y)?;
    let k2 = f(1, &(y + k1 * half))?;
    let k3 = f(1, &(y + k2 * half))?;
    let k4 = f(2, &(y + k3 * dt))?;
    Ok(y + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator y'' = -y from (1, 0): the error at t = 1 must fall 16x per halving.
    #[test]
    fn order_four_on_the_harmonic_oscillator() {
        let error = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let mut y = Vector2::new(1.0, 0.0);
            for _ in 0..steps {
                y = rk4_step(dt, &y, |_, v| Ok(Vector2::new(v.y, -v.x))).unwrap();
            }
            (y - Vector2::new(1f64.cos(), -(1f64.sin()))).norm()
        };
        let ratio = error(20) / error(40);
        assert!((ratio - 16.0).abs() < 0.5, "error ratio {ratio}");
    }

    #[test]
    fn stage_offsets_are_0_1_1_2() {
        let mut seen = [0usize; 4];
        let mut i = 0;
        rk4_step(0.1, &Vector2::new(0.0, 0.0), |stage, _| {
            seen[i] = stage;
            i += 1;
            Ok(Vector2::zeros())
        })
        .unwrap();
        assert_eq!(seen, [0, 1, 1, 2]);
    }

    #[test]
    fn state_vector_round_trip() {
        let s = State::new([1.0, 2.0, 3.0, 4.0, 5.0], [6.0, 7.0, 8.0, 9.0, 10.0]);
        assert_eq!(to_state(&to_vector(&s)), s);
    }
}
