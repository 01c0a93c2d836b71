//! Controllers for the cylinders' loops: tuned to a target (Section 6), the paper's own
//! (Table 3, Fig. 13, Fig. 16–17) evaluated on our model, and Table 3 paper vs tuned.

use rayon::prelude::*;
use serde::Serialize;

use super::metrics::{Gains, InfeasibilitySummary, MarginSummary, StepMetrics};
use super::steps::closed_step;
use super::{CylinderPlant, Dimensions};
use crate::control::{Form, Pid};
use crate::error::Result;
use crate::paper;
use crate::pneumatic::loops::{Loop, refer_force_pid};
use crate::sim::{StepOptions, StepResponse};
use crate::tune::{Evaluation, Evaluator, StopReason, Target, Tuned, tune};

/// Where a controller of the paper comes from, and the settling time the paper reads off it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRef {
    /// `Table 3`, `Fig. 13` or `Fig. 16–17`.
    pub source: &'static str,
    /// The paper's settling time, s (`None`: the paper reports none).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_time: Option<f64>,
}

/// One controller on one cylinder's loop: tuned, or the paper's evaluated.
#[derive(Debug, Clone, Serialize)]
pub struct TuningRow {
    /// The cylinder's dimensions, mm (serialised as `bore_mm`, `rod_mm`, `stroke_mm`).
    #[serde(flatten)]
    pub dims: Dimensions,
    /// The loop (`position`, `force`).
    #[serde(rename = "loop")]
    pub loop_name: &'static str,
    /// The model variant.
    pub variant: &'static str,
    /// The controller's form (P, PI, PD, PID).
    pub form: &'static str,
    /// The controller's gains.
    pub pid: Gains,
    /// Step metrics of the closed loop y/r.
    pub step_info: StepMetrics,
    /// Margins of the open loop C·G.
    pub margins: MarginSummary,
    /// Peak |u| for a step of the amplitude asked for, V (`None` when not asked).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub peak_control: Option<f64>,
    /// `true` when every limit of the target is met.
    pub met: bool,
    /// Why the tuner stopped (serialised as its `Display` text).
    #[serde(serialize_with = "crate::num::display")]
    pub stop_reason: StopReason,
    /// Designs evaluated.
    pub evaluations: usize,
    /// Why the target is not met, when the tuner could tell.
    pub infeasibility: Option<InfeasibilitySummary>,
    /// The paper's controller this row evaluates (`None`: a tuned one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperRef>,
    /// The tuner's answer (for a paper row: its single evaluation).
    #[serde(skip)]
    pub tuned: Tuned,
}

impl TuningRow {
    fn new(c: &CylinderPlant, l: Loop, target: &Target, tuned: Tuned) -> TuningRow {
        let e = &tuned.best;
        TuningRow {
            dims: c.dims,
            loop_name: l.name(),
            variant: c.plant.variant.name(),
            form: e.pid.form().name(),
            pid: Gains::from(&e.pid),
            step_info: StepMetrics::from(&e.step),
            margins: MarginSummary::from(&e.margins),
            peak_control: None,
            met: tuned.stop == StopReason::Met,
            stop_reason: tuned.stop,
            evaluations: tuned.evaluations,
            infeasibility: tuned
                .infeasibility
                .as_ref()
                .map(|i| InfeasibilitySummary::new(i, target)),
            paper: None,
            tuned,
        }
    }

    /// The controller.
    pub fn controller(&self) -> &Pid {
        &self.tuned.best.pid
    }

    /// Why the tuner stopped, with the reason an infeasible target is not met.
    pub fn reason(&self) -> String {
        match &self.infeasibility {
            Some(i) => format!("{} ({})", self.stop_reason, i.text),
            None => self.stop_reason.to_string(),
        }
    }
}

/// The paper's controllers for loop `l` of the cylinder of bore `d` and stroke `stroke`, mm:
/// position, Table 3's gain (where its row survives) and, at L = 100 mm, Fig. 13's caption
/// gain with the settling time the paper reads off Fig. 13; force, Fig. 16–17's controller.
pub fn paper_controllers(d: f64, stroke: f64, l: Loop) -> Vec<(Pid, PaperRef)> {
    match l {
        Loop::Position => {
            let Some(kp) = paper::table3_kp(d, stroke) else {
                return Vec::new();
            };
            let table3 = PaperRef {
                source: "Table 3",
                settling_time: None,
            };
            let mut v = vec![(paper::position_pid(kp), table3)];
            if stroke as i64 == 100
                && let Some(f) = paper::fig13(d)
            {
                let fig13 = PaperRef {
                    source: "Fig. 13",
                    settling_time: Some(f.settling_time),
                };
                v.push((paper::position_pid(f.kp), fig13));
            }
            v
        }
        Loop::Force(_) => vec![(
            paper::force_pid(d, stroke),
            PaperRef {
                source: "Fig. 16–17",
                settling_time: None,
            },
        )],
    }
}

