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
    "viscous",
    "coulomb",
    "smoothing_speed",
    "measurement_delay",
    "actuation_delay",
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
    required(d, key, WHAT)?
        .extract::<usize>()
        .map_err(|_| invalid(format!("{WHAT}: '{key}' must be a whole number of controller samples >= 0")))
}

fn channels<const N: usize>(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<[Channel; N]> {
    let noise = values::<N>(d, &format!("{prefix}_noise_std"))?;
    let bias = values::<N>(d, &format!("{prefix}_bias"))?;
    let resolution = values::<N>(d, &format!("{prefix}_resolution"))?;
    Ok(core::array::from_fn(|i| Channel {
        noise_std: noise[i],
        bias: bias[i],
        resolution: resolution[i],
    }))
}

/// The core's hardware from its spec dict.
pub(crate) fn parse_hardware(d: &Bound<'_, PyDict>) -> PyResult<Hardware> {
    only_keys(d, KEYS, WHAT)?;
    let (limit, rate, tau) = (
        values::<3>(d, "force_limit")?,
        values::<3>(d, "rate_limit")?,
        values::<3>(d, "time_constant")?,
    );
    Ok(Hardware {
        actuators: Actuators {
            axes: core::array::from_fn(|i| Drive {
                force_limit: limit[i],
                rate_limit: rate[i],
                time_constant: tau[i],
            }),
        },
        friction: Friction {
            viscous: values::<3>(d, "viscous")?,
            coulomb: values::<3>(d, "coulomb")?,
            smoothing_speed: float(d, "smoothing_speed", WHAT)?,
        },
        measurement_delay: whole(d, "measurement_delay")?,
        actuation_delay: whole(d, "actuation_delay")?,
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
