//! Step responses of the cylinders' loops (Fig. 7–10 without PID, Fig. 13–17 with one).

use rayon::prelude::*;
use serde::Serialize;

use super::CylinderPlant;
use crate::control::Pid;
use crate::error::Result;
use crate::pneumatic::loops::{Loop, closed_with};
use crate::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use crate::sim::{StepOptions, StepResponse, step_response};
use crate::tf::Tf;

/// Which signal of the unity-feedback loop a closed-loop step observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    /// The output y: Y/R = G/(1 + G).
    #[default]
    Y,
    /// The error e = r − y: E/R = 1/(1 + G).
    E,
    /// The plant input u (the valve voltage): U/R = 1/(1 + G) with a unit controller.
    U,
}

/// One simulated step.
#[derive(Debug, Clone)]
pub struct StepCase {
    /// The transfer function from the step to the observed signal.
    pub channel: Tf,
    /// The response and its metrics.
    pub response: StepResponse,
}

/// The step of an arbitrary transfer function `g` (its own output).
pub fn tf_step(g: &Tf, opts: &StepOptions) -> Result<StepCase> {
    let ss = StateSpace::from_tf(g)?;
    let response = step_response(&ss, 0, 0, g, opts)?;
    Ok(StepCase {
        channel: g.clone(),
        response,
    })
}

/// The step of loop `l` of one cylinder without a controller (Fig. 7–10): open (G alone) or
/// closed with unity feedback, observing `channel` of the closed loop.
pub fn step_case(
    c: &CylinderPlant,
    l: Loop,
    open: bool,
    channel: Channel,
    opts: &StepOptions,
) -> Result<StepCase> {
    let g = l.simulated(&c.plant);
    let plant_ss = StateSpace::from_tf(g)?;
    let (ss, channel, out) = if open {
        (plant_ss, g.clone(), 0)
    } else {
        let cl = closed_loop(&plant_ss, None, None, DisturbanceAt::Output)?;
        let (channel, out) = match channel {
            Channel::Y => (g.unity_feedback()?, 0),
            Channel::E => (Tf::one().feedback(g)?, 1),
            Channel::U => (Tf::one().feedback(g)?, 2),
        };
        (cl, channel, out)
    };
    let response = step_response(&ss, 0, out, &channel, opts)?;
    Ok(StepCase { channel, response })
}

/// The unity-feedback step of C·G for one cylinder (C = 1 when `c` is `None`).
pub fn closed_step(
    p: &CylinderPlant,
    l: Loop,
    c: Option<&Pid>,
    opts: &StepOptions,
) -> Result<StepResponse> {
    let lp = closed_with(&p.plant, l, c, DisturbanceAt::Output)?;
    Ok(step_response(&lp.system, 0, 0, &lp.y_over_r, opts)?)
}

/// The unity-feedback steps of loop `l` of every plant, with the controller `controller`
/// gives each (Fig. 7–10 with none; Fig. 13, 14, 16–17 with the paper's or a tuned one).
/// Each response is reduced by `keep` as soon as it exists, so a caller that keeps only
/// metrics or plotted points never holds every full trajectory at once.
pub fn closed_responses<T: Send>(
    plants: &[CylinderPlant],
    l: Loop,
    controller: &(dyn Fn(usize, &CylinderPlant) -> Option<Pid> + Sync),
    opts: &StepOptions,
    keep: &(dyn Fn(StepResponse) -> T + Sync),
) -> Result<Vec<T>> {
    plants
        .par_iter()
        .enumerate()
        .map(|(i, p)| Ok(keep(closed_step(p, l, controller(i, p).as_ref(), opts)?)))
        .collect()
}
