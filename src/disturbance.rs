//! Disturbance rejection of the force loop (Section 6.3, Fig. 19, Table 4): a pulse train
//! added at the plant input or output while the loop holds a constant setpoint.
//!
//! Metrics (docs/conventions.md):
//! - average steady-state error: the mean of |r − y|/|r| in %, over [t_s, t_final], t_s the
//!   settling time of the same loop without disturbance;
//! - peak error: max |r − y|/|r| in % over each pulse period after the first pulse starts;
//! - recovery time of each pulse: from the pulse's start to the last time in its period
//!   (until the next pulse) that |r − y|/|r| exceeds the settling band, or `None` when the
//!   error never leaves the band.

use crate::control::Pid;
use crate::error::{Error, Param, Result, ScenarioField};
use crate::sim::signal::Signal;
use crate::sim::simulate::{Grid, simulate};
use crate::sim::ss::DisturbanceAt;
use crate::sim::{StepOptions, step_response, unity_loop};
use crate::tf::Tf;

/// The scenario of Fig. 19.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Force setpoint r (a step at t = 0).
    pub reference: f64,
    /// Pulse height.
    pub amplitude: f64,
    /// Pulse period, s.
    pub period: f64,
    /// Pulse width as a fraction of the period.
    pub width: f64,
    /// Start of the first pulse, s.
    pub delay: f64,
    /// Simulated horizon, s.
    pub t_final: f64,
    /// Grid step, s (pulse edges need not fall on it: they are simulated exactly).
    pub step: f64,
    /// Where the pulses enter.
    pub at: DisturbanceAt,
    /// Settling band for the settling and recovery times.
    pub band: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            reference: 1.0,
            amplitude: 1.0,
            period: 20.0,
            width: 0.05,
            delay: 100.0,
            t_final: 200.0,
            step: 1e-3,
            at: DisturbanceAt::Output,
            band: 0.02,
        }
    }
}

/// The response of one loop to the scenario (serialised without its samples).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// Sample times.
    #[serde(skip)]
    pub t: Vec<f64>,
    /// The loop output y.
    #[serde(skip)]
    pub y: Vec<f64>,
    /// The settling time of the loop without disturbance (start of the averaging window).
    #[serde(serialize_with = "crate::num::f64")]
    pub settle_from: f64,
    /// Average steady-state error, %.
    #[serde(serialize_with = "crate::num::f64")]
    pub average_error_pct: f64,
    /// Largest error after the first pulse (or after settling, without pulses), %.
    #[serde(serialize_with = "crate::num::f64")]
    pub peak_error_pct: f64,
    /// Recovery time of each pulse, s.
    #[serde(serialize_with = "opt_f64s")]
    pub recovery_times: Vec<Option<f64>>,
    /// `false` when the closed loop is unstable (or undamped): then it has no steady state
    /// and the error metrics describe only the simulated window, not the loop.
    pub stable: bool,
}

/// Recovery times: `null` for a pulse the error never left the band for.
fn opt_f64s<S: serde::Serializer>(
    xs: &[Option<f64>],
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(xs.len()))?;
    for x in xs {
        seq.serialize_element(&x.map(crate::num::Num))?;
    }
    seq.end()
}

impl Scenario {
    /// Check the scenario.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, v: f64, accepted: &str| {
            Error::invalid(Param::Scenario(field), format!("{v}"), accepted)
        };
        if !(self.reference.is_finite() && self.reference != 0.0) {
            return Err(bad(
                ScenarioField::Reference,
                self.reference,
                "must be finite and non-zero",
            ));
        }
        if !(self.t_final.is_finite() && self.t_final > 0.0) {
            return Err(bad(
                ScenarioField::TFinal,
                self.t_final,
                "must be a finite duration > 0",
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.t_final / self.step <= 5e7) {
            return Err(bad(
                ScenarioField::Step,
                self.step,
                "must be > 0 with at most 5e7 samples",
            ));
        }
        if !(self.band > 0.0 && self.band < 0.5) {
            return Err(bad(ScenarioField::Band, self.band, "must be in (0, 0.5)"));
        }
        Ok(self.pulses().validate("disturbance")?)
    }

    /// Check that the first pulse starts inside the simulated horizon (needed when the
    /// pulses are simulated; a pulse-free run may use a short horizon).
    pub fn validate_pulses(&self) -> Result<()> {
        if self.delay >= self.t_final || self.delay.is_nan() {
            return Err(Error::invalid(
                Param::Scenario(ScenarioField::Delay),
                format!("{} s", self.delay),
                format!(
                    "the first pulse must start before the end of the simulation, t_final = {} s",
                    self.t_final
                ),
            ));
        }
        // The pulse train must be simulable: bounded in count, each pulse resolvable.
        self.pulses().pulse_count(self.t_final)?;
        Ok(())
    }

    fn pulses(&self) -> Signal {
        Signal::Pulse {
            amplitude: self.amplitude,
            period: self.period,
            width: self.width,
            delay: self.delay,
        }
    }
}

