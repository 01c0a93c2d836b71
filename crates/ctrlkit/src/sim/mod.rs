//! Time-domain simulation: state-space realisation ([`ss`]), exact zero-order-hold
//! simulation of piecewise-constant and ramp inputs ([`simulate`](mod@simulate), [`signal`]), the
//! continuous response between samples ([`interval`]), step metrics ([`stepinfo`]) and the
//! classification of poles into integrators, undamped, decaying and growing modes ([`Modes`]).

pub mod interval;
mod modal;
mod modes;
pub mod signal;
pub mod simulate;
pub mod ss;
pub mod stepinfo;
pub mod window;

use crate::error::{Error, Param, Result};
use crate::tf::{DcGain, Tf};
pub use modes::Modes;
use signal::Signal;
use simulate::{Grid, Trajectory, simulate};
use ss::StateSpace;
use stepinfo::{NotSettled, Shape, StepInfo, StepWorkspace, step_metrics};

/// The most grid points the exact step metrics visit for one response (see
/// [`stepinfo::METRIC_BUDGET`]); beyond it a response is reported as unresolved.
pub const RESOLVE_BUDGET: usize = stepinfo::METRIC_BUDGET;

/// The largest pole magnitude of a step response, rad/s: the step's times are about 1/|p|,
/// and below 1e-300 s they approach the subnormal numbers (below 2.2e-308), where f64 keeps
/// only a few digits.
pub const MAX_POLE: f64 = 1e300;

/// The default settling band: 2 %.
pub const DEFAULT_BAND: f64 = 0.02;

/// Options of a step response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Step amplitude.
    pub amplitude: f64,
    /// Settling band as a fraction of the step's total change, in [[`MIN_BAND`], 0.5).
    pub band: f64,
    /// Horizon; `None`: chosen from the poles (and extended until the response settles).
    pub t_final: Option<f64>,
    /// Number of samples; `None`: chosen from the fastest pole.
    pub samples: Option<usize>,
    /// `None` (reported metrics): exact metrics of the continuous response over [0, ∞)
    /// ([`step_metrics`]), whatever the grid. `Some(ω)`: a search's windowed metrics over
    /// [0, t_final] only (see [`window`]), resolving frequencies up to ω between samples —
    /// cheaper, but cut off at the horizon: never report them.
    pub resolve: Option<f64>,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            amplitude: 1.0,
            band: DEFAULT_BAND,
            t_final: None,
            samples: None,
            resolve: None,
        }
    }
}

impl StepOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name: Param, value: String, accepted: &str| Error::invalid(name, value, accepted);
        // Below 1e-12 of the step a band is finer than the rounding of most responses, and
        // below about 1e-300 its products underflow (1e-307 was reported "not settled").
        if !(self.band.is_finite() && self.band >= MIN_BAND && self.band < 0.5) {
            return Err(bad(
                Param::SettleBand,
                format!("{}", self.band),
                "must be in [1e-12, 0.5)",
            ));
        }
        if !(self.amplitude.is_finite() && self.amplitude != 0.0) {
            return Err(bad(
                Param::Amplitude,
                format!("{}", self.amplitude),
                "must be a finite non-zero number",
            ));
        }
        if let Some(t) = self.t_final
            && !(t.is_finite() && t > 0.0)
        {
            return Err(bad(
                Param::TFinal,
                format!("{t}"),
                "must be a finite duration > 0",
            ));
        }
        if let Some(n) = self.samples
            && !(2..=simulate::MAX_SAMPLES).contains(&n)
        {
            return Err(bad(
                Param::Samples,
                format!("{n}"),
                &format!("must be in [2, {}]", simulate::MAX_SAMPLES),
            ));
        }
        Ok(())
    }
}

/// The unity-feedback loop C·G as one realisation (inputs [r, d], outputs
/// [y, e, u], see [`ss::closed_loop`]) with its transfer function Y/R.
#[derive(Debug, Clone, PartialEq)]
pub struct UnityLoop {
    /// The realisation.
    pub system: StateSpace,
    /// Y/R = C·G/(1 + C·G), for the steady state of a step.
    pub y_over_r: Tf,
}

