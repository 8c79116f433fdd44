//! The ship's prescribed motion and its rigid-body kinematics.
//!
//! The ship frame {x_s, y_s, z_s} sits at the ship's centre of gravity O_s and is rotated
//! against the inertial frame by roll phi about x and pitch psi about y, and lifted by heave z:
//!
//! ```text
//! p_inertial = z e_z + R(phi, psi) p_ship,   R = R_y(psi) R_x(phi)
//! ```
//!
//! which is exactly eq. (1) of the paper with p_ship = [x, y, h] for the trolley.
//! The angular velocity and acceleration of the ship in the inertial frame follow from
//! R' R^T = \[omega\]x:
//!
//! ```text
//! omega = psi' e_y + phi' R_y(psi) e_x = [phi' cos psi, psi', -phi' sin psi]
//! alpha = omega' = [phi'' cos psi - phi' psi' sin psi, psi'', -phi'' sin psi - phi' psi' cos psi]
//! ```

use crate::error::Error;
use crate::lanes::Real;
use nalgebra::{Matrix3, Vector3};

/// Heave, roll, pitch and their first and second time derivatives (SI units, radians).
///
/// The order of [`ShipMotion::to_array`] is the Python API's
/// `[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShipMotion {
    /// Heave z, m (positive up).
    pub heave: f64,
    /// dz/dt, m/s.
    pub heave_rate: f64,
    /// d2z/dt2, m/s^2.
    pub heave_acceleration: f64,
    /// Roll phi, rad (rotation about x_s).
    pub roll: f64,
    /// dphi/dt, rad/s.
    pub roll_rate: f64,
    /// d2phi/dt2, rad/s^2.
    pub roll_acceleration: f64,
    /// Pitch psi, rad (rotation about y_s).
    pub pitch: f64,
    /// dpsi/dt, rad/s.
    pub pitch_rate: f64,
    /// d2psi/dt2, rad/s^2.
    pub pitch_acceleration: f64,
}

impl ShipMotion {
    /// Whether every number is +0.0 (not -0.0: the rail frame of a -0 roll differs from the
    /// frame at rest in the signs of its zeros), i.e. [`ShipMotion::STILL`] bit for bit.
    #[inline]
    pub fn is_at_rest(&self) -> bool {
        self.to_array().iter().all(|v| v.to_bits() == 0)
    }

    /// A ship at rest in still water.
    pub const STILL: ShipMotion = ShipMotion {
        heave: 0.0,
        heave_rate: 0.0,
        heave_acceleration: 0.0,
        roll: 0.0,
        roll_rate: 0.0,
        roll_acceleration: 0.0,
        pitch: 0.0,
        pitch_rate: 0.0,
        pitch_acceleration: 0.0,
    };

    /// From `[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`.
    pub fn from_array(a: [f64; 9]) -> Self {
        let [heave, heave_rate, heave_acceleration, roll, roll_rate, roll_acceleration, pitch, pitch_rate, pitch_acceleration] =
            a;
        ShipMotion {
            heave,
            heave_rate,
            heave_acceleration,
            roll,
            roll_rate,
            roll_acceleration,
            pitch,
            pitch_rate,
            pitch_acceleration,
        }
    }

    /// As `[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`.
    pub fn to_array(&self) -> [f64; 9] {
        [
            self.heave,
            self.heave_rate,
            self.heave_acceleration,
            self.roll,
            self.roll_rate,
            self.roll_acceleration,
            self.pitch,
            self.pitch_rate,
            self.pitch_acceleration,
        ]
    }

