//! What the controller measures: each measured quantity through a sensor channel with a bias,
//! Gaussian noise and quantization,
//!
//! ```text
//! measured = Q(true + bias + sigma n),   n ~ N(0, 1),   Q(v) = r round(v / r)  (r = 0: none)
//! ```
//!
//! for the encoders (x, y, l and their rates), the sway sensor (delta, theta and their rates)
//! and the motion reference unit (heave, roll, pitch and their two derivatives each). The
//! controller sees only these outputs, at its own samples. The noise is drawn from a seeded
//! generator (xoshiro256++, seeded by SplitMix64; normals by the Box-Muller transform), for
//! every channel with noise at every sample in a fixed order (q, then qd, then the ship's nine),
//! so a run is determined by its sensors and seed on any machine and thread.

use crate::error::Error;
use crate::ship::ShipMotion;
use crate::state::State;

/// The finest quantization step a sensor may have (v / r stays finite for any reading).
pub const MIN_RESOLUTION: f64 = 1e-12;

/// One measured quantity's sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// Standard deviation of the noise, in the quantity's unit (>= 0).
    pub noise_std: f64,
    /// A constant offset, in the quantity's unit (finite).
    pub bias: f64,
    /// The quantization step r, in the quantity's unit (>= 0; 0: none).
    pub resolution: f64,
}

impl Channel {
    /// An exact sensor.
    pub const EXACT: Channel = Channel {
        noise_std: 0.0,
        bias: 0.0,
        resolution: 0.0,
    };

    fn validate(&self) -> Result<(), Error> {
        let check = |name, value: f64, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "noise and resolution must be finite and >= 0, the bias finite",
                })
            }
        };
        check(
            "sensor noise std",
            self.noise_std,
            self.noise_std.is_finite() && self.noise_std >= 0.0,
        )?;
        check("sensor bias", self.bias, self.bias.is_finite())?;
        check(
            "sensor resolution",
            self.resolution,
            self.resolution.is_finite() && self.resolution >= 0.0,
        )?;
        if self.resolution > 0.0 && self.resolution < MIN_RESOLUTION {
            return Err(Error::InvalidParameter {
                name: "sensor resolution",
                value: self.resolution,
                allowed: "must be 0 (none) or at least 1e-12 (finer steps overflow v / r)",
            });
        }
        Ok(())
    }

    #[inline]
    fn read(&self, value: f64, rng: &mut Xoshiro) -> f64 {
        let noise = if self.noise_std > 0.0 {
            self.noise_std * rng.normal()
        } else {
            0.0
        };
        let v = value + self.bias + noise;
        if self.resolution > 0.0 {
            self.resolution * libm::round(v / self.resolution)
        } else {
            v
        }
    }
}

/// The sensors of every measured quantity, and the noise's seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// q = [x, y, l, delta, theta].
    pub position: [Channel; 5],
    /// qd.
    pub rate: [Channel; 5],
    /// The motion reference unit: [z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi].
    pub ship: [Channel; 9],
    /// The seed of the noise.
    pub seed: u64,
}

impl Sensors {
    /// Exact measurements.
    pub const EXACT: Sensors = Sensors {
        position: [Channel::EXACT; 5],
        rate: [Channel::EXACT; 5],
        ship: [Channel::EXACT; 9],
        seed: 0,
    };

    /// Checks every channel.
    pub fn validate(&self) -> Result<(), Error> {
        self.position
            .iter()
            .chain(&self.rate)
            .chain(&self.ship)
            .try_for_each(Channel::validate)
    }

    /// Whether every channel is exact.
    pub fn is_exact(&self) -> bool {
        self.position == [Channel::EXACT; 5]
            && self.rate == [Channel::EXACT; 5]
            && self.ship == [Channel::EXACT; 9]
    }
}

/// Sensors in use: the channels and the noise generator's state.
#[derive(Clone, Copy, Debug)]
pub struct SensorReadout {
    sensors: Sensors,
    rng: Xoshiro,
}

impl SensorReadout {
    /// Starts the noise generator from the sensors' seed.
    pub fn new(sensors: Sensors) -> Result<SensorReadout, Error> {
        sensors.validate()?;
        Ok(SensorReadout {
            sensors,
            rng: Xoshiro::seeded(sensors.seed),
        })
    }

    /// What the sensors read at one sample: the state and the ship's motion.
    pub fn read(&mut self, state: &State, ship: &ShipMotion) -> (State, ShipMotion) {
        let (q, qd, s) = (state.q_array(), state.qd_array(), ship.to_array());
        let s_ = &self.sensors;
        let mut out_q = [0.0; 5];
        let mut out_qd = [0.0; 5];
        let mut out_s = [0.0; 9];
        for ((o, v), c) in out_q.iter_mut().zip(q).zip(&s_.position) {
            *o = c.read(v, &mut self.rng);
        }
        for ((o, v), c) in out_qd.iter_mut().zip(qd).zip(&s_.rate) {
            *o = c.read(v, &mut self.rng);
        }
        for ((o, v), c) in out_s.iter_mut().zip(s).zip(&s_.ship) {
            *o = c.read(v, &mut self.rng);
        }
        (State::new(out_q, out_qd), ShipMotion::from_array(out_s))
    }
}

