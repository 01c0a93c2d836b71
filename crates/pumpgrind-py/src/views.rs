//! Serialisable views of the results the CLI renders with views of its own (the app's are
//! private to the binary): the same keys and the same number serialisers
//! ([`pumpgrind::num`]), so the Python dicts carry the numbers `--json` prints.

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
