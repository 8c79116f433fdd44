//! A pure delay of whole samples in a fixed-size ring buffer: `push` the value of sample k and
//! get back that of sample k - d (the first value until d samples have been pushed: the
//! controller has been measuring and commanding a crane at rest before the run starts).
//!
//! The capacity is a const generic, so the buffer lives inline (no allocation) and a delay
//! longer than it is refused when the delay is made.

use crate::error::Error;

/// The longest delay the closed loop supports, in controller samples.
pub const MAX_DELAY: usize = 511;

/// A delay of `d` samples, `d < N`.
#[derive(Clone, Copy, Debug)]
pub struct Delay<T: Copy, const N: usize> {
    slots: [T; N],
    delay: usize,
    pushed: usize,
}

impl<T: Copy, const N: usize> Delay<T, N> {
    /// A delay of `samples` (0: none), filled with `initial`.
    pub fn new(samples: usize, initial: T, name: &'static str) -> Result<Self, Error> {
        if samples >= N {
            return Err(Error::InvalidParameter {
                name,
                value: samples as f64,
                allowed: "a delay is at most 511 controller samples",
            });
        }
        Ok(Delay {
            slots: [initial; N],
            delay: samples,
            pushed: 0,
        })
    }

    /// The delay, samples.
    pub fn samples(&self) -> usize {
        self.delay
    }

    /// Stores the value of this sample and returns the one `delay` samples old.
    #[inline]
    pub fn push(&mut self, value: T) -> T {
        if self.delay == 0 {
            return value;
        }
        let k = self.pushed;
        if let Some(slot) = self.slots.get_mut(k % N) {
            *slot = value;
        }
        self.pushed = k.wrapping_add(1);
        if k < self.delay {
            // Before d samples: the first value (stored at slot 0).
            return self.slots.first().copied().unwrap_or(value);
        }
        self.slots.get((k - self.delay) % N).copied().unwrap_or(value)
    }
}
