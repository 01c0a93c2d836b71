//! pumpgrind: control design for the pneumatic constant-force end-effector of a
//! pump-housing grinding robot (Su et al., Appl. Sci. 2022, 12(19), 9708).
//!
//! The library is the numerical core and does no I/O. It reads top-down:
//! parameters ([`pneumatic::params`]) → valve ([`pneumatic::valve`]) → plant
//! ([`pneumatic::plant`]) over the algebra of [`poly`] and [`tf`]; [`grinding`] gives the
//! force setpoint (Eq. 1). Units are SI inside; conventions are in `docs/conventions.md`.
#![deny(missing_docs)]

pub mod disturbance;
pub mod error;
pub mod grinding;
pub mod num;
pub mod paper;
pub mod pneumatic;
pub mod study;

// The generic control core, re-exported under its own module names so `pumpgrind::tf`,
// `pumpgrind::sim`, ... name the same items as `ctrlkit::tf`, `ctrlkit::sim`, ... (`error` is
// the domain's own: its `Error` wraps the core's and adds the domain's typed keys.)
pub use ctrlkit::{C64, control, freq, plot, poly, sim, stability, tf, tune};

pub use error::{Error, Param, Result};
pub use pneumatic::Cylinder;
pub use pneumatic::params::{ParamKey, ParamSet, Params};
pub use pneumatic::plant::{Plant, Variant};
pub use poly::Poly;
pub use tf::Tf;