/// The unity-feedback loop around `plant` with `controller` (a unit gain when `None`) and a
/// disturbance entering `at`.
pub fn unity_loop(plant: &Tf, controller: Option<&Tf>, at: ss::DisturbanceAt) -> Result<UnityLoop> {
    let unit = Tf::one();
    let c = controller.unwrap_or(&unit);
    let system = ss::closed_loop(
        &StateSpace::from_tf(plant)?,
        Some(&StateSpace::from_tf(c)?),
        None,
        at,
    )?;
    Ok(UnityLoop {
        system,
        y_over_r: c.series(plant)?.unity_feedback()?,
    })
}

/// A step response with its metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    /// The simulated trajectory (outputs: the one asked for), for plots and CSV.
    pub trajectory: Trajectory,
    /// The metrics: exact, from [`step_metrics`], whatever the trajectory's grid.
    pub info: StepInfo,
}

/// Largest |y| of a trajectory's first output.
fn largest(t: &Trajectory) -> f64 {
    t.y()[0].iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The metrics of a step of `amplitude` from those of the unit step: times and percentages
/// are amplitude-independent for a linear system, values scale (and swap for a negative
/// amplitude).
pub fn scale_info(unit: &StepInfo, amplitude: f64) -> StepInfo {
    let shape = |u: &Shape| {
        let s = |x: Option<f64>| x.map(|v| v * amplitude);
        let (lo, hi) = if amplitude < 0.0 {
            (s(u.settling_max), s(u.settling_min))
        } else {
            (s(u.settling_min), s(u.settling_max))
        };
        Shape {
            settling_min: lo,
            settling_max: hi,
            peak: u.peak * amplitude.abs(),
            ..u.clone()
        }
    };
    match unit {
        StepInfo::Settled {
            settling_time,
            steady_state,
            shape: u,
            band,
        } => StepInfo::Settled {
            settling_time: *settling_time,
            steady_state: steady_state * amplitude,
            shape: shape(u),
            band: *band,
        },
        StepInfo::Unsettled {
            reason,
            steady_state,
            within_horizon,
            band,
        } => StepInfo::Unsettled {
            reason: *reason,
            steady_state: steady_state.map(|v| v * amplitude),
            within_horizon: within_horizon.as_ref().map(shape),
            band: *band,
        },
    }
}

/// The step response of `sys` from input `input` to output `output` (other inputs zero).
/// `channel` is the transfer function of that channel, used for the steady state (DC gain);
/// the poles of the realisation decide stability, hidden modes included.
///
/// The metrics are exact ([`step_metrics`]) and do not depend on `t_final` or `samples`,
/// which set the trajectory only. The automatic horizon shows the response until twice its
/// settling time (and past its peak).
///
/// ```
/// use ctrlkit::sim::ss::StateSpace;
/// use ctrlkit::sim::{StepOptions, step_response};
/// use ctrlkit::{Poly, Tf};
///
/// // 1/(s + 1): y = 1 − e^(−t); 10 → 90 % in ln 9 s, inside 2 % from ln 50 s, no overshoot.
/// let g = Tf::new(Poly::constant(1.0), Poly::from_descending(&[1.0, 1.0])?)?;
/// let r = step_response(&StateSpace::from_tf(&g)?, 0, 0, &g, &StepOptions::default())?;
/// assert!((r.info.rise_time().unwrap() - 9f64.ln()).abs() < 1e-9);
/// assert!((r.info.settling_time().unwrap() - 50f64.ln()).abs() < 1e-9);
/// assert_eq!(r.info.overshoot(), Some(0.0));
/// assert_eq!(r.info.steady_state(), Some(1.0));
/// # Ok::<(), ctrlkit::Error>(())
/// ```
pub fn step_response(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    opts: &StepOptions,
) -> Result<StepResponse> {
    step_response_with(
        sys,
        input,
        output,
        channel,
        opts,
        &mut StepWorkspace::default(),
    )
}

/// [`step_response`] with a reusable workspace for the metrics.
pub fn step_response_with(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    opts: &StepOptions,
    ws: &mut StepWorkspace,
) -> Result<StepResponse> {
    opts.validate()?;
    sys.check_channel(input, output)?;
    if opts.resolve.is_some() {
        return windowed_step_response(sys, input, output, channel, opts);
    }
    let modes = Modes::of(&sys.poles()?);
    if modes.omega_max > MAX_POLE {
        return Err(Error::invalid(
            Param::TransferFunction,
            channel,
            format!(
                "poles of magnitude at most {MAX_POLE:e} rad/s (this one has one of {:.3e}: its times, about 1/|p| s, would be subnormal numbers, with only a few digits)",
                modes.omega_max
            ),
        ));
    }
    let unit = step_metrics(sys, input, output, channel, opts.band, ws)?;
    // The automatic horizon from the poles, doubled (up to 6 times) until it passes the
    // settling time, or twice the settling time when that is not enough (stiff systems).
    let (mut auto_t, mut auto_n) = modes.horizon(opts.band);
    let pole_n = auto_n;
    if let Some(ts) = unit.settling_time() {
        // A slow mode of negligible amplitude (a closed-loop pole beside its zero) sets a
        // pole-based horizon far beyond the settling (63,879 s for a loop settled at 4 s,
        // whose step then showed as two points): beyond 100 times the settling time (or the
        // peak time), the horizon is 10 times it.
        let seen = ts.max(unit.peak_time().unwrap_or(0.0));
        if seen > 0.0 && auto_t > 100.0 * seen {
            auto_t = 10.0 * seen;
            auto_n = ((auto_t * modes.omega_max / 0.25).ceil() + 1.0).clamp(1001.0, 1_000_001.0)
                as usize;
        }
        let mut doublings = 0;
        while ts >= auto_t && doublings < 6 {
            auto_t *= 2.0;
            auto_n = (auto_n * 2).min(2_000_001);
            doublings += 1;
        }
        if ts >= auto_t {
            auto_t = 2.0 * ts;
            auto_n = ((auto_t * modes.omega_max / 0.25).ceil() + 1.0).clamp(1001.0, 1_000_001.0)
                as usize;
        }
    }
    let t_final = opts.t_final.unwrap_or(auto_t);
    let samples = match (opts.samples, opts.t_final) {
        (Some(n), _) => n,
        (None, None) => auto_n,
        (None, Some(_)) => pole_n,
    };
    check_grid_step(sys, channel, (t_final, samples), opts.t_final.is_some())?;
    let mut inputs = vec![Signal::Zero; sys.inputs()];
    inputs[input] = Signal::step(1.0);
    let grid = Grid::new(t_final, samples)?;
    let mut trajectory = simulate(sys, &inputs, grid, &[output])?;
    // Overflow is refused, never printed: every value must stay finite once scaled.
    let biggest = largest(&trajectory).max(unit.peak().unwrap_or(0.0)).max(
        unit.steady_state()
            .map_or(0.0, |v| if v.is_finite() { v.abs() } else { 0.0 }),
    );
    if biggest > 0.0 && !(biggest * opts.amplitude.abs()).is_finite() {
        return Err(Error::invalid(
            Param::Amplitude,
            format!("{:e}", opts.amplitude),
            format!(
                "|amplitude| <= {:.3e} (the unit response reaches {:.6e}; amplitude × response must stay within the f64 range)",
                f64::MAX / biggest,
                biggest
            ),
        ));
    }
    trajectory.scale(input, opts.amplitude)?;
    Ok(StepResponse {
        trajectory,
        info: scale_info(&unit, opts.amplitude),
    })
}

/// The narrowest settling band accepted, relative to the step.
pub const MIN_BAND: f64 = 1e-12;

/// The largest ‖A‖∞·h of a sampled step. The discretisation exp(A·h) and the continuous
/// refinement between samples are sound well beyond (a step of 1/(s + 1) answers to
/// ‖A‖·h = 1e37), but not without limit: at 1e42 the discretisation ran for minutes, at 1e97
/// every sample was NaN. 1e30 leaves a margin of 12 decades, far beyond any horizon a step
/// needs (ζ = 500, `1 1e6 1`, uses 4e6).
pub const MAX_STEP_NORM: f64 = 1e30;

/// Refuse a grid of `samples` points over [0, `t_final`] whose step h times ‖A‖∞ exceeds
/// [`MAX_STEP_NORM`]: as a horizon too long for its sample count when the horizon was given
/// (`explicit`), else as a loop whose time scales are too far apart for a sampled step (its
/// automatic horizon, set by the slowest mode, over the samples that resolve the fastest).
fn check_grid_step(
    sys: &StateSpace,
    channel: &Tf,
    (t_final, samples): (f64, usize),
    explicit: bool,
) -> Result<()> {
    let norm = sys.a_norm_inf();
    let h = t_final / samples.saturating_sub(1).max(1) as f64;
    let step_norm = norm * h;
    if step_norm.is_nan() || step_norm <= MAX_STEP_NORM {
        return Ok(());
    }
    let most = MAX_STEP_NORM / norm * samples.saturating_sub(1).max(1) as f64;
    if explicit {
        Err(Error::invalid(
            Param::TFinal,
            format!("{t_final:e} s"),
            format!(
                "at most {} s with {samples} samples (a sample step h with ‖A‖·h ≤ {MAX_STEP_NORM:e}, ‖A‖ = {norm:.3e} 1/s here: more samples or a shorter horizon)",
                crate::error::bound(most, false)
            ),
        ))
    } else {
        Err(Error::invalid(
            Param::TransferFunction,
            channel,
            format!(
                "a loop whose time scales a sampled step can span: its automatic horizon {t_final:.3e} s over {samples} samples gives a step h with ‖A‖·h = {:.3e}, above {MAX_STEP_NORM:e} (‖A‖ = {norm:.3e} 1/s: its fastest and slowest modes too far apart)",
                norm * h
            ),
        ))
    }
}

/// The windowed metrics of a search ([`StepOptions::resolve`]): the earlier behaviour.
fn windowed_step_response(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    opts: &StepOptions,
) -> Result<StepResponse> {
    let modes = Modes::of(&sys.poles()?);
    let (y_final, integrating) = match channel.dc_gain() {
        DcGain::Finite(g) => (Some(opts.amplitude * g), None),
        DcGain::Differentiating { .. } => (Some(0.0), None),
        DcGain::Integrating { gain, .. } => (None, Some((gain * opts.amplitude).signum())),
    };
    let nature = window::Nature {
        y_final,
        integrating,
        max_real: modes.max_real,
        undamped: modes.undamped,
        omega_max: modes.omega_max,
    };
    let (auto_t, auto_n) = modes.horizon(opts.band);
    let mut t_final = opts.t_final.unwrap_or(auto_t);
    let mut samples = opts.samples.unwrap_or(auto_n);
    let mut inputs = vec![Signal::Zero; sys.inputs()];
    inputs[input] = Signal::step(opts.amplitude);
    let mut extensions = 0;
    loop {
        let grid = Grid::new(t_final, samples)?;
        let trajectory = simulate(sys, &inputs, grid, &[output])?;
        // The metrics search between samples assumes the fastest mode moves little per step
        // (ω_max·h ≤ 0.5). On a coarser grid asked for by the user, they are computed on a
        // fine grid over the same horizon, so they still do not depend on the grid.
        let omega = opts
            .resolve
            .map_or(modes.omega_max, |w| w.min(modes.omega_max));
        let fine = (t_final * omega / 0.25).ceil();
        let coarse = omega * grid.step() > 0.5;
        let info = if !coarse {
            window::windowed_step_info(&trajectory, 0, output, nature, opts.band)?
        } else if fine <= RESOLVE_BUDGET as f64 {
            let fine_grid = Grid::new(t_final, (fine as usize + 1).max(samples))?;
            let fine_traj = simulate(sys, &inputs, fine_grid, &[output])?;
            window::windowed_step_info(&fine_traj, 0, output, nature, opts.band)?
        } else {
            let i = window::windowed_step_info(&trajectory, 0, output, nature, opts.band)?;
            match i.not_settled() {
                None | Some(NotSettled::Horizon) => {
                    StepInfo::unsettled(NotSettled::Unresolved, i.steady_state(), opts.band)
                }
                Some(_) => i,
            }
        };
        let retry = info.not_settled() == Some(NotSettled::Horizon)
            && opts.t_final.is_none()
            && extensions < 6;
        if !retry {
            return Ok(StepResponse { trajectory, info });
        }
        extensions += 1;
        t_final *= 2.0;
        if opts.samples.is_none() {
            samples = (samples * 2).min(2_000_001);
        }
    }
}
