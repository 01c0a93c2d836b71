//! ctrlkit: a generic linear-control core.
//!
//! Polynomials ([`poly`], with exact root counting in [`poly::exact`]), transfer functions
//! ([`tf`]), state space, simulation and exact step metrics ([`sim`]), Hurwitz/Routh
//! ([`stability`]), frequency response and stability margins ([`freq`]), PID forms
//! ([`control`]) and a PID tuner ([`tune`]). It does no I/O and knows no application: every
//! test uses textbook systems. Units are whatever the caller's are (SI by convention);
//! coefficients are in descending powers of s.
//!
//! # Example
//!
//! The loop L(s) = 2/(s + 1)³ under unity feedback, and a PI controller for 1/(s + 1):
//!
//! ```
//! use ctrlkit::control::Form;
//! use ctrlkit::freq::margins;
//! use ctrlkit::sim::ss::StateSpace;
//! use ctrlkit::sim::{StepOptions, step_response};
//! use ctrlkit::stability::{Verdict, analyze, characteristic};
//! use ctrlkit::tune::{Target, tune};
//! use ctrlkit::Tf;
//!
//! let l = Tf::from_descending(&[2.0], &[1.0, 3.0, 3.0, 1.0])?;
//! // Closed loop: (s + 1)³ + 2 = s³ + 3s² + 3s + 3; Hurwitz: 3·3 > 1·3, stable.
//! let cl = characteristic(&l, &Tf::one());
//! assert_eq!(cl.descending(), [1.0, 3.0, 3.0, 3.0]);
//! assert_eq!(analyze(&cl)?.verdict, Verdict::Stable);
//!
//! // The phase is −180° where 3·atan ω = 180°, ω = tan 60° = √3, and there
//! // |L| = 2/(1 + 3)^(3/2) = 1/4: GM = 20·log10 4 dB (K_crit = 8).
//! let m = margins(&l)?;
//! assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-9);
//! assert!((m.gain_margin_db - 20.0 * 4f64.log10()).abs() < 1e-9);
//!
//! // The step of 1/(s + 1): y = 1 − e^(−t); 10 → 90 % in ln 9 s, into 2 % after ln 50 s.
//! let g = Tf::from_descending(&[1.0], &[1.0, 1.0])?;
//! let r = step_response(&StateSpace::from_tf(&g)?, 0, 0, &g, &StepOptions::default())?;
//! assert!((r.info.rise_time().unwrap() - 9f64.ln()).abs() < 1e-9);
//! assert!((r.info.settling_time().unwrap() - 50f64.ln()).abs() < 1e-9);
//! assert_eq!(r.info.overshoot(), Some(0.0));
//!
//! // A PI controller settling 1/(s + 1) within [0.9·T, T] = [1.8, 2] s, overshoot ≤ 2 %.
//! let t = tune(&g, Form::Pi, Target::default())?;
//! assert!(t.best.meets());
//! let ts = t.best.step.settling_time().unwrap();
//! assert!((1.8..=2.0).contains(&ts), "{ts}");
//! # Ok::<(), ctrlkit::Error>(())
//! ```
#![deny(missing_docs)]

pub mod control;
pub mod error;
pub mod freq;
#[cfg(feature = "ode")]
pub mod ode;
#[cfg(feature = "plot")]
pub mod plot;
pub mod poly;
pub mod runtime;
pub mod sim;
pub mod stability;
pub mod tf;
pub mod tune;

pub use error::{Error, Param, Result};
pub use poly::Poly;
pub use tf::Tf;

/// Complex number type of roots and frequency responses.
pub type C64 = nalgebra::Complex<f64>;
