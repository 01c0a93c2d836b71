//! Serialisable views of the core's results (step metrics, margins, a PID, a tuning target),
//! with the keys of the JSON contract (docs/json.md).

use serde::Serialize;

use crate::control::Pid;
use crate::freq::Margins;
use crate::sim::stepinfo::StepInfo;
use crate::tune::{Cause, Explanation, Infeasibility, Target};

/// Step metrics (docs/conventions.md): times in s, overshoot and undershoot in %.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMetrics {
    /// 10 → 90 % rise time.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub rise_time: Option<f64>,
    /// Settling time into the band.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_time: Option<f64>,
    /// Minimum of y after the rise.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_min: Option<f64>,
    /// Maximum of y after the rise.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_max: Option<f64>,
    /// Overshoot, %.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub overshoot: Option<f64>,
    /// Undershoot, %.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub undershoot: Option<f64>,
    /// Peak |y|.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub peak: Option<f64>,
    /// Time of the peak.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub peak_time: Option<f64>,
    /// Steady-state value.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub steady_state: Option<f64>,
    /// `true` when the response settles into the band.
    pub settled: bool,
    /// Why not, when it does not.
    pub not_settled: Option<&'static str>,
    /// The band (fraction of |Δ|).
    #[serde(serialize_with = "crate::num::f64")]
    pub band: f64,
}

impl From<&StepInfo> for StepMetrics {
    fn from(i: &StepInfo) -> Self {
        StepMetrics {
            rise_time: i.rise_time(),
            settling_time: i.settling_time(),
            settling_min: i.settling_min(),
            settling_max: i.settling_max(),
            overshoot: i.overshoot(),
            undershoot: i.undershoot(),
            peak: i.peak(),
            peak_time: i.peak_time(),
            steady_state: i.steady_state(),
            settled: i.is_settled(),
            not_settled: i.not_settled().map(|n| n.name()),
            band: i.band(),
        }
    }
}

/// Stability margins of an open loop (+∞, serialised "inf", when there is no crossover).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarginSummary {
    /// Gain margin, dB.
    #[serde(serialize_with = "crate::num::f64")]
    pub gain_margin_db: f64,
    /// Phase-crossover frequency, rad/s.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub phase_crossover: Option<f64>,
    /// Phase margin, degrees.
    #[serde(serialize_with = "crate::num::f64")]
    pub phase_margin: f64,
    /// Gain-crossover frequency, rad/s.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub gain_crossover: Option<f64>,
    /// Delay margin, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub delay_margin: f64,
}

impl From<&Margins> for MarginSummary {
    fn from(m: &Margins) -> Self {
        MarginSummary {
            gain_margin_db: m.gain_margin_db,
            phase_crossover: m.phase_crossover,
            phase_margin: m.phase_margin,
            gain_crossover: m.gain_crossover,
            delay_margin: m.delay_margin,
        }
    }
}

/// The gains of a PID controller C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gains {
    /// Kp.
    #[serde(serialize_with = "crate::num::f64")]
    pub kp: f64,
    /// Ki, 1/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub ki: f64,
    /// Kd, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub kd: f64,
    /// Derivative filter time constant Tf, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub tf: f64,
}

impl Gains {
    /// The controller with these gains.
    pub fn pid(&self) -> Pid {
        Pid {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
            tf: self.tf,
        }
    }
}

impl From<&Pid> for Gains {
    fn from(p: &Pid) -> Self {
        Gains {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
        }
    }
}

/// A tuning target: settling time in s, overshoot in %, margins in degrees and dB.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetSummary {
    /// Settling time, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub settling_time: f64,
    /// Largest overshoot, %.
    #[serde(serialize_with = "crate::num::f64")]
    pub overshoot: f64,
    /// Smallest phase margin, degrees.
    #[serde(serialize_with = "crate::num::f64")]
    pub phase_margin: f64,
    /// Smallest gain margin, dB.
    #[serde(serialize_with = "crate::num::f64")]
    pub gain_margin_db: f64,
    /// Settling band.
    #[serde(serialize_with = "crate::num::f64")]
    pub band: f64,
}

impl From<&Target> for TargetSummary {
    fn from(t: &Target) -> Self {
        TargetSummary {
            settling_time: t.settling_time,
            overshoot: t.overshoot,
            phase_margin: t.phase_margin,
            gain_margin_db: t.gain_margin_db,
            band: t.band,
        }
    }
}

/// Why a tuning target is not met (the tuner's [`Infeasibility`], with its text).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfeasibilitySummary {
    /// The limit missed.
    pub missed: &'static str,
    /// `caps_kp`, `form`, `slowest`, `never_stable` or `none_met`.
    pub cause: &'static str,
    /// The limit that caps Kp (for `caps_kp`).
    pub binding_limit: Option<&'static str>,
    /// Its value at the cap.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub binding_value: Option<f64>,
    /// The largest Kp the binding limit allows.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub kp_cap: Option<f64>,
    /// The settling time the form can reach, s.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub achievable_settling_time: Option<f64>,
    /// The settling times scanned, s.
    #[serde(serialize_with = "crate::num::vec_f64")]
    pub scanned_settling_times: Vec<f64>,
    /// The reason in words.
    #[serde(serialize_with = "crate::num::display")]
    pub text: Explanation,
}

impl InfeasibilitySummary {
    /// The summary of `i` for target `t`.
    pub fn new(i: &Infeasibility, t: &Target) -> Self {
        let (cause, binding_limit, binding_value, kp_cap) = match i.cause {
            Some(Cause::Caps {
                limit,
                value,
                kp_cap,
            }) => ("caps_kp", Some(limit.name()), Some(value), Some(kp_cap)),
            Some(Cause::Form) => ("form", None, None, None),
            Some(Cause::Slowest) => ("slowest", None, None, None),
            None if i.never_stable.is_some() => ("never_stable", None, None, None),
            None => ("none_met", None, None, None),
        };
        InfeasibilitySummary {
            missed: i.missed.name(),
            cause,
            binding_limit,
            binding_value,
            kp_cap,
            achievable_settling_time: i.achievable_settling_time,
            scanned_settling_times: vec![i.scanned.0, i.scanned.1],
            text: i.explain(t),
        }
    }
}