/// Simulate the unity-feedback loop around `plant` with `controller` (`None`: a unit gain,
/// the paper's loop without PID), with or without the pulses.
pub fn simulate_scenario(
    plant: &Tf,
    controller: Option<&Pid>,
    s: &Scenario,
    with_pulses: bool,
) -> Result<Outcome> {
    s.validate()?;
    if with_pulses {
        s.validate_pulses()?;
    }
    let c_tf = controller.map(Pid::tf).transpose()?;
    let lp = unity_loop(plant, c_tf.as_ref(), s.at)?;
    let (cl, channel) = (lp.system, lp.y_over_r);
    let modes = crate::sim::Modes::of(&cl.poles()?);
    let stable = modes.max_real < 0.0 && !modes.undamped;
    let undisturbed = step_response(
        &cl,
        0,
        0,
        &channel,
        &StepOptions {
            amplitude: s.reference,
            band: s.band,
            ..StepOptions::default()
        },
    )?;
    let settle_from = undisturbed.info.settling_time().unwrap_or(s.t_final);
    if settle_from > s.t_final {
        // The error is averaged from the undisturbed settling time: a horizon that ends
        // before it has no window to average over (no number would be true).
        return Err(Error::invalid(
            Param::Scenario(ScenarioField::TFinal),
            format!("{} s", crate::error::number(s.t_final)),
            format!(
                "must be at least the undisturbed loop's settling time, {} s (the error is averaged from then)",
                crate::error::bound(settle_from, true)
            ),
        ));
    }
    let samples = (s.t_final / s.step).round() as usize + 1;
    let grid = Grid::new(s.t_final, samples.max(2))?;
    let d = if with_pulses {
        s.pulses()
    } else {
        Signal::Zero
    };
    let tr = simulate(&cl, &[Signal::step(s.reference), d], grid, &[0])?;
    let t = tr.times();
    let y = tr.y()[0].clone();
    let (average_error_pct, peak_error_pct, recovery_times) =
        error_metrics(s, &t, &y, settle_from, with_pulses);
    // An unstable loop's output may leave f64: it is reported as unstable, without error
    // metrics. A stable loop's must not.
    if stable
        && !(y.iter().all(|v| v.is_finite())
            && average_error_pct.is_finite()
            && peak_error_pct.is_finite())
    {
        return Err(Error::Core(ctrlkit::Error::Input(
            ctrlkit::error::InputError::OutOfRange {
                what: "the disturbance response".into(),
                reason: format!(
                    "the output or its error relative to the reference {} exceeds the f64 range: reduce the pulse amplitude {} or raise the reference",
                    crate::error::number(s.reference),
                    crate::error::number(s.amplitude)
                ),
            },
        )));
    }
    Ok(Outcome {
        t,
        y,
        settle_from,
        average_error_pct,
        peak_error_pct,
        recovery_times,
        stable,
    })
}

/// The error metrics of the module doc over the samples `t`, `y`: the average from
/// `settle_from`, the peak, and the recovery time of each pulse (none without pulses).
fn error_metrics(
    s: &Scenario,
    t: &[f64],
    y: &[f64],
    settle_from: f64,
    with_pulses: bool,
) -> (f64, f64, Vec<Option<f64>>) {
    let rel = |k: usize| 100.0 * (s.reference - y[k]).abs() / s.reference.abs();
    // settle_from ≤ t_final (checked by the caller): the window holds at least the last
    // sample, even where rounding puts the last grid time a hair before t_final.
    let from = t
        .partition_point(|&x| x < settle_from)
        .min(t.len().saturating_sub(1));
    // Trapezoidal mean over [t_s, t_final].
    let mut area = 0.0;
    for k in from..t.len().saturating_sub(1) {
        area += 0.5 * (rel(k) + rel(k + 1)) * (t[k + 1] - t[k]);
    }
    let span = t[t.len() - 1] - t[from];
    let average_error_pct = if span > 0.0 { area / span } else { rel(from) };
    let band_pct = 100.0 * s.band;
    let mut recovery_times = Vec::new();
    let peak_from = if with_pulses {
        t.partition_point(|&x| x < s.delay)
    } else {
        from
    };
    let peak_error_pct = (peak_from..t.len()).map(rel).fold(0.0, f64::max);
    if with_pulses {
        let mut start = s.delay;
        while start < s.t_final {
            let end = (start + s.period).min(s.t_final);
            let (a, b) = (
                t.partition_point(|&x| x < start),
                t.partition_point(|&x| x < end),
            );
            let last_out = (a..b).rev().find(|&k| rel(k) > band_pct);
            recovery_times.push(last_out.map(|k| t[k] - start));
            start += s.period;
        }
    }
    (average_error_pct, peak_error_pct, recovery_times)
}
