//! A run's hardware from Python: `offshore_crane.hardware.Hardware.core(period)` builds the
//! core's [`Hardware`] (sensors, delays, drives, friction) through this typed class. The core
//! checks the values against the plant and the step when a run is described.

use offshore_crane_core::actuator::{Actuators, Drive};
use offshore_crane_core::friction::Friction;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::sensor::{Channel, Sensors};
use pyo3::prelude::*;

pub(crate) fn channels<const N: usize>(
    noise: [f64; N],
    bias: [f64; N],
    resolution: [f64; N],
) -> [Channel; N] {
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
    out
}

/// The core's hardware model: three drives (force and rate limits, lag, inertia), friction,
/// measurement and actuation delays in whole controller samples, and the sensors' channels
/// (position and rate of the five coordinates, the nine ship-motion values).
///
/// Built by ``offshore_crane.Hardware.core(period)``, which validates the user's units first;
/// every argument is a keyword.
#[pyclass(frozen, module = "offshore_crane._core", name = "Hardware")]
pub(crate) struct PyHardware {
    pub(crate) inner: Hardware,
}

#[pymethods]
impl PyHardware {
    #[new]
    #[pyo3(signature = (
        *, force_limit, rate_limit, time_constant, inertia, viscous, coulomb, smoothing_speed,
        measurement_delay_samples, actuation_delay_samples,
        position_noise_std, position_bias, position_resolution,
        rate_noise_std, rate_bias, rate_resolution,
        ship_noise_std, ship_bias, ship_resolution, seed
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        force_limit: [f64; 3],
        rate_limit: [f64; 3],
        time_constant: [f64; 3],
        inertia: [f64; 3],
        viscous: [f64; 3],
        coulomb: [f64; 3],
        smoothing_speed: f64,
        measurement_delay_samples: usize,
        actuation_delay_samples: usize,
        position_noise_std: [f64; 5],
        position_bias: [f64; 5],
        position_resolution: [f64; 5],
        rate_noise_std: [f64; 5],
        rate_bias: [f64; 5],
        rate_resolution: [f64; 5],
        ship_noise_std: [f64; 9],
        ship_bias: [f64; 9],
        ship_resolution: [f64; 9],
        seed: u64,
    ) -> PyResult<Self> {
        let mut axes = [Drive::IDEAL; 3];
        for (d, (((&force_limit, &rate_limit), &time_constant), &inertia)) in axes.iter_mut().zip(
            force_limit
                .iter()
                .zip(&rate_limit)
                .zip(&time_constant)
                .zip(&inertia),
        ) {
            *d = Drive {
                force_limit,
                rate_limit,
                time_constant,
                inertia,
            };
        }
        let inner = Hardware {
            actuators: Actuators { axes },
            friction: Friction {
                viscous,
                coulomb,
                smoothing_speed,
            },
            measurement_delay_samples,
            actuation_delay_samples,
            sensors: Sensors {
                position: channels(position_noise_std, position_bias, position_resolution),
                rate: channels(rate_noise_std, rate_bias, rate_resolution),
                ship: channels(ship_noise_std, ship_bias, ship_resolution),
                seed,
            },
        };
        Ok(PyHardware { inner })
    }
}