/// Two motion reference units read together: a relative-motion compensation's, on the crane ship
/// and on the second vessel of a transfer (`touchdown`), each of its nine channels through the
/// sensor model above, from one seeded generator in a fixed order (the crane ship's nine, then
/// the second vessel's, at every sample).
#[derive(Clone, Copy, Debug)]
pub struct MotionUnits {
    crane: [Channel; 9],
    second: [Channel; 9],
    rng: Xoshiro,
}

impl MotionUnits {
    /// Checks every channel and starts the noise generator from `seed`.
    pub fn new(crane: [Channel; 9], second: [Channel; 9], seed: u64) -> Result<MotionUnits, Error> {
        crane.iter().chain(&second).try_for_each(Channel::validate)?;
        Ok(MotionUnits {
            crane,
            second,
            rng: Xoshiro::seeded(seed),
        })
    }

    /// What the two units read at one sample.
    pub fn read(&mut self, crane: &ShipMotion, second: &ShipMotion) -> (ShipMotion, ShipMotion) {
        let mut read = |channels: &[Channel; 9], motion: &ShipMotion| {
            let mut out = [0.0; 9];
            for ((o, v), c) in out.iter_mut().zip(motion.to_array()).zip(channels) {
                *o = c.read(v, &mut self.rng);
            }
            ShipMotion::from_array(out)
        };
        let a = read(&self.crane, crane);
        let b = read(&self.second, second);
        (a, b)
    }
}

/// xoshiro256++ (Blackman and Vigna), seeded by SplitMix64: fast, small, no_std, and the
/// same stream on every platform.
#[derive(Clone, Copy, Debug)]
pub struct Xoshiro {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Xoshiro {
    /// The generator for a seed (any u64).
    pub fn seeded(seed: u64) -> Xoshiro {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^ (x >> 31)
        };
        Xoshiro {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let [s0, s1, s2, s3] = self.s;
        let result = s0.wrapping_add(s3).rotate_left(23).wrapping_add(s0);
        let t = s1 << 17;
        let (mut a, mut b, mut c, mut d) = (s0, s1, s2, s3);
        c ^= a;
        d ^= b;
        b ^= c;
        a ^= d;
        c ^= t;
        d = d.rotate_left(45);
        self.s = [a, b, c, d];
        result
    }

    /// Uniform in (0, 1): 53 random bits, never 0.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
    }

    /// A standard normal (Box-Muller: two per pair of uniforms, the second kept).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let r = libm::sqrt(-2.0 * libm::log(self.uniform()));
        let (s, c) = crate::math::sin_cos(2.0 * core::f64::consts::PI * self.uniform());
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_units_read_both_vessels_through_their_channels() -> Result<(), Error> {
        let crane = ShipMotion::from_array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03, 0.004, 0.005, -0.006]);
        let second = ShipMotion::from_array([0.5, 0.4, -0.3, -0.02, 0.01, 0.0, 0.002, -0.001, 0.003]);
        // Exact units read the truth; a bias shifts one channel; a resolution rounds it.
        let mut exact = MotionUnits::new([Channel::EXACT; 9], [Channel::EXACT; 9], 7)?;
        assert_eq!(exact.read(&crane, &second), (crane, second));
        let mut biased = [Channel::EXACT; 9];
        biased[0] = Channel {
            bias: 0.05,
            ..Channel::EXACT
        };
        let mut rounded = [Channel::EXACT; 9];
        rounded[0] = Channel {
            resolution: 0.2,
            ..Channel::EXACT
        };
        let (a, b) = MotionUnits::new(biased, rounded, 7)?.read(&crane, &second);
        assert_eq!(a.heave, 0.1 + 0.05);
        assert_eq!(b.heave, 0.2 * libm::round(0.5 / 0.2));
        assert_eq!(a.roll, crane.roll);
        // Noise: the same seed, the same readings; another seed, others.
        let mut noisy = [Channel::EXACT; 9];
        noisy[3] = Channel {
            noise_std: 0.01,
            ..Channel::EXACT
        };
        let read = |seed| MotionUnits::new(noisy, noisy, seed).map(|mut u| u.read(&crane, &second));
        assert_eq!(read(1)?, read(1)?);
        assert_ne!(read(1)?.0.roll, read(2)?.0.roll);
        assert!(MotionUnits::new(
            [Channel {
                noise_std: -1.0,
                ..Channel::EXACT
            }; 9],
            noisy,
            0
        )
        .is_err());
        Ok(())
    }
}
