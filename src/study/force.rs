//! The force loops with PID (Fig. 16–17) and their error before and after PID (Fig. 18,
//! Table 4).

use serde::Serialize;

use super::steps::closed_responses;
use super::tuning::{TuningRow, tuned_rows};
use super::{CylinderPlant, Dimensions, metrics::Gains};
use crate::control::{Form, Pid};
use crate::disturbance::{Outcome, Scenario, simulate_scenario};
use crate::error::Result;
use crate::paper;
use crate::pneumatic::loops::{Contact, Loop, refer_force_pid};
use crate::sim::{StepOptions, StepResponse};
use crate::tune::Target;

/// The force loop of every plant with the paper's controller and with a tuned PI.
#[derive(Debug, Clone, Serialize)]
pub struct ForceLoops<T> {
    /// The paper's controller of each plant (Fig. 16–17).
    pub paper_pid: Vec<Gains>,
    /// Each plant's step with it, as `keep` reduced it.
    pub paper: Vec<T>,
    /// A PI controller tuned to the target for each plant.
    pub tuned: Vec<TuningRow>,
}

/// Fig. 16–17: the unity-feedback force loop of every plant, through `contact`, with the
/// paper's controller ([`paper::force_pid`], referred to the sensor by [`refer_force_pid`];
/// each step reduced by `keep`) and with a PI tuned
/// to `target`.
pub fn force_loops<T: Send>(
    plants: &[CylinderPlant],
    contact: Contact,
    target: Target,
    opts: &StepOptions,
    keep: &(dyn Fn(StepResponse) -> T + Sync),
) -> Result<ForceLoops<T>> {
    let l = Loop::Force(contact);
    let pid = |p: &CylinderPlant| {
        refer_force_pid(
            paper::force_pid(p.dims.bore_mm, p.dims.stroke_mm),
            &p.plant,
            l,
        )
    };
    let paper = closed_responses(plants, l, &|_, p| Some(pid(p)), opts, keep)?;
    let tuned = tuned_rows(plants, l, Form::Pi, target, None, &|| {})?;
    Ok(ForceLoops {
        paper_pid: plants.iter().map(|p| Gains::from(&pid(p))).collect(),
        paper,
        tuned,
    })
}

/// The cylinders of Fig. 18 (D, L in mm).
pub const FIG18_CYLINDERS: [(f64, f64); 2] = [(80.0, 100.0), (25.0, 25.0)];

/// The force loop of one cylinder of Fig. 18 for a unit setpoint without disturbance, before
/// PID (a unit gain) and after (the paper's controller).
#[derive(Debug, Clone, Serialize)]
pub struct ErrorCase {
    /// The cylinder's dimensions, mm (serialised as `bore_mm`, `rod_mm`, `stroke_mm`).
    #[serde(flatten)]
    pub dims: Dimensions,
    /// Without PID.
    pub before: Outcome,
    /// With the paper's force PID.
    pub after: Outcome,
}

/// Fig. 18 and Table 4: the force error r − F of the cylinders of [`FIG18_CYLINDERS`] in
/// `plants`, over 20 s, before and after PID; Table 4's average steady-state error is each
/// outcome's `average_error_pct` (docs/conventions.md); the force loop through `contact`.
pub fn table4(plants: &[CylinderPlant], contact: Contact) -> Result<Vec<ErrorCase>> {
    let scen = Scenario {
        t_final: 20.0,
        ..Scenario::default()
    };
    let mut out = Vec::new();
    for (d, l) in FIG18_CYLINDERS {
        let Some(c) = plants.iter().find(|c| c.is(d, l)) else {
            continue;
        };
        let g = Loop::Force(contact).simulated(&c.plant);
        let pid: Pid = refer_force_pid(
            paper::force_pid(c.dims.bore_mm, c.dims.stroke_mm),
            &c.plant,
            Loop::Force(contact),
        );
        out.push(ErrorCase {
            dims: c.dims,
            before: simulate_scenario(g, None, &scen, false)?,
            after: simulate_scenario(g, Some(&pid), &scen, false)?,
        });
    }
    Ok(out)
}
