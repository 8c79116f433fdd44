//! Inputs sampled on the integrator's half-step grid.
//!
//! RK4 evaluates the dynamics at t_k, t_k + dt/2 and t_k + dt. A prescribed signal (ship
//! motion, a force on the payload, a reference) is therefore sampled at
//! `t_0 + i dt/2, i = 0, 1, ..., 2N` for N steps: sample `2k` is the start of step k,
//! `2k + 1` its midpoint and `2k + 2` its end.

use crate::error::Error;

/// A signal held constant or sampled at every half step.
#[derive(Clone, Copy, Debug)]
pub enum Signal<'a, T> {
    /// The same value at every time.
    Constant(T),
    /// Samples at `t_0 + i dt/2`, `i = 0..=2N`.
    HalfSteps(&'a [T]),
}

/// The number of half-step samples N steps need: 2N + 1.
pub fn half_step_samples(steps: usize) -> usize {
    2 * steps + 1
}

impl<T: Copy> Signal<'_, T> {
    /// Checks that a sampled signal covers `steps` steps.
    pub fn check(&self, name: &'static str, steps: usize) -> Result<(), Error> {
        match self {
            Signal::Constant(_) => Ok(()),
            Signal::HalfSteps(samples) => {
                let expected = half_step_samples(steps);
                if samples.len() == expected {
                    Ok(())
                } else {
                    Err(Error::LengthMismatch {
                        name,
                        expected,
                        found: samples.len(),
                    })
                }
            }
        }
    }

    /// The sample at half-step index `index`.
    pub fn at(&self, name: &'static str, index: usize) -> Result<T, Error> {
        match self {
            Signal::Constant(value) => Ok(*value),
            Signal::HalfSteps(samples) => samples.get(index).copied().ok_or(Error::LengthMismatch {
                name,
                expected: index + 1,
                found: samples.len(),
            }),
        }
    }

    /// Applies `check` to every sample (e.g. finiteness), so that bad samples are reported
    /// before an integration starts rather than as a divergence in the middle of it.
    pub fn validate_each(&self, check: impl Fn(&T) -> Result<(), Error>) -> Result<(), Error> {
        match self {
            Signal::Constant(value) => check(value),
            Signal::HalfSteps(samples) => samples.iter().try_for_each(check),
        }
    }
}
