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
use crate::state::State;
use nalgebra::SVector;

/// A state RK4 can integrate: it can be advanced along a derivative of the same shape.
pub trait OdeState: Copy {
    /// `self + h k`.
    fn add_scaled(&self, k: &Self, h: f64) -> Self;
}

impl<const N: usize> OdeState for SVector<f64, N> {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        self + k * h
    }
}

/// The plant state; its derivative is `State { q: qd, qd: qdd }`.
impl OdeState for State {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        State {
            q: self.q + k.q * h,
            qd: self.qd + k.qd * h,
        }
    }
}

/// Checks a step size: finite and > 0.
pub fn check_step(dt: f64) -> Result<f64, Error> {
    crate::params::positive("dt", dt, "the time step must be finite and > 0 s")
}

/// A right-hand side `f(stage, y)` of [`rk4_step`]: a closure, or a type whose method is always
/// inlined (a closure's body may be compiled out of line, and then outside a caller's vector
/// extension: `disturbance::advance_lanes`).
pub trait Rate<S> {
    /// dy/dt at half-step offset `stage`.
    fn rate(&mut self, stage: usize, y: &S) -> Result<S, Error>;
}

impl<S, F: FnMut(usize, &S) -> Result<S, Error>> Rate<S> for F {
    #[inline(always)]
    fn rate(&mut self, stage: usize, y: &S) -> Result<S, Error> {
        self(stage, y)
    }
}

/// One RK4 step of `dy/dt = f(stage, y)`; `stage` is the half-step offset of the evaluation
/// (0, 1, 1, 2 for the four stages), so that sampled inputs can be read at the right time.
#[inline]
pub fn rk4_step<S, F>(dt: f64, y: &S, f: F) -> Result<S, Error>
where
    S: OdeState,
    F: FnMut(usize, &S) -> Result<S, Error>,
{
    rk4_step_of(dt, y, f)
}

/// [`rk4_step`] for any [`Rate`], always inlined.
#[inline(always)]
pub fn rk4_step_of<S: OdeState, R: Rate<S>>(dt: f64, y: &S, mut f: R) -> Result<S, Error> {
    let half = 0.5 * dt;
    let k1 = f.rate(0, y)?;
    let k2 = f.rate(1, &y.add_scaled(&k1, half))?;
    let k3 = f.rate(1, &y.add_scaled(&k2, half))?;
    let k4 = f.rate(2, &y.add_scaled(&k3, dt))?;
    let sixth = dt / 6.0;
    Ok(y.add_scaled(&k1, sixth)
        .add_scaled(&k2, 2.0 * sixth)
        .add_scaled(&k3, 2.0 * sixth)
        .add_scaled(&k4, sixth))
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
    fn plant_state_steps_like_a_vector() {
        // The same linear system integrated as a State and as a 10-vector agrees.
        let s = State::new([1.0, 2.0, 3.0, 4.0, 5.0], [0.5, -0.5, 0.1, 0.0, 0.2]);
        let a = rk4_step(0.1, &s, |_, v| Ok(State { q: v.qd, qd: -v.q })).unwrap();
        let y = nalgebra::SVector::<f64, 10>::from_iterator(s.q.iter().chain(s.qd.iter()).copied());
        let b = rk4_step(0.1, &y, |_, v| {
            Ok(nalgebra::SVector::<f64, 10>::from_iterator(
                v.rows(5, 5)
                    .iter()
                    .copied()
                    .chain(v.rows(0, 5).iter().map(|x| -x)),
            ))
        })
        .unwrap();
        assert!((a.q - b.rows(0, 5)).norm() < 1e-15 && (a.qd - b.rows(5, 5)).norm() < 1e-15);
    }
}
