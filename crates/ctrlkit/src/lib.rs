//! ctrlkit: a generic linear-control core.
//!
//! Polynomials ([`poly`], with exact root counting in [`poly::exact`]), transfer functions
//! ([`tf`]), state space, simulation and exact step metrics ([`sim`]), Hurwitz/Routh
//! ([`stability`]), frequency response and stability margins ([`freq`]), PID forms
//! ([`control`]) and a PID tuner ([`tune`]). It does no I/O and knows no application: every
//! test uses textbook systems. Units are whatever the caller's are (SI by convention);
//! coefficients are in descending powers of s.
#![deny(missing_docs)]

pub mod control;
pub mod error;
pub mod freq;
#[cfg(feature = "plot")]
pub mod plot;
pub mod poly;
pub mod sim;
pub mod stability;
pub mod tf;
pub mod tune;

pub use error::{Error, Result};
pub use poly::Poly;
pub use tf::Tf;

/// Complex number type of roots and frequency responses.
pub type C64 = nalgebra::Complex<f64>;
