//! A run's hardware from Python: the dict `offshore_crane.hardware.Hardware.spec()` builds,
//! parsed into the core's [`Hardware`] (sensors, delays, drives, friction). The core checks the
//! values; this checks the shape.

use crate::controllers::{float, only_keys, required};
use crate::errors::invalid;
use offshore_crane_core::actuator::{Actuators, Drive};
use offshore_crane_core::friction::Friction;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::sensor::{Channel, Sensors};
use pyo3::prelude::*;
use pyo3::types::PyDict;

const WHAT: &str = "hardware";
const KEYS: &[&str] = &[
    "force_limit",
    "rate_limit",
    "time_constant",
    "inertia",
    "viscous",
    "coulomb",
    "smoothing_speed",
    "measurement_delay_samples",
    "actuation_delay_samples",
    "position_noise_std",
    "position_bias",
    "position_resolution",
    "rate_noise_std",
    "rate_bias",
    "rate_resolution",
    "ship_noise_std",
    "ship_bias",
    "ship_resolution",
    "seed",
];

fn values<const N: usize>(d: &Bound<'_, PyDict>, key: &str) -> PyResult<[f64; N]> {
    required(d, key, WHAT)?
        .extract::<[f64; N]>()
        .map_err(|_| invalid(format!("{WHAT}: '{key}' must be {N} numbers")))
}

fn whole(d: &Bound<'_, PyDict>, key: &str) -> PyResult<usize> {
    required(d, key, WHAT)?.extract::<usize>().map_err(|_| {
        invalid(format!(
            "{WHAT}: '{key}' must be a whole number of controller samples >= 0"
        ))
    })
}

fn channels<const N: usize>(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<[Channel; N]> {
    let noise = values::<N>(d, &format!("{prefix}_noise_std"))?;
    let bias = values::<N>(d, &format!("{prefix}_bias"))?;
    let resolution = values::<N>(d, &format!("{prefix}_resolution"))?;
    let mut out = [Channel::EXACT; N];
    for (c, ((&noise_std, &bias), &resolution)) in
        out.iter_mut().zip(noise.iter().zip(&bias).zip(&resolution))
    {
        *c = Channel {
            noise_std,
            bias,
            resolution,
        };
    }
    Ok(out)
}

/// The core's hardware from its spec dict.
pub(crate) fn parse_hardware(d: &Bound<'_, PyDict>) -> PyResult<Hardware> {
    only_keys(d, KEYS, WHAT)?;
    let (limit, rate, tau, inertia) = (
        values::<3>(d, "force_limit")?,
        values::<3>(d, "rate_limit")?,
        values::<3>(d, "time_constant")?,
        values::<3>(d, "inertia")?,
    );
    let mut axes = [Drive::IDEAL; 3];
    for (d, (((&force_limit, &rate_limit), &time_constant), &inertia)) in axes
        .iter_mut()
        .zip(limit.iter().zip(&rate).zip(&tau).zip(&inertia))
    {
        *d = Drive {
            force_limit,
            rate_limit,
            time_constant,
            inertia,
        };
    }
    Ok(Hardware {
        actuators: Actuators { axes },
        friction: Friction {
            viscous: values::<3>(d, "viscous")?,
            coulomb: values::<3>(d, "coulomb")?,
            smoothing_speed: float(d, "smoothing_speed", WHAT)?,
        },
        measurement_delay_samples: whole(d, "measurement_delay_samples")?,
        actuation_delay_samples: whole(d, "actuation_delay_samples")?,
        sensors: Sensors {
            position: channels::<5>(d, "position")?,
            rate: channels::<5>(d, "rate")?,
            ship: channels::<9>(d, "ship")?,
            seed: required(d, "seed", WHAT)?
                .extract::<u64>()
                .map_err(|_| invalid(format!("{WHAT}: 'seed' must be an integer from 0 to 2^64 - 1")))?,
        },
    })
}