    /// Every component must be finite.
    pub fn validate(&self) -> Result<(), Error> {
        for (component, value) in self.to_array().into_iter().enumerate() {
            if !value.is_finite() {
                return Err(Error::NonFiniteInput {
                    name: "ship motion",
                    component,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// The ship's rotation, angular velocity and angular acceleration in the inertial frame.
///
/// Generic over [`Real`]: `f64` for one run (the default), lanes for several.
#[derive(Clone, Copy, Debug)]
pub struct ShipKinematics<T = f64> {
    /// R = R_y(psi) R_x(phi): ship axes expressed in the inertial frame (columns).
    pub rotation: Matrix3<T>,
    /// omega, rad/s.
    pub angular_velocity: Vector3<T>,
    /// alpha = d omega / dt, rad/s^2.
    pub angular_acceleration: Vector3<T>,
    /// Heave z, its rate and acceleration along the inertial e_z.
    pub heave: T,
    /// dz/dt.
    pub heave_rate: T,
    /// d2z/dt2.
    pub heave_acceleration: T,
}

impl ShipKinematics {
    /// Evaluates R, omega and alpha for a ship motion sample.
    #[inline(always)]
    pub fn new(ship: &ShipMotion) -> Self {
        Self::of_motion(ship.to_array())
    }
}

impl<T: Real> ShipKinematics<T> {
    /// [`ShipKinematics::new`] of a motion's numbers in [`ShipMotion::to_array`]'s order.
    #[inline(always)]
    pub fn of_motion(motion: [T; 9]) -> Self {
        let [heave, heave_rate, heave_acceleration, roll, roll_rate, roll_acceleration, pitch, pitch_rate, pitch_acceleration] =
            motion;
        let (sphi, cphi) = roll.sincos();
        let (spsi, cpsi) = pitch.sincos();
        #[rustfmt::skip]
        let rotation = Matrix3::new(
            cpsi,        spsi * sphi, spsi * cphi,
            T::splat(0.0), cphi,      -sphi,
            -spsi,       cpsi * sphi, cpsi * cphi,
        );
        let (dphi, dpsi) = (roll_rate, pitch_rate);
        let (ddphi, ddpsi) = (roll_acceleration, pitch_acceleration);
        let angular_velocity = Vector3::new(dphi * cpsi, dpsi, -dphi * spsi);
        let angular_acceleration = Vector3::new(
            ddphi * cpsi - dphi * dpsi * spsi,
            ddpsi,
            -ddphi * spsi - dphi * dpsi * cpsi,
        );
        ShipKinematics {
            rotation,
            angular_velocity,
            angular_acceleration,
            heave,
            heave_rate,
            heave_acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion_at(t: f64) -> ShipMotion {
        // phi = 0.1 sin(0.7 t), psi = 0.05 cos(0.4 t): analytic derivatives.
        let (s7, c7) = (0.7 * t).sin_cos();
        let (s4, c4) = (0.4 * t).sin_cos();
        ShipMotion {
            roll: 0.1 * s7,
            roll_rate: 0.07 * c7,
            roll_acceleration: -0.049 * s7,
            pitch: 0.05 * c4,
            pitch_rate: -0.02 * s4,
            pitch_acceleration: -0.008 * c4,
            ..ShipMotion::STILL
        }
    }

    #[test]
    fn rotation_is_orthonormal() {
        let k = ShipKinematics::new(&motion_at(1.3));
        let err = (k.rotation.transpose() * k.rotation - Matrix3::identity()).norm();
        assert!(err < 1e-15, "R^T R - I = {err}");
        assert!((k.rotation.determinant() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn omega_matches_finite_difference_of_rotation() {
        // [omega]x = R' R^T; compare with a central difference of R.
        let t = 2.1;
        let eps = 1e-6;
        let r = ShipKinematics::new(&motion_at(t)).rotation;
        let rp = ShipKinematics::new(&motion_at(t + eps)).rotation;
        let rm = ShipKinematics::new(&motion_at(t - eps)).rotation;
        let skew = (rp - rm) / (2.0 * eps) * r.transpose();
        let w = ShipKinematics::new(&motion_at(t)).angular_velocity;
        let from_fd = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
        assert!((from_fd - w).norm() < 1e-9, "{from_fd} vs {w}");
        let wp = ShipKinematics::new(&motion_at(t + eps)).angular_velocity;
        let wm = ShipKinematics::new(&motion_at(t - eps)).angular_velocity;
        let a = ShipKinematics::new(&motion_at(t)).angular_acceleration;
        assert!(((wp - wm) / (2.0 * eps) - a).norm() < 1e-9);
    }

    #[test]
    fn array_round_trip_and_validation() {
        let m = motion_at(0.3);
        assert_eq!(ShipMotion::from_array(m.to_array()), m);
        let mut bad = m.to_array();
        bad[4] = f64::NAN;
        assert!(matches!(
            ShipMotion::from_array(bad).validate(),
            Err(Error::NonFiniteInput { component: 4, .. })
        ));
    }
}