/// The paper's controllers (Table 3 and Fig. 13 for position, Fig. 16–17 for force) on loop
/// `l` of every plant, each evaluated once against `target`; with `amplitude`, the peak valve
/// voltage for a step of that size. A cylinder without a paper controller has no row.
pub fn paper_rows(
    plants: &[CylinderPlant],
    l: Loop,
    target: Target,
    amplitude: Option<f64>,
) -> Result<Vec<TuningRow>> {
    let mut rows = Vec::new();
    for c in plants {
        let controllers = paper_controllers(c.dims.bore_mm, c.dims.stroke_mm, l);
        if controllers.is_empty() {
            continue;
        }
        let ev = Evaluator::new(l.simulated(&c.plant), target)?;
        for (pid, source) in controllers {
            let pid = refer_force_pid(pid, &c.plant, l);
            let before = ev.work();
            let e: Evaluation = ev.evaluate(&pid)?;
            let stop = if e.meets() {
                StopReason::Met
            } else {
                StopReason::Infeasible {
                    binding: e.binding(),
                }
            };
            let tuned = Tuned {
                best: e,
                stop,
                evaluations: 1,
                infeasibility: None,
                work: ev.work() - before,
            };
            let mut row = TuningRow::new(c, l, &target, tuned);
            row.peak_control = amplitude.map(|a| ev.peak_control(&pid, a)).transpose()?;
            row.paper = Some(source);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Controllers of form `form` tuned to `target` on loop `l` of every plant (Table 3
/// regenerated for the position loop), in parallel; `done` is called after each plant.
pub fn tuned_rows(
    plants: &[CylinderPlant],
    l: Loop,
    form: Form,
    target: Target,
    amplitude: Option<f64>,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<TuningRow>> {
    plants
        .par_iter()
        .map(|c| {
            let g = l.simulated(&c.plant);
            let tuned = tune(g, form, target)?;
            let peak = match amplitude {
                Some(a) => Some(Evaluator::new(g, target)?.peak_control(&tuned.best.pid, a)?),
                None => None,
            };
            let mut row = TuningRow::new(c, l, &target, tuned);
            row.peak_control = peak;
            done();
            Ok(row)
        })
        .collect()
}

/// Fig. 13: the position loop of every plant with Fig. 13's caption gain for its bore
/// ([`paper::fig13`], with [`paper::position_pid`]), each step reduced by `keep`; `None` for
/// a bore Fig. 13 has no curve for (no paper value).
pub fn fig13_responses<T: Send>(
    plants: &[CylinderPlant],
    opts: &StepOptions,
    keep: &(dyn Fn(StepResponse) -> T + Sync),
) -> Result<Vec<Option<T>>> {
    plants
        .par_iter()
        .map(|p| {
            paper::fig13(p.dims.bore_mm)
                .map(|f| {
                    let pid = paper::position_pid(f.kp);
                    Ok(keep(closed_step(p, Loop::Position, Some(&pid), opts)?))
                })
                .transpose()
        })
        .collect()
}

/// Table 3's paper side for one cylinder: the paper's proportional gain and its settling time
/// on our model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperGain {
    /// Table 3's Kp.
    #[serde(serialize_with = "crate::num::f64")]
    pub kp: f64,
    /// The settling time of the position loop with it, s.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_time: Option<f64>,
}

/// One row of Table 3, paper vs tuned.
#[derive(Debug, Clone, Serialize)]
pub struct Table3Row {
    /// The paper's gain (`None`: no paper value, the row is lost).
    pub paper: Option<PaperGain>,
    /// The tuned PI controller.
    pub tuned: TuningRow,
}

/// Table 3 of the paper regenerated: for every plant, the paper's position gain (where
/// Table 3 keeps it) evaluated on our model beside a PI controller tuned to `target`.
/// The paper side comes from [`paper_rows`], the tuned side from [`tuned_rows`], so
/// `tune --paper`, `tune` and the report quote the same numbers.
///
/// ```
/// use pumpgrind::{ParamSet, Params, Variant, study};
/// use pumpgrind::tune::Target;
/// let set = ParamSet::defaults();
/// let plants = study::plants(&set, &Params::defaults()?, Variant::Paper)?;
/// // One cylinder, D = 80 mm, L = 100 mm, whose Table 3 row survives: Kp = 10.
/// let one: Vec<_> = plants.into_iter().filter(|p| p.is(80.0, 100.0)).collect();
/// let t = study::tuning::table3(&one, Target::default())?;
/// assert_eq!(t.rows[0].paper.map(|p| p.kp), Some(10.0));
/// assert_eq!(t.rows[0].tuned.form, "pi");
/// # Ok::<(), pumpgrind::Error>(())
/// ```
pub fn table3(plants: &[CylinderPlant], target: Target) -> Result<Table3> {
    let tuned = tuned_rows(plants, Loop::Position, Form::Pi, target, None, &|| {})?;
    let paper = paper_rows(plants, Loop::Position, target, None)?;
    let rows = tuned
        .iter()
        .map(|t| Table3Row {
            paper: paper
                .iter()
                .find(|p| {
                    p.dims.bore_mm == t.dims.bore_mm
                        && p.dims.stroke_mm == t.dims.stroke_mm
                        && p.paper.is_some_and(|r| r.source == "Table 3")
                })
                .map(|p| PaperGain {
                    kp: p.pid.kp,
                    settling_time: p.step_info.settling_time,
                }),
            tuned: t.clone(),
        })
        .collect();
    Ok(Table3 { rows, paper })
}

/// Table 3 regenerated, with every paper row evaluated (Fig. 13's too).
#[derive(Debug, Clone, Serialize)]
pub struct Table3 {
    /// One row per plant.
    pub rows: Vec<Table3Row>,
    /// The paper's controllers evaluated ([`paper_rows`]).
    pub paper: Vec<TuningRow>,
}
