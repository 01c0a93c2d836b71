//! Serialisable views of the results the CLI renders with views of its own (the app's are
//! private to the binary): the same keys and the same number serialisers
//! ([`pumpgrind::num`]), so the Python dicts carry the numbers `--json` prints.

use pumpgrind::num::Num;
use pumpgrind::stability::{RouthSpecial, Stability, Verdict};
use pumpgrind::study::metrics::{Gains, MarginSummary, StepMetrics};
use pumpgrind::tf::Tf;
use pumpgrind::tune::Tuned;
use pumpgrind::{C64, Poly};
use serde::Serialize;

/// A transfer function: coefficients in descending powers, its poles.
#[derive(Serialize)]
pub struct TfView<'a> {
    #[serde(serialize_with = "pumpgrind::num::poly")]
    pub num: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::poly")]
    pub den: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::complexes")]
    pub poles: Vec<C64>,
}

impl<'a> TfView<'a> {
    pub fn of(tf: &'a Tf) -> pumpgrind::Result<TfView<'a>> {
        Ok(TfView {
            num: tf.num(),
            den: tf.den(),
            poles: tf.poles()?,
        })
    }
}

/// The stability keys of one case of `hurwitz --json` (docs/json.md).
#[derive(Serialize)]
pub struct HurwitzView<'a> {
    #[serde(serialize_with = "pumpgrind::num::poly")]
    pub characteristic: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::poly")]
    pub normalized: &'a Poly,
    #[serde(serialize_with = "rows")]
    pub hurwitz_matrix: &'a [Vec<f64>],
    #[serde(serialize_with = "pumpgrind::num::vec_f64")]
    pub relative_minors: &'a [f64],
    pub stable: bool,
    pub marginal: bool,
    pub verdict: &'static str,
    #[serde(serialize_with = "pumpgrind::num::display")]
    pub reason: pumpgrind::stability::Reason,
    #[serde(serialize_with = "count")]
    pub rhp_roots: Option<usize>,
    #[serde(serialize_with = "count")]
    pub imag_roots: Option<usize>,
    pub count_method: &'static str,
    #[serde(serialize_with = "rows")]
    pub routh: &'a [Vec<f64>],
    pub routh_special: Vec<Special<'a>>,
}

/// A special case of the Routh array (`routh_special`).
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Special<'a> {
    Epsilon {
        power: usize,
        #[serde(serialize_with = "pumpgrind::num::f64")]
        epsilon: f64,
    },
    ZeroRow {
        power: usize,
        #[serde(serialize_with = "pumpgrind::num::poly")]
        auxiliary: &'a Poly,
    },
}

impl<'a> HurwitzView<'a> {
    pub fn of(s: &'a Stability) -> HurwitzView<'a> {
        HurwitzView {
            characteristic: &s.characteristic,
            normalized: &s.normalization.poly,
            hurwitz_matrix: &s.hurwitz_matrix,
            relative_minors: &s.relative_minors,
            stable: s.verdict == Verdict::Stable,
            marginal: s.verdict == Verdict::Marginal,
            verdict: s.verdict.name(),
            reason: s.reason(),
            rhp_roots: s.rhp_roots,
            imag_roots: s.imag_roots,
            count_method: s.method.name(),
            routh: &s.routh.rows,
            routh_special: s
                .routh
                .specials
                .iter()
                .map(|sp| match sp {
                    RouthSpecial::Epsilon { power, epsilon } => Special::Epsilon {
                        power: *power,
                        epsilon: *epsilon,
                    },
                    RouthSpecial::ZeroRow { power, auxiliary } => Special::ZeroRow {
                        power: *power,
                        auxiliary,
                    },
                })
                .collect(),
        }
    }
}

/// A controller tuned on any transfer function: the keys of a `tune --json` result that do
/// not name a cylinder.
#[derive(Serialize)]
pub struct TunedView {
    pub form: &'static str,
    pub pid: Gains,
    pub step_info: StepMetrics,
    pub margins: MarginSummary,
    pub met: bool,
    #[serde(serialize_with = "pumpgrind::num::display")]
    pub stop_reason: pumpgrind::tune::StopReason,
    pub evaluations: usize,
}

impl TunedView {
    pub fn of(t: &Tuned) -> TunedView {
        let e = &t.best;
        TunedView {
            form: e.pid.form().name(),
            pid: Gains::from(&e.pid),
            step_info: StepMetrics::from(&e.step),
            margins: MarginSummary::from(&e.margins),
            met: t.stop == pumpgrind::tune::StopReason::Met,
            stop_reason: t.stop,
            evaluations: t.evaluations,
        }
    }
}

/// Rows of numbers (the Hurwitz matrix, the Routh array).
fn rows<S: serde::Serializer>(rows: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(
        rows.iter()
            .map(|r| r.iter().map(|&x| Num(x)).collect::<Vec<_>>()),
    )
}

/// A root count, or `"undecided"`.
fn count<S: serde::Serializer>(c: &Option<usize>, s: S) -> Result<S::Ok, S::Error> {
    match c {
        Some(n) => s.serialize_u64(*n as u64),
        None => s.serialize_str("undecided"),
    }
}
