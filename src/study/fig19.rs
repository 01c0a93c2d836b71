//! Disturbance rejection of the force loop (Section 6.3, Fig. 19): the three cases of the
//! figure beside the paper's average errors.

use serde::Serialize;

use super::CylinderPlant;
use super::metrics::Gains;
use crate::control::Pid;
use crate::disturbance::{Outcome, Scenario, simulate_scenario};
use crate::error::{Error, Param, Result, ScenarioField, number, significant};
use crate::paper;
use crate::pneumatic::loops::{Contact, Loop, refer_force_pid};

/// One curve of Fig. 19.
#[derive(Debug, Clone, Serialize)]
pub struct Fig19Case {
    /// The controller (`None`: a unit gain, the loop without PID).
    pub controller: Option<Gains>,
    /// `true` with the pulse train.
    pub disturbed: bool,
    /// The simulated response and its metrics.
    pub outcome: Outcome,
    /// The paper's average steady-state error of this case, % (`None` when the scenario or
    /// the controller is not the paper's).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub paper_average_error_pct: Option<f64>,
}

/// Fig. 19's three cases, in the paper's order.
#[derive(Debug, Clone, Serialize)]
pub struct Fig19 {
    /// The controller of the PID cases.
    pub pid: Gains,
    /// Without PID with pulses; with PID with pulses; with PID without pulses.
    pub cases: Vec<Fig19Case>,
}

impl Fig19 {
    /// The cases whose closed loop is unstable.
    pub fn unstable(&self) -> impl Iterator<Item = (usize, &Fig19Case)> {
        self.cases
            .iter()
            .enumerate()
            .filter(|(_, c)| !c.outcome.stable)
    }
}

/// Fig. 19: the force loop of `c` through `contact` (its simulated transfer function,
/// [`Loop::simulated`]) under `scenario`, without PID and with the pulses, with PID and the pulses, and with PID
/// without them. `pid` is the controller (`None`: the paper's, [`paper::force_pid`] referred to the sensor
/// by [`refer_force_pid`]); the
/// paper's numbers ([`paper::FIG19_AVERAGE_ERROR`]) apply when both the controller and the
/// scenario (up to its horizon) are the paper's.
pub fn fig19(
    c: &CylinderPlant,
    contact: Contact,
    pid: Option<&Pid>,
    scenario: &Scenario,
) -> Result<Fig19> {
    let paper_applies = pid.is_none()
        && *scenario
            == Scenario {
                t_final: scenario.t_final,
                ..Scenario::default()
            };
    let l = Loop::Force(contact);
    let pid = pid.copied().unwrap_or_else(|| {
        refer_force_pid(
            paper::force_pid(c.dims.bore_mm, c.dims.stroke_mm),
            &c.plant,
            l,
        )
    });
    let g = l.simulated(&c.plant);
    let specs = [(None, true), (Some(pid), true), (Some(pid), false)];
    let mut cases = Vec::new();
    for ((ctrl, disturbed), p) in specs.into_iter().zip(paper::FIG19_AVERAGE_ERROR) {
        let outcome = simulate_scenario(g, ctrl.as_ref(), scenario, disturbed)?;
        if disturbed {
            check_last_recovery(scenario, &outcome)?;
        }
        cases.push(Fig19Case {
            controller: ctrl.as_ref().map(Gains::from),
            disturbed,
            outcome,
            paper_average_error_pct: paper_applies.then_some(p),
        });
    }
    Ok(Fig19 {
        pid: Gains::from(&pid),
        cases,
    })
}

/// A horizon that cuts the last pulse's period short while the error is still outside the
/// band would report the time to the horizon as that pulse's recovery (the loop has not
/// recovered): refused, with the horizon that shows the whole period. A stable loop only (an
/// unstable one has no recovery figures).
fn check_last_recovery(s: &Scenario, o: &Outcome) -> Result<()> {
    let (Some(&t_end), Some(&y_end)) = (o.t.last(), o.y.last()) else {
        return Ok(());
    };
    if !o.stable || s.delay >= t_end {
        return Ok(());
    }
    let last_start = s.delay + ((t_end - s.delay) / s.period).floor() * s.period;
    let last_start = if last_start >= t_end {
        last_start - s.period
    } else {
        last_start
    };
    let whole = last_start + s.period;
    let error_pct = 100.0 * (s.reference - y_end).abs() / s.reference.abs();
    if t_end >= whole || error_pct <= 100.0 * s.band {
        return Ok(());
    }
    // A horizon ending before this pulse is an alternative only when an earlier pulse exists:
    // the horizon must end after the first one starts.
    let before = if last_start > s.delay {
        format!(" or at most {} s (before it)", number(last_start))
    } else {
        String::new()
    };
    Err(Error::invalid(
        Param::Scenario(ScenarioField::TFinal),
        format!("{} s", number(s.t_final)),
        format!(
            "ends {} s into the period of the pulse at {} s while the error is still {} % (outside the {} % band): that pulse's recovery is not known; give a horizon of at least {} s (its whole period){before}",
            number(significant(t_end - last_start, 4)),
            number(last_start),
            number(significant(error_pct, 4)),
            number(100.0 * s.band),
            number(whole),
        ),
    ))
}
