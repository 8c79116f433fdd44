//! The physics core of offshore-crane: a 5-DOF container crane on a moving ship.
//!
//! Generalized coordinates `q = [x, y, l, delta, theta]` (gantry, trolley, rope length,
//! lateral and longitudinal sway), inputs `u = [fx, fy, fl]`, and the ship's heave `z`,
//! roll `phi` and pitch `psi` as prescribed functions of time. The equations of motion
//!
//! ```text
//! M(q, t) qdd + h(q, qd, t) = [fx, fy, fl, 0, 0] + J(q, t)^T F
//! ```
//!
//! are derived by Lagrange's method from eqs. (1), (2), (4) and (5) of Li, Li, Pham and Hong,
//! "Robust Control of Offshore Container Cranes" (see `docs/model.md` and
//! `tools/derive_model.py`); here they are evaluated in the equivalent point-mass form
//! `M = sum m_i J_i^T J_i`, `h = sum m_i J_i^T (a_i|qdd=0 + g e_z)`.
//!
//! The crate is `#![no_std]` (the default `std` feature only adds the platform maths and
//! `std::error::Error`), allocates nothing, and never panics: every fallible function
//! returns [`Error`].
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod actuator;
pub mod banded;
pub mod closed_loop;
pub mod control;
pub mod delay;
pub mod disturbance;
pub mod error;
pub mod firmware;
pub mod friction;
pub mod hardware;
pub mod integrate;
pub mod kinematics;
pub mod lanes;
pub mod math;
pub mod metrics;
pub mod model;
pub mod open_loop;
pub mod params;
pub mod record;
pub mod sensor;
pub mod ship;
pub mod signal;
pub mod state;
pub mod touchdown;

pub use error::{Divergence, DivergenceCause, Error};
pub use model::{ActuatedDynamics, EquationsOfMotion};
pub use params::CraneParams;
pub use ship::ShipMotion;
pub use signal::{ReferenceSource, ShipSource, Signal};
pub use state::{ActuatedReference, State, Vector5};
