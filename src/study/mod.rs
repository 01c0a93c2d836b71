//! The study layer: what the paper and a user study, each one function returning a typed
//! result (plain structs deriving `serde::Serialize`, numbers by [`crate::num`]).
//!
//! It sits between the pneumatic domain and the CLI: it builds plants, closes loops, runs the
//! tuner and the simulations, and compares with [`crate::paper`], but does no I/O and knows
//! nothing of flags, text or plots. Which transfer function each loop simulates and which it
//! is judged stable with is decided once, in [`crate::pneumatic::loops`].
//!
//! | study | reproduces | function |
//! |---|---|---|
//! | [`plants`] | Table 2, Eq. 20–27 | [`plants::plants`] |
//! | [`stability`] | Eq. 28–42 | [`stability::stability`] |
//! | [`steps`] | Fig. 7–10 | [`steps::step_case`], [`steps::closed_responses`] |
//! | [`tuning`] | Table 3, Fig. 13–14 | [`tuning::paper_rows`], [`tuning::tuned_rows`], [`tuning::table3`] |
//! | [`force`] | Fig. 16–18, Table 4 | [`force::force_loops`], [`force::table4`] |
//! | [`fig19`] | Fig. 19 | [`fig19::fig19`] |
//! | [`frequency`] | margins of the loops | [`frequency::loop_response`] |
//! | [`compare`] | the paper's numbers vs ours | [`compare::paper_vs_ours`] |

pub mod compare;
pub mod fig19;
pub mod force;
pub mod frequency;
pub mod metrics;
pub mod plants;
pub mod stability;
pub mod steps;
pub mod tuning;

pub use plants::{CylinderPlant, plants};

/// Metres to millimetres as the paper writes them: 0.025 m is 25 mm, not 25.000000000000004
/// (rounded to 12 significant digits, far below any tolerance of a cylinder dimension).
pub fn mm(x: f64) -> f64 {
    let v = x * 1e3;
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}
