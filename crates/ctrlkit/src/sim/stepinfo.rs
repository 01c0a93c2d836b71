//! Exact step-response metrics with MATLAB's `stepinfo` definitions over the continuous
//! response on [0, ∞) ([`step_metrics`]): they depend on no grid and no horizon.
//!
//! Definitions (y_init = y(0), y_final = the steady state from the DC gain, Δ = y_final − y_init):
//! - rise time: from the first time y reaches y_init + 0.1·Δ to the first time it reaches
//!   y_init + 0.9·Δ;
//! - settling time: the last time |y − y_final| equals band·|Δ| (2 % by default);
//! - settling min/max: inf/sup of y over [t_90, ∞), the limit y_final included;
//! - overshoot: 100·max((sup y − y_final)/Δ, 0) %, undershoot: 100·max((y_init − inf y)/Δ, 0) %;
//! - peak: sup |y| over [0, ∞) and the time it is reached (none when it is |y_final|).
//!
//! A response with no steady state (an integrator, an unstable or undamped mode) gets none
//! of these numbers: it is reported as not settled, with the reason.

use super::Modes;
use super::interval::{Interval, Model, bracketed_root};
use super::modal::{Anchor, ModalForm};
use super::ss::StateSpace;
use crate::C64;
use crate::error::Result;
use crate::tf::{DcGain, Tf};

/// Why a response has no settling time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NotSettled {
    /// A pole in the right half-plane.
    Unstable,
    /// A pole on the imaginary axis (other than an integrator): it oscillates forever.
    Undamped,
    /// A pole at the origin: the step response grows without bound.
    Integrating,
    /// Stable, but still outside the band at the end of the simulated horizon (the windowed
    /// metrics of a search, [`crate::sim::window`]; or a DC gain that disagrees with the
    /// realisation's limit).
    Horizon,
    /// So lightly damped that following it until every mode has decayed needs more grid
    /// points than the budget ([`METRIC_BUDGET`]): no metric is given rather than an
    /// aliased one.
    Unresolved,
}

impl NotSettled {
    /// Lower-case name, as printed and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            NotSettled::Unstable => "unstable",
            NotSettled::Undamped => "undamped",
            NotSettled::Integrating => "integrating",
            NotSettled::Horizon => "not settled within the simulated horizon",
            NotSettled::Unresolved => {
                "too lightly damped to resolve exactly within the sample budget"
            }
        }
    }
}

/// The shape of a step response read off its course: the rise, the extremes after it, the
/// overshoot and undershoot, the peak. Times in s, overshoot/undershoot in %.
///
/// Each `Option` is absent for a reason of the response, not of the computation: a response
/// with no net change (y_final = y(0)) has no 10 → 90 % rise, hence no settling min/max and
/// no overshoot/undershoot; a peak that is the steady state itself, approached monotonically,
/// is reached only as t → ∞ and has no time.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// 10 → 90 % rise time.
    pub rise_time: Option<f64>,
    /// Minimum of y after the rise.
    pub settling_min: Option<f64>,
    /// Maximum of y after the rise.
    pub settling_max: Option<f64>,
    /// Overshoot, %.
    pub overshoot: Option<f64>,
    /// Undershoot, %.
    pub undershoot: Option<f64>,
    /// Peak |y|.
    pub peak: f64,
    /// Time of the peak; `None` when the peak is the steady state itself, approached
    /// monotonically and reached only as t → ∞.
    pub peak_time: Option<f64>,
}

impl Shape {
    /// The shape of a response from y0 to y_final whose extremes are `max` and `min`
    /// (value, time): the peak is the larger |extreme|, at its time; the overshoot is the
    /// excursion beyond y_final in the step's direction and the undershoot the excursion
    /// before y0 against it, in % of |y_final − y0| (an excursion within `eps` is 0; both
    /// `None` for a zero step). The one place both step-metric paths compute them.
    pub(crate) fn from_extremes(
        rise_time: Option<f64>,
        (settling_min, settling_max): (Option<f64>, Option<f64>),
        (max, min): ((f64, f64), (f64, f64)),
        (y0, yf): (f64, f64),
        eps: f64,
    ) -> Shape {
        let delta = yf - y0;
        let (peak, peak_time) = if max.0.abs() >= min.0.abs() {
            (max.0.abs(), max.1)
        } else {
            (min.0.abs(), min.1)
        };
        let (toward, away) = if delta < 0.0 {
            (min.0, max.0)
        } else {
            (max.0, min.0)
        };
        let dir = delta.signum();
        let pct = |excess: f64| {
            if excess <= eps {
                0.0
            } else {
                100.0 * excess / delta.abs()
            }
        };
        let (overshoot, undershoot) = if delta != 0.0 {
            (Some(pct(dir * (toward - yf))), Some(pct(dir * (y0 - away))))
        } else {
            (None, None)
        };
        Shape {
            rise_time,
            settling_min,
            settling_max,
            overshoot,
            undershoot,
            peak,
            peak_time: Some(peak_time),
        }
    }
}

/// The step-response metrics: a response settles into the band, with its settling time,
/// steady state and shape; or it does not, with the reason. A settled response without a
/// settling time, or an unsettled one without a reason, cannot be written.
#[derive(Debug, Clone, PartialEq)]
pub enum StepInfo {
    /// The response enters the band and stays in it.
    Settled {
        /// Settling time to the band, s.
        settling_time: f64,
        /// Steady-state value y_final (from the DC gain).
        steady_state: f64,
        /// Rise, extremes and peak.
        shape: Shape,
        /// The band used (fraction of |Δ|).
        band: f64,
    },
    /// The response does not settle (or not within what was followed of it).
    Unsettled {
        /// Why.
        reason: NotSettled,
        /// Steady-state value y_final; +∞/−∞ for an integrating response, `None` when there
        /// is none (unstable, undamped) or none was computed.
        steady_state: Option<f64>,
        /// What a finite horizon showed before it ended ([`NotSettled::Horizon`] of the
        /// windowed metrics of a search, [`crate::sim::window`]: they steer the search);
        /// `None` for the exact metrics, which give no number for a response that does not
        /// settle.
        within_horizon: Option<Shape>,
        /// The band used (fraction of |Δ|).
        band: f64,
    },
}

impl StepInfo {
    /// The metrics of a response that does not settle: none, only the steady state if any.
    pub fn unsettled(reason: NotSettled, steady_state: Option<f64>, band: f64) -> StepInfo {
        StepInfo::Unsettled {
            reason,
            steady_state,
            within_horizon: None,
            band,
        }
    }

    /// `true` when the response settles into the band.
    pub fn is_settled(&self) -> bool {
        matches!(self, StepInfo::Settled { .. })
    }

    /// Why the response does not settle; `None` when it does.
    pub fn not_settled(&self) -> Option<NotSettled> {
        match self {
            StepInfo::Settled { .. } => None,
            StepInfo::Unsettled { reason, .. } => Some(*reason),
        }
    }

    /// The band used (fraction of |Δ|).
    pub fn band(&self) -> f64 {
        match self {
            StepInfo::Settled { band, .. } | StepInfo::Unsettled { band, .. } => *band,
        }
    }

    /// Settling time to the band, s; `None` when the response does not settle.
    pub fn settling_time(&self) -> Option<f64> {
        match self {
            StepInfo::Settled { settling_time, .. } => Some(*settling_time),
            StepInfo::Unsettled { .. } => None,
        }
    }

    /// Steady-state value y_final; +∞/−∞ for an integrating response, `None` when there is
    /// none.
    pub fn steady_state(&self) -> Option<f64> {
        match self {
            StepInfo::Settled { steady_state, .. } => Some(*steady_state),
            StepInfo::Unsettled { steady_state, .. } => *steady_state,
        }
    }

    /// The shape of a settled response, or what a finite horizon showed of an unsettled one.
    pub fn shape(&self) -> Option<&Shape> {
        match self {
            StepInfo::Settled { shape, .. } => Some(shape),
            StepInfo::Unsettled { within_horizon, .. } => within_horizon.as_ref(),
        }
    }

    /// 10 → 90 % rise time, s.
    pub fn rise_time(&self) -> Option<f64> {
        self.shape().and_then(|s| s.rise_time)
    }

    /// Minimum of y after the rise.
    pub fn settling_min(&self) -> Option<f64> {
        self.shape().and_then(|s| s.settling_min)
    }

    /// Maximum of y after the rise.
    pub fn settling_max(&self) -> Option<f64> {
        self.shape().and_then(|s| s.settling_max)
    }

    /// Overshoot, %.
    pub fn overshoot(&self) -> Option<f64> {
        self.shape().and_then(|s| s.overshoot)
    }

    /// Undershoot, %.
    pub fn undershoot(&self) -> Option<f64> {
        self.shape().and_then(|s| s.undershoot)
    }

    /// Peak |y|.
    pub fn peak(&self) -> Option<f64> {
        self.shape().map(|s| s.peak)
    }

    /// Time of the peak, s (see [`Shape::peak_time`]).
    pub fn peak_time(&self) -> Option<f64> {
        self.shape().and_then(|s| s.peak_time)
    }
}

/// The most grid points the exact metrics may visit for one response. The grid resolves
/// every mode while it is alive (ω·h ≤ 1/4) and runs until every mode has decayed by e⁻⁴⁸,
/// so a mode of damping ζ costs about 200/ζ points: ζ below ≈ 1e-5 is refused as
/// [`NotSettled::Unresolved`] instead of being aliased. Memory does not grow with it.
pub const METRIC_BUDGET: usize = 20_000_000;

/// A mode has decayed to rounding (relative to its amplitude) after this many time
/// constants: e⁻⁴⁸ ≈ 1.4e-21.
const DEATH: f64 = 48.0;

/// Grid resolution: ω·h at most this for every mode still alive.
const RESOLUTION: f64 = 0.25;

/// Buffers of the exact step metrics, reused across calls (a tuner evaluating thousands of
/// controllers allocates them once). `StepWorkspace::default()` is an empty one.
#[derive(Debug, Clone, Default)]
pub struct StepWorkspace {
    phi: Vec<f64>,
    x_phi: Vec<f64>,
    g: Vec<f64>,
    tmp: Vec<f64>,
    x: Vec<f64>,
    nx: Vec<f64>,
    exit_x: Vec<f64>,
    c: Vec<f64>,
    ca: Vec<f64>,
    segments: Vec<(f64, f64)>,
    modes: Vec<(f64, f64)>,
    plan: Vec<Segment>,
    /// The modal form of the response, one [`Mode`] per pole ([`Envelope`]).
    modal: Vec<Mode>,
    /// The Markov parameters and the modal form of the fast path ([`super::modal`]).
    markov: Vec<f64>,
    form: ModalForm,
    /// The last call's metrics came from the modal form.
    modal_path: bool,
    /// The most grid points a call may plan ([`StepWorkspace::set_grid_budget`]); 0: the
    /// default, [`METRIC_BUDGET`].
    grid_budget: usize,
    /// The grid points the last call planned (0 when it answered without a grid).
    grid_points: usize,
}

impl StepWorkspace {
    /// Whether the last [`step_metrics`] with this workspace answered from the modal form
    /// (`false`: from its grid, or it returned before either).
    pub fn used_modal_form(&self) -> bool {
        self.modal_path
    }

    /// Plan at most `points` grid points per call (clamped to [`METRIC_BUDGET`]): a response
    /// needing more is answered as [`NotSettled::Unresolved`]. For a caller that would rather
    /// skip a costly response than follow it (a tuner's search).
    pub fn set_grid_budget(&mut self, points: usize) {
        self.grid_budget = points.min(METRIC_BUDGET);
    }

    /// The grid points the last call planned: its cost (0 when it answered without a grid).
    pub fn grid_points(&self) -> usize {
        self.grid_points
    }
}

/// One uniform piece of the metrics' grid: step h = h0·2^k, `count` steps from `start`, `w`
/// the fastest |pole| still alive there.
#[derive(Debug, Clone, Copy)]
struct Segment {
    k: u32,
    h: f64,
    count: usize,
    start: f64,
    w: f64,
}

/// The exact step metrics of output `output` of `sys` for a unit step into input `input`
/// from rest (other inputs zero). `channel` is that channel's transfer function, for the
/// steady state (its DC gain) and the modal form; the poles of the realisation decide
/// stability, hidden modes included.
///
/// The metrics do not depend on any user grid: the response is followed on a grid of its
/// own, piecewise uniform, whose step resolves the fastest mode still alive (ω·h ≤ 1/4) and
/// grows as fast modes die. At each grid point y and y' = C·(A·x + B·u) are known exactly;
/// every interval where y' changes sign (the first included, with the sign of the first
/// non-zero derivative at t = 0) holds an extremum, refined as the root of y' in continuous
/// time whenever it could change a metric.
///
/// Where the grid stops: as soon as the modal form y(t) = y_f + Σ r_i·e^{p_i·t} (partial
/// fractions of `channel`, checked against the grid) bounds |y − y_f| beyond the current
/// point below the band and below the extremes found so far (`Envelope::done`): nothing
/// after it can change a metric, so the metrics are those of the whole [0, ∞) — bit for bit
/// those the grid would give if followed further. Without a usable modal form (a repeated
/// pole, a hidden mode) the grid runs until every mode has decayed by e⁻⁴⁸, beyond which the
/// response is within rounding of y_final, so suprema over [t, ∞) are max(found, y_final).
pub fn step_metrics(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    band: f64,
    ws: &mut StepWorkspace,
) -> Result<StepInfo> {
    metrics(sys, (input, output), channel, band, ws, Path::Either)
}

/// [`step_metrics`] on its grid alone, never from the modal form: the independent path the
/// modal form's metrics are checked against (tests, benchmarks). Same definitions, same
/// results to rounding.
pub fn step_metrics_on_grid(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    band: f64,
    ws: &mut StepWorkspace,
) -> Result<StepInfo> {
    metrics(sys, (input, output), channel, band, ws, Path::Grid)
}

/// [`step_metrics`] from the modal form alone: `None` when the form cannot be trusted (where
/// `step_metrics` would follow its grid). A response that does not settle (unstable,
/// integrating, undamped) is answered as such. The cost is that of the form's searches,
/// whatever the time scales: for a caller that would rather skip a response than follow a
/// fine grid (a tuner's search).
pub fn step_metrics_modal(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    band: f64,
    ws: &mut StepWorkspace,
) -> Result<Option<StepInfo>> {
    match metrics(sys, (input, output), channel, band, ws, Path::ModalOnly) {
        Ok(i) if i.not_settled() == Some(NotSettled::Unresolved) && !ws.modal_path => Ok(None),
        Ok(i) => Ok(Some(i)),
        Err(e) => Err(e),
    }
}

/// Which way [`metrics`] may answer.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Path {
    /// The modal form when trusted, else the grid.
    Either,
    /// The grid only.
    Grid,
    /// The modal form only (else Unresolved, with `modal_path` false).
    ModalOnly,
}

fn metrics(
    sys: &StateSpace,
    (input, output): (usize, usize),
    channel: &Tf,
    band: f64,
    ws: &mut StepWorkspace,
    path: Path,
) -> Result<StepInfo> {
    ws.modal_path = false;
    ws.grid_points = 0;
    sys.check_channel(input, output)?;
    let poles = sys.poles()?;
    let yf = match steady_state(&poles, channel) {
        Ok(yf) => yf,
        Err((reason, steady)) => return Ok(StepInfo::unsettled(reason, steady, band)),
    };
    let n = sys.states();
    let mut u = vec![0.0; sys.inputs()];
    u[input] = 1.0;
    ws.c.clear();
    ws.c.extend((0..n).map(|j| sys.c()[(output, j)]));
    let bu: Vec<f64> = (0..n).map(|i| sys.b()[(i, input)]).collect();
    let a: Vec<f64> = (0..n * n).map(|e| sys.a()[(e / n, e % n)]).collect();
    let du = sys.d()[(output, input)];
    if path != Path::Grid
        && let Some(info) = from_modal_form(ws, (&a, &bu, du), &poles, channel, yf, band)
    {
        ws.modal_path = true;
        return Ok(info);
    }
    if path == Path::ModalOnly {
        return Ok(StepInfo::unsettled(NotSettled::Unresolved, Some(yf), band));
    }
    if !plan_grid(&poles, ws) {
        return Ok(StepInfo::unsettled(NotSettled::Unresolved, Some(yf), band));
    }
    let ca = sys.c().row(output) * sys.a();
    ws.ca.clear();
    ws.ca.extend(ca.iter().copied());
    let cbu = dot(&ws.c, &bu);
    let eval = Evaluator {
        sys,
        u: &u,
        output,
        model: std::cell::OnceCell::new(),
        a: &a,
        bu: &bu,
        c: ws.c.clone(),
        du,
    };
    let start = Start {
        y0: du,
        yf,
        dy0: cbu,
        first_sign: first_markov_sign(&eval, cbu),
        band,
    };
    let delta = yf - du;
    let mut modal = std::mem::take(&mut ws.modal);
    let envelope = if delta != 0.0 {
        Envelope::of(channel, &poles, &start, &mut modal)
    } else {
        None
    };
    let scale = if delta != 0.0 {
        delta.abs()
    } else {
        // No net change: the band is relative to the largest excursion, found first.
        let tr = follow(ws, &eval, &start, f64::INFINITY, None);
        (tr.gmax.0 - yf).max(yf - tr.gmin.0)
    };
    let tr = follow(ws, &eval, &start, scale, envelope.as_ref());
    ws.modal = modal;
    Ok(tr.finish(&eval, &ws.exit_x, band))
}

/// The metrics from the modal form ([`super::modal`]), when it can be trusted and its searches
/// stay within their budget; `None` sends the response to the grid. `(a, bu, du)`: A
/// row-major, B·u and D·u of the channel (C is `ws.c`).
fn from_modal_form(
    ws: &mut StepWorkspace,
    (a, bu, du): (&[f64], &[f64], f64),
    poles: &[C64],
    channel: &Tf,
    yf: f64,
    band: f64,
) -> Option<StepInfo> {
    let n = bu.len();
    let delta = yf - du;
    if delta == 0.0 || n == 0 {
        return None;
    }
    // Markov parameters m_0..m_{n+8}: m_0 = y(0) − y_f, m_k = C·A^{k−1}·B·u; the first n + 1
    // determine the form (they are checked), the others bound y' near t = 0.
    ws.markov.clear();
    ws.markov.push(du - yf);
    ws.tmp.clear();
    ws.tmp.extend_from_slice(bu);
    ws.nx.clear();
    ws.nx.resize(n, 0.0);
    for _ in 0..n + MARKOV_EXTRA {
        ws.markov.push(dot(&ws.c, &ws.tmp));
        for (i, o) in ws.nx.iter_mut().enumerate() {
            *o = dot(&a[i * n..(i + 1) * n], &ws.tmp);
        }
        std::mem::swap(&mut ws.tmp, &mut ws.nx);
    }
    let mut form = std::mem::take(&mut ws.form);
    let anchor = Anchor {
        y0: du,
        yf,
        markov: &ws.markov,
        checked: n + 1,
    };
    let scale = delta.abs();
    let found = if form.build(channel.num(), channel.den(), poles, &anchor) {
        let mut tr = Tracker::new(du, yf, delta, band * scale, true, scale);
        // Excursions within the form's rounding are none.
        tr.eps = tr.eps.max(form.noise());
        form.metrics(&anchor, band * scale, tr.eps).map(|f| (f, tr))
    } else {
        None
    };
    ws.form = form;
    let (f, mut tr) = found?;
    tr.t10 = Some(f.t10);
    tr.t90 = Some(f.t90);
    (tr.gmax, tr.gmin, tr.smax, tr.smin) = (f.gmax, f.gmin, f.smax, f.smin);
    Some(StepInfo::Settled {
        settling_time: f.settling_time,
        steady_state: yf,
        shape: tr.shape(),
        band,
    })
}

/// How near the axis, relative to the fastest pole, a computed pole must lie for its side of
/// the axis to be checked by the certified count ([`unstable_by_count`]): 1000 times the
/// rounding tolerance of the pole classification (64·n·ε·ω_max, [`Modes`]).
const NEAR_AXIS: f64 = 1000.0 * 64.0 * f64::EPSILON;

/// The channel's denominator has a root in the right half-plane by the certified (or exact)
/// count of [`crate::stability::analyze`], checked only when a computed pole lies within
/// [`NEAR_AXIS`]·n·ω_max of the axis, where the eigenvalues' rounding may have moved it
/// across: 1e12/((s + 1e12)(s² − 0.002 s + 1)) has poles +0.001 ± j, which the eigenvalues
/// of its realisation put on the stable side, and `step` reported "not settled within the
/// horizon" with a steady state of 1.
fn unstable_by_count(poles: &[C64], channel: &Tf) -> bool {
    let omega_max = poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let near = NEAR_AXIS * poles.len() as f64 * omega_max;
    if !poles.iter().any(|z| z.re.abs() <= near) {
        return false;
    }
    crate::stability::analyze(channel.den()).is_ok_and(|s| s.rhp_roots.is_some_and(|k| k > 0))
}

/// y_final of a response that settles, or why it does not (unstable, integrating, undamped)
/// with the steady state it has, if any.
fn steady_state(
    poles: &[C64],
    channel: &Tf,
) -> std::result::Result<f64, (NotSettled, Option<f64>)> {
    let modes = Modes::of(poles);
    if modes.max_real > 0.0 || modes.repeated_on_axis || unstable_by_count(poles, channel) {
        return Err((NotSettled::Unstable, None));
    }
    let yf = match channel.dc_gain() {
        DcGain::Finite(g) => g,
        DcGain::Differentiating { .. } => 0.0,
        DcGain::Integrating { gain, .. } => {
            return Err((NotSettled::Integrating, Some(gain.signum() * f64::INFINITY)));
        }
    };
    if modes.undamped {
        return Err((NotSettled::Undamped, None));
    }
    if !yf.is_finite() {
        return Err((NotSettled::Unstable, None));
    }
    Ok(yf)
}

/// The grid's segments into `ws.plan`: per segment the fastest alive |pole| sets the step
/// (powers of two of the first step, so each segment's Φ is doubled from the previous
/// one's), until every mode has decayed by e⁻⁴⁸. Every decaying pole counts, however slow
/// next to the fastest (a separation of 1e12 is a real slow mode when the DC gain is
/// finite). `false` when the grid would exceed the workspace's budget
/// ([`StepWorkspace::set_grid_budget`], by default [`METRIC_BUDGET`]).
fn plan_grid(poles: &[C64], ws: &mut StepWorkspace) -> bool {
    ws.modes.clear();
    ws.modes.extend(
        poles
            .iter()
            .filter(|p| p.re < 0.0)
            .map(|p| (DEATH / -p.re, p.norm())),
    );
    ws.modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    ws.segments.clear();
    let mut fastest = 0.0_f64;
    for i in (0..ws.modes.len()).rev() {
        fastest = fastest.max(ws.modes[i].1);
        ws.modes[i].1 = fastest;
    }
    for &(end, w) in &ws.modes {
        match ws.segments.last_mut() {
            // A slower step only pays when it is 4× coarser.
            Some(last) if w * 4.0 > last.1 => last.0 = end,
            _ => ws.segments.push((end, w)),
        }
    }
    if ws.segments.is_empty() {
        ws.segments.push((1.0, 1.0));
    }
    let h0 = 2f64.powi((RESOLUTION / ws.segments[0].1).log2().floor() as i32);
    let mut total = 1.0;
    let mut start = 0.0;
    ws.plan.clear();
    for &(end, w) in &ws.segments {
        let k = ((RESOLUTION / w / h0).log2().floor().max(0.0)) as u32;
        let h = h0 * 2f64.powi(k as i32);
        let count = ((end - start) / h).ceil().max(1.0);
        total += count;
        ws.plan.push(Segment {
            k,
            h,
            count: count as usize,
            start,
            w,
        });
        start += count * h;
    }
    let budget = if ws.grid_budget == 0 {
        METRIC_BUDGET
    } else {
        ws.grid_budget
    };
    let ok = total <= budget as f64 && h0.is_finite() && h0 > 0.0 && start.is_finite();
    ws.grid_points = if ok { total as usize } else { 0 };
    ok
}

/// The sign of y' just after 0: that of the first non-zero Markov parameter C·A^j·B·u.
fn first_markov_sign(ev: &Evaluator<'_>, cbu: f64) -> f64 {
    let n = ev.bu.len();
    let mut first_sign = cbu;
    let mut v = ev.bu.to_vec();
    let mut av = vec![0.0; n];
    for _ in 0..n {
        if first_sign != 0.0 {
            break;
        }
        for (i, o) in av.iter_mut().enumerate() {
            *o = dot(&ev.a[i * n..(i + 1) * n], &v);
        }
        first_sign = dot(&ev.c, &av);
        std::mem::swap(&mut v, &mut av);
    }
    first_sign
}

/// The start of the response: y(0) = D·u, y_final, y'(0+) = C·B·u and the sign of the first
/// non-zero derivative at 0.
struct Start {
    y0: f64,
    yf: f64,
    dy0: f64,
    first_sign: f64,
    band: f64,
}

/// Markov parameters beyond the n + 1 that determine the modal form, for its bound on y'
/// near t = 0.
const MARKOV_EXTRA: usize = 8;

/// How often (grid points) the grid asks the modal bound whether it may stop.
const STOP_CHECK: usize = 64;

/// One pass over the grid, the band relative to `scale`; with an envelope it stops as soon as
/// the rest cannot change a metric.
fn follow(
    ws: &mut StepWorkspace,
    eval: &Evaluator<'_>,
    s: &Start,
    scale: f64,
    envelope: Option<&Envelope<'_>>,
) -> Tracker {
    let n = eval.bu.len();
    let (y0, yf, delta) = (s.y0, s.yf, s.yf - s.y0);
    let mut tr = Tracker::new(y0, yf, delta, s.band * scale, delta != 0.0, scale);
    // Each grid value is C·x of an n-state propagation: its rounding grows with n (a
    // 45-fold pole's step showed an "overshoot" of 2e-14 of the step), so an excursion
    // within 8·n·ε of the scale is none.
    tr.eps *= n.max(1) as f64;
    ws.x.clear();
    ws.x.resize(n, 0.0);
    ws.nx.clear();
    ws.nx.resize(n, 0.0);
    // y'(0+) = 0: the first interval carries the sign of the first non-zero derivative.
    let dy0 = if s.dy0 == 0.0 {
        s.first_sign.signum() * f64::MIN_POSITIVE
    } else {
        s.dy0
    };
    let (mut ya, mut dya) = (y0, dy0);
    let mut level = None;
    for si in 0..ws.plan.len() {
        let Segment {
            k,
            h,
            count,
            start,
            w,
        } = ws.plan[si];
        // E = Φ(h) − I and g = Γ(h)·u, doubled from the previous segment's (E ← 2E + E²,
        // g ← 2g + E·g): kept as Φ − I, the slow modes' 1 − e^{−σ·h} keep their digits.
        match level {
            Some(l) => {
                for _ in l..k {
                    double(&mut ws.phi, &mut ws.g, &mut ws.tmp, n);
                }
            }
            None => expm1(eval.a, eval.bu, n, h, &mut ws.phi, &mut ws.g, &mut ws.tmp),
        }
        level = Some(k);
        ws.x_phi.clear();
        ws.x_phi.extend_from_slice(&ws.phi);
        for i in 0..n {
            ws.x_phi[i * n + i] += 1.0;
        }
        let mut ta = start;
        for i in 0..count {
            let (cy, cdy) = advance(&ws.x_phi, &ws.g, &ws.c, &ws.ca, &ws.x, &mut ws.nx);
            let (yb, dyb) = (eval.du + cy, s.dy0 + cdy);
            let tb = start + (i + 1) as f64 * h;
            let sa = dya;
            // Most intervals change nothing: no turn of y, no new extreme, the rise
            // measured, the band status unchanged. Only the others are examined.
            if !tr.monotone(sa, dyb, yb, tb) {
                tr.interval(eval, &mut ws.exit_x, &ws.x, (ta, h, w), (ya, sa), (yb, dyb));
            }
            std::mem::swap(&mut ws.x, &mut ws.nx);
            (ya, dya, ta) = (yb, dyb, tb);
            if i % STOP_CHECK == STOP_CHECK - 1 && envelope.is_some_and(|e| e.done(tb, yb, &tr)) {
                return tr;
            }
        }
    }
    tr
}

/// One term r·e^{p·t} of the modal form, split into the parts the stop check needs at every
/// use: p = σ + jω, r = re + j·im and |r|, computed once.
#[derive(Debug, Clone, Copy)]
struct Mode {
    sigma: f64,
    omega: f64,
    re: f64,
    im: f64,
    size: f64,
}

impl Mode {
    fn new(p: C64, r: C64) -> Mode {
        Mode {
            sigma: p.re,
            omega: p.im,
            re: r.re,
            im: r.im,
            size: r.norm(),
        }
    }

    /// (|r|·e^{σt}, Re r·e^{p·t}) from one exponential (and one sin_cos for a complex pole).
    #[inline]
    fn at(&self, t: f64) -> (f64, f64) {
        let e = (self.sigma * t).exp();
        let value = if self.omega == 0.0 {
            self.re * e
        } else {
            let (s, c) = (self.omega * t).sin_cos();
            e * (self.re * c - self.im * s)
        };
        (self.size * e, value)
    }
}

/// The modal form of a step response, y(t) = y_f + Σ r_i·e^{p_i·t} with
/// r_i = N(p_i)/(p_i·D'(p_i)) (partial fractions of the channel N/D over its simple poles):
/// its envelope Σ |r_i|·e^{Re p_i·t} bounds |y(t') − y_f| for every t' ≥ t, which tells the
/// grid when the rest of the response can no longer change a metric.
struct Envelope<'a> {
    terms: &'a [Mode],
    yf: f64,
    /// The slowest mode, when it is real and strictly slower than every other: once it
    /// dominates the envelope of the others, y − y_f keeps its sign for good.
    dominant: Option<usize>,
    /// Rounding of y, below which the grid and the modal form need not agree.
    noise: f64,
}

/// The envelope is trusted to this relative margin (the residues carry the rounding of the
/// poles; the modal form is checked against the grid to 1e-6 of the envelope at each use).
const ENVELOPE_MARGIN: f64 = 1e-3;

impl<'a> Envelope<'a> {
    /// The modal form of `channel` at the realisation's `poles`, if every pole is simple (a
    /// finite residue), the channel has them all (no hidden mode) and the form reproduces
    /// the realisation's y(0) and y'(0+).
    fn of(
        channel: &Tf,
        poles: &[C64],
        s: &Start,
        terms: &'a mut Vec<Mode>,
    ) -> Option<Envelope<'a>> {
        let (num, den) = (channel.num(), channel.den());
        if den.degree() != Some(poles.len()) || den.coeff(0) == 0.0 || poles.is_empty() {
            return None;
        }
        let dd = den.derivative();
        terms.clear();
        let (mut size, mut slope, mut f0, mut d0) = (0.0, 0.0, 0.0, 0.0);
        for &p in poles {
            let r = num.eval_complex(p) / (p * dd.eval_complex(p));
            if !(r.re.is_finite() && r.im.is_finite() && p.re < 0.0) {
                return None;
            }
            size += r.norm();
            slope += (p * r).norm();
            f0 += r.re;
            d0 += (p * r).re;
            terms.push(Mode::new(p, r));
        }
        let delta = s.yf - s.y0;
        let consistent = (f0 + delta).abs() <= 1e-9 * size.max(delta.abs())
            && (d0 - s.dy0).abs() <= 1e-9 * slope.max(s.dy0.abs());
        if !consistent {
            return None;
        }
        let slowest =
            (0..terms.len()).max_by(|&i, &j| terms[i].sigma.total_cmp(&terms[j].sigma))?;
        let sigma = terms[slowest].sigma;
        let alone = terms
            .iter()
            .enumerate()
            .all(|(i, m)| i == slowest || m.sigma < sigma - 1e-9 * sigma.abs());
        Some(Envelope {
            terms,
            yf: s.yf,
            dominant: (terms[slowest].omega == 0.0 && alone).then_some(slowest),
            noise: 64.0 * f64::EPSILON * s.yf.abs().max(s.y0.abs()).max(delta.abs()),
        })
    }

    /// Whether nothing after grid point t (where y = `y`) can change a metric of the
    /// tracker: the rise measured, inside the band, and no later value beyond the extremes
    /// found (a bounded excursion, or y − y_f of one sign for good on the side where the
    /// extreme is y_final itself).
    fn done(&self, t: f64, y: f64, tr: &Tracker) -> bool {
        if tr.t90.is_none() || tr.out_last {
            return false;
        }
        let (mut env, mut dev) = (0.0, 0.0);
        let mut lead = 0.0;
        for (i, m) in self.terms.iter().enumerate() {
            let (a, value) = m.at(t);
            env += a;
            if Some(i) == self.dominant {
                lead = a;
            }
            dev += value;
        }
        // The modal form must reproduce the grid where it is used.
        if (dev - (y - self.yf)).abs() > 1e-6 * env + self.noise {
            return false;
        }
        let bound = (1.0 + ENVELOPE_MARGIN) * env + self.noise;
        // The sign of y − y_f for good: the slowest mode outweighs all the others (their
        // ratio to it only falls).
        let sign = match self.dominant {
            Some(d) if lead > (1.0 + ENVELOPE_MARGIN) * (env - lead) + self.noise => {
                self.terms[d].re.signum()
            }
            _ => 0.0,
        };
        let up = sign < 0.0 || bound < tr.smax.0 - self.yf;
        let down = sign > 0.0 || bound < self.yf - tr.smin.0;
        bound < tr.limit && up && down
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// x' = Φ·x + g; returns (C·x', (C·A)·x'). Unrolled for up to eight states.
#[inline]
fn advance(phi: &[f64], g: &[f64], c: &[f64], ca: &[f64], x: &[f64], nx: &mut [f64]) -> (f64, f64) {
    macro_rules! fixed {
        ($($n:literal),*) => {
            match x.len() {
                $($n => advance_n::<$n>(phi, g, c, ca, x, nx),)*
                n => {
                    for (i, o) in nx.iter_mut().enumerate() {
                        *o = g[i] + dot(&phi[i * n..(i + 1) * n], x);
                    }
                    (dot(c, nx), dot(ca, nx))
                }
            }
        };
    }
    fixed!(1, 2, 3, 4, 5, 6, 7, 8)
}

#[inline(always)]
fn advance_n<const N: usize>(
    phi: &[f64],
    g: &[f64],
    c: &[f64],
    ca: &[f64],
    x: &[f64],
    nx: &mut [f64],
) -> (f64, f64) {
    let x: &[f64; N] = x.try_into().expect("N states");
    let mut out = [0.0; N];
    for (i, o) in out.iter_mut().enumerate() {
        let row: &[f64; N] = phi[i * N..(i + 1) * N].try_into().expect("row");
        let mut s = g[i];
        for j in 0..N {
            s += row[j] * x[j];
        }
        *o = s;
    }
    nx[..N].copy_from_slice(&out);
    let (mut y, mut dy) = (0.0, 0.0);
    for i in 0..N {
        y += c[i] * out[i];
        dy += ca[i] * out[i];
    }
    (y, dy)
}

/// E ← 2E + E², g ← 2g + E·g: Φ = I + E and g = Γ·u for twice the step.
fn double(e: &mut [f64], g: &mut [f64], tmp: &mut Vec<f64>, n: usize) {
    tmp.clear();
    tmp.resize(n * n + n, 0.0);
    for i in 0..n {
        for j in 0..n {
            tmp[i * n + j] =
                2.0 * e[i * n + j] + (0..n).map(|l| e[i * n + l] * e[l * n + j]).sum::<f64>();
        }
        tmp[n * n + i] = 2.0 * g[i] + (0..n).map(|l| e[i * n + l] * g[l]).sum::<f64>();
    }
    e.copy_from_slice(&tmp[..n * n]);
    g.copy_from_slice(&tmp[n * n..]);
}

/// E = e^{A·h} − I and g = ∫₀ʰ e^{A·τ} dτ·b (A row-major n×n): Taylor series at h/2^s with
/// ‖A‖·h/2^s ≤ 1/2, then s doublings. Kept as Φ − I throughout, so a mode with σ·h ≪ 1
/// keeps its decay to full relative precision (scaling and squaring of Φ itself loses it
/// when fast and slow modes differ by many decades).
fn expm1(
    a: &[f64],
    b: &[f64],
    n: usize,
    h: f64,
    e: &mut Vec<f64>,
    g: &mut Vec<f64>,
    tmp: &mut Vec<f64>,
) {
    let norm = (0..n)
        .map(|i| a[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm * h > 0.5 {
        ((norm * h / 0.5).log2().ceil() as i32).clamp(0, 2000)
    } else {
        0
    };
    let hs = h / 2f64.powi(s);
    // term_j = (A·hs)^j / j! (matrix), v_j = hs^j/j!·A^{j−1}·b.
    e.clear();
    e.resize(n * n, 0.0);
    g.clear();
    g.resize(n, 0.0);
    let mut term: Vec<f64> = (0..n * n)
        .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
        .collect();
    let mut v: Vec<f64> = b.to_vec();
    let mut next = vec![0.0; n * n];
    for j in 1..=40 {
        let f = hs / j as f64;
        // term ← term·A·f ; v ← (j == 1 ? b·hs : A·v·f)
        for r in 0..n {
            for c in 0..n {
                next[r * n + c] = f * (0..n).map(|l| term[r * n + l] * a[l * n + c]).sum::<f64>();
            }
        }
        std::mem::swap(&mut term, &mut next);
        let nv: Vec<f64> = if j == 1 {
            v.iter().map(|x| x * hs).collect()
        } else {
            (0..n)
                .map(|r| f * dot(&a[r * n..(r + 1) * n], &v))
                .collect()
        };
        v = nv;
        let mut size = 0.0_f64;
        for k in 0..n * n {
            e[k] += term[k];
            size = size.max(term[k].abs());
        }
        for k in 0..n {
            g[k] += v[k];
        }
        if j > 2 && size <= 1e-18 * e.iter().fold(0.0_f64, |m, x| m.max(x.abs())) {
            break;
        }
    }
    for _ in 0..s {
        double(e, g, tmp, n);
    }
}

/// The continuous response from a grid point: y, y', y'' at an offset τ.
struct Evaluator<'a> {
    sys: &'a StateSpace,
    u: &'a [f64],
    output: usize,
    model: std::cell::OnceCell<Model>,
    /// A row-major, B·u, row `output` of C, D·u.
    a: &'a [f64],
    bu: &'a [f64],
    c: Vec<f64>,
    du: f64,
}

/// One interval's continuous response.
enum Local<'a> {
    /// Power series, where ‖A‖·h is moderate.
    Series(Interval),
    /// Exact exponentials, where the system is stiff over the interval (fast modes dead).
    Expm(&'a Evaluator<'a>, Vec<f64>),
}

impl Evaluator<'_> {
    fn local(&self, x: &[f64], h: f64) -> Local<'_> {
        let model = self
            .model
            .get_or_init(|| Model::new_unchecked(self.sys, self.output));
        // The series' coefficients grow like ‖A‖^j: outside a moderate range of ‖A‖ they
        // would overflow (time constants of 1e-200 s), where the exponentials do not.
        if model.norm() * h <= 64.0 && (1e-60..1e60).contains(&model.norm()) {
            Local::Series(model.interval_unchecked(x, self.u, h))
        } else {
            Local::Expm(self, x.to_vec())
        }
    }
}

impl Local<'_> {
    /// (y, y', y'') at offset τ.
    fn eval(&self, tau: f64) -> (f64, f64, f64) {
        match self {
            Local::Series(iv) => (iv.value(tau), iv.slope(tau), iv.curvature(tau)),
            Local::Expm(ev, x0) => {
                let n = x0.len();
                let mut x = x0.clone();
                if tau > 0.0 {
                    let (mut e, mut g, mut tmp) = (Vec::new(), Vec::new(), Vec::new());
                    expm1(ev.a, ev.bu, n, tau, &mut e, &mut g, &mut tmp);
                    for (i, xi) in x.iter_mut().enumerate() {
                        *xi += g[i] + dot(&e[i * n..(i + 1) * n], x0);
                    }
                }
                let av = |v: &[f64]| -> Vec<f64> {
                    (0..n).map(|i| dot(&ev.a[i * n..(i + 1) * n], v)).collect()
                };
                let mut xd = av(&x);
                for (v, b) in xd.iter_mut().zip(ev.bu.iter()) {
                    *v += b;
                }
                let xdd = av(&xd);
                (dot(&ev.c, &x) + ev.du, dot(&ev.c, &xd), dot(&ev.c, &xdd))
            }
        }
    }

    /// The root of y' in (0, h), y' having sign `sa` just after 0 and the opposite at h:
    /// Newton steps on y' kept inside a shrinking bracket, bisection when one leaves it.
    fn turn(&self, h: f64, sa: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (0.0, h);
        let mut x = 0.5 * h;
        for _ in 0..200 {
            let (_, d, dd) = self.eval(x);
            if d == 0.0 {
                break;
            }
            if (d > 0.0) == (sa > 0.0) {
                lo = x;
            } else {
                hi = x;
            }
            let mut next = x - d / dd;
            if !next.is_finite() || next <= lo || next >= hi {
                next = 0.5 * (lo + hi);
            }
            let done = (next - x).abs() <= 1e-15 * h.max(x) || hi - lo <= 1e-15 * h;
            x = next;
            if done {
                break;
            }
        }
        (x, self.eval(x).0)
    }

    /// A root of s·(y − level) in [a, b], positive at a and not at b.
    fn crossing(&self, level: f64, s: f64, a: f64, b: f64, h: f64) -> f64 {
        bracketed_root(|t| s * (self.eval(t).0 - level), a, b, h)
    }
}

/// One grid interval under examination: its ends, whether y' turns inside (+1 a maximum, −1
/// a minimum, 0 none) and how far y can go beyond its end values; the continuous response
/// and the interior extremum are computed once, on demand.
struct Probe<'e, 'x> {
    ev: &'e Evaluator<'e>,
    x: &'x [f64],
    ta: f64,
    h: f64,
    dya: f64,
    yb: f64,
    tb: f64,
    kind: f64,
    hi: f64,
    lo: f64,
    ext: Option<(f64, f64)>,
    local: Option<Local<'e>>,
}

impl<'e, 'x> Probe<'e, 'x> {
    fn new(
        ev: &'e Evaluator<'e>,
        x: &'x [f64],
        (ta, h, w): (f64, f64, f64),
        (ya, dya): (f64, f64),
        (yb, dyb): (f64, f64),
        yf: f64,
    ) -> Self {
        let kind = if dya > 0.0 && dyb < 0.0 {
            1.0
        } else if dya < 0.0 && dyb > 0.0 {
            -1.0
        } else {
            0.0
        };
        // How far y can go beyond its end values inside: the triangle of y' (≤ h·max|y'|/2)
        // plus a margin for the curvature of y' at ω·h ≤ 1/4, relative to the local
        // amplitude |y − y_f| + |y'|/ω (a sine's amplitude).
        let (hi, lo) = if kind == 0.0 {
            (ya.max(yb), ya.min(yb))
        } else {
            let amp = ((ya - yf).abs() + dya.abs() / w).max((yb - yf).abs() + dyb.abs() / w);
            let exc = 0.5 * h * dya.abs().max(dyb.abs()) + 0.02 * amp;
            if kind > 0.0 {
                (ya.max(yb) + exc, ya.min(yb))
            } else {
                (ya.max(yb), ya.min(yb) - exc)
            }
        };
        Probe {
            ev,
            x,
            ta,
            h,
            dya,
            yb,
            tb: ta + h,
            kind,
            hi,
            lo,
            ext: None,
            local: None,
        }
    }

    fn local(&mut self) -> &Local<'e> {
        let (ev, x, h) = (self.ev, self.x, self.h);
        self.local.get_or_insert_with(|| ev.local(x, h))
    }

    /// The interior extremum (time, value).
    fn refine(&mut self) -> (f64, f64) {
        if let Some(e) = self.ext {
            return e;
        }
        let (h, dya, ta) = (self.h, self.dya, self.ta);
        let (tau, v) = self.local().turn(h, dya);
        let e = (ta + tau, v);
        self.ext = Some(e);
        e
    }

    /// The crossing of `level` in [a, b] (offsets), s·(y − level) positive at a.
    fn crossing(&mut self, level: f64, s: f64, a: f64, b: f64) -> f64 {
        let h = self.h;
        self.local().crossing(level, s, a, b, h)
    }
}

/// The running facts of one pass over the grid.
struct Tracker {
    y0: f64,
    yf: f64,
    dir: f64,
    limit: f64,
    /// The 10 % and 90 % levels, when the rise is measured.
    levels: Option<(f64, f64)>,
    t10: Option<f64>,
    t90: Option<f64>,
    /// Extremes of y over [0, ∞) (value, time).
    gmax: (f64, f64),
    gmin: (f64, f64),
    /// Extremes of y over [t90, ∞).
    smax: (f64, f64),
    smin: (f64, f64),
    /// The last grid point was outside the band.
    out_last: bool,
    /// The interval of the last exit from the band so far: (t_a, h, from, y' sign at t_a);
    /// its start state is in the workspace.
    exit: Option<(f64, f64, f64, f64)>,
    /// Improvements below this are rounding.
    eps: f64,
}

impl Tracker {
    fn new(y0: f64, yf: f64, delta: f64, limit: f64, rise: bool, scale: f64) -> Tracker {
        let nan = (f64::NAN, f64::NAN);
        Tracker {
            y0,
            yf,
            dir: if delta < 0.0 { -1.0 } else { 1.0 },
            limit,
            levels: rise.then_some((y0 + 0.1 * delta, y0 + 0.9 * delta)),
            t10: None,
            t90: None,
            gmax: (y0, 0.0),
            gmin: (y0, 0.0),
            smax: nan,
            smin: nan,
            out_last: (y0 - yf).abs() > limit,
            exit: None,
            eps: 8.0
                * f64::EPSILON
                * yf.abs()
                    .max(y0.abs())
                    .max(if scale.is_finite() { scale } else { 0.0 }),
        }
    }

    /// An interval with y' of one sign (no interior extremum), the rise measured and the
    /// band status unchanged: all it can change is the extremes, to y_b — what
    /// [`Tracker::interval`] does with it, without its searches. `false` for any other.
    #[inline]
    fn monotone(&mut self, dya: f64, dyb: f64, yb: f64, tb: f64) -> bool {
        let plain = (dya > 0.0) == (dyb > 0.0)
            && dya != 0.0
            && dyb != 0.0
            && self.t90.is_some()
            && ((yb - self.yf).abs() > self.limit) == self.out_last;
        if plain {
            if yb > self.gmax.0 {
                self.gmax = (yb, tb);
            }
            if yb < self.gmin.0 {
                self.gmin = (yb, tb);
            }
            if yb > self.smax.0 {
                self.smax = (yb, tb);
            }
            if yb < self.smin.0 {
                self.smin = (yb, tb);
            }
        }
        plain
    }

    fn above(&self, v: f64, level: f64) -> bool {
        self.dir * (v - level) >= 0.0
    }

    /// One grid interval [t_a, t_a + h] from state `x`: `w` the fastest alive |pole|, y and
    /// y' at both ends. Its extremes, the rise, the extremes after the rise and the band, in
    /// that order (each may use the interior extremum, refined once).
    fn interval(
        &mut self,
        ev: &Evaluator<'_>,
        exit_x: &mut Vec<f64>,
        x: &[f64],
        (ta, h, w): (f64, f64, f64),
        (ya, dya): (f64, f64),
        (yb, dyb): (f64, f64),
    ) {
        let mut p = Probe::new(ev, x, (ta, h, w), (ya, dya), (yb, dyb), self.yf);
        self.extremes(&mut p);
        let fresh90 = self.rise(&mut p);
        if self.t90.is_some() && !fresh90 {
            self.late_extremes(&mut p);
        }
        self.band(&mut p, exit_x);
    }

    /// Extremes over [0, ∞).
    fn extremes(&mut self, p: &mut Probe<'_, '_>) {
        if p.yb > self.gmax.0 {
            self.gmax = (p.yb, p.tb);
        }
        if p.yb < self.gmin.0 {
            self.gmin = (p.yb, p.tb);
        }
        if p.kind > 0.0 && p.hi > self.gmax.0 + self.eps {
            let (t, v) = p.refine();
            if v > self.gmax.0 {
                self.gmax = (v, t);
            }
        }
        if p.kind < 0.0 && p.lo < self.gmin.0 - self.eps {
            let (t, v) = p.refine();
            if v < self.gmin.0 {
                self.gmin = (v, t);
            }
        }
    }

    /// Rise: the first crossings of the 10 % and 90 % levels. `true` when the 90 % level is
    /// crossed in this interval (the extremes after it are then set here).
    fn rise(&mut self, p: &mut Probe<'_, '_>) -> bool {
        let mut fresh90 = false;
        let Some((l10, l90)) = self.levels else {
            return false;
        };
        let (ta, h, yb, tb, kind) = (p.ta, p.h, p.yb, p.tb, p.kind);
        for (which, level) in [(0, l10), (1, l90)] {
            if (which == 0 && self.t10.is_some()) || (which == 1 && self.t90.is_some()) {
                continue;
            }
            let toward = kind * self.dir > 0.0;
            let reach = if toward {
                self.above(if self.dir > 0.0 { p.hi } else { p.lo }, level)
            } else {
                false
            };
            let t = if self.above(yb, level) || reach {
                let (a, b) = if kind == 0.0 {
                    (0.0, h)
                } else {
                    let (te, ve) = p.refine();
                    if toward && self.above(ve, level) {
                        (0.0, te - ta)
                    } else if self.above(yb, level) {
                        if toward { (0.0, te - ta) } else { (te - ta, h) }
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                };
                if a.is_nan() {
                    None
                } else {
                    Some(ta + p.crossing(level, -self.dir, a, b))
                }
            } else {
                None
            };
            let Some(t) = t else { continue };
            if which == 0 {
                self.t10 = Some(t);
                continue;
            }
            self.t90 = Some(t);
            fresh90 = true;
            // [t90, t_b]: y(t90), y_b and an extremum after t90.
            self.smax = if yb > level { (yb, tb) } else { (level, t) };
            self.smin = if yb < level { (yb, tb) } else { (level, t) };
            if kind != 0.0 {
                let (te, ve) = p.refine();
                if te > t {
                    if ve > self.smax.0 {
                        self.smax = (ve, te);
                    }
                    if ve < self.smin.0 {
                        self.smin = (ve, te);
                    }
                }
            }
        }
        fresh90
    }

    /// Extremes over [t90, ∞).
    fn late_extremes(&mut self, p: &mut Probe<'_, '_>) {
        if p.yb > self.smax.0 {
            self.smax = (p.yb, p.tb);
        }
        if p.yb < self.smin.0 {
            self.smin = (p.yb, p.tb);
        }
        if p.kind > 0.0 && p.hi > self.smax.0 + self.eps {
            let (t, v) = p.refine();
            if v > self.smax.0 {
                self.smax = (v, t);
            }
        }
        if p.kind < 0.0 && p.lo < self.smin.0 - self.eps {
            let (t, v) = p.refine();
            if v < self.smin.0 {
                self.smin = (v, t);
            }
        }
    }

    /// Settling: the interval of the last exit from the band.
    fn band(&mut self, p: &mut Probe<'_, '_>, exit_x: &mut Vec<f64>) {
        let yf = self.yf;
        let dev = |v: f64| (v - yf).abs();
        if dev(p.yb) > self.limit {
            self.out_last = true;
            self.exit = None;
            return;
        }
        let from = if self.out_last {
            Some(0.0)
        } else if p.kind != 0.0 && (p.hi - yf).max(yf - p.lo) > self.limit {
            let (t, v) = p.refine();
            (dev(v) > self.limit).then_some(t - p.ta)
        } else {
            None
        };
        if let Some(from) = from {
            self.exit = Some((p.ta, p.h, from, p.dya));
            exit_x.clear();
            exit_x.extend_from_slice(p.x);
        }
        self.out_last = false;
    }

    /// The metrics of the pass: settled with its settling time and shape, or not settled
    /// within the grid ([`NotSettled::Horizon`]).
    fn finish(self, ev: &Evaluator<'_>, exit_x: &[f64], band: f64) -> StepInfo {
        let Some(settling_time) = self.settling_time(ev, exit_x) else {
            return StepInfo::unsettled(NotSettled::Horizon, Some(self.yf), band);
        };
        StepInfo::Settled {
            settling_time,
            steady_state: self.yf,
            shape: self.shape(),
            band,
        }
    }

    /// The last time |y − y_final| equals the band, refined in the interval of the last exit
    /// (0 when y never leaves it); `None` when the grid ends outside the band.
    fn settling_time(&self, ev: &Evaluator<'_>, exit_x: &[f64]) -> Option<f64> {
        let yf = self.yf;
        let dev = |v: f64| (v - yf).abs();
        if self.out_last {
            return None;
        }
        let Some((ta, h, from, sa)) = self.exit else {
            return Some(0.0);
        };
        let l = ev.local(exit_x, h);
        let (_, dyb, _) = l.eval(h);
        let turn = (sa > 0.0 && dyb < 0.0) || (sa < 0.0 && dyb > 0.0);
        let (a, start_v) = match turn.then(|| l.turn(h, sa)) {
            Some((te, ve)) if te > from && dev(ve) > self.limit => (te, ve),
            _ => (from, l.eval(from).0),
        };
        let s = if start_v > yf { 1.0 } else { -1.0 };
        let b = match turn.then(|| l.turn(h, sa)) {
            Some((te, _)) if te > a => te,
            _ => h,
        };
        let b = if dev(l.eval(b).0) > self.limit { h } else { b };
        Some(ta + l.crossing(yf + s * self.limit, s, a, b, h))
    }

    /// Rise, extremes after it, overshoot/undershoot and peak of a settled response.
    fn shape(&self) -> Shape {
        let yf = self.yf;
        let dev = |v: f64| (v - yf).abs();
        // Beyond the grid y is within rounding of y_final: the suprema over [t, ∞) include it.
        let snap = |v: f64| if dev(v) <= self.eps { yf } else { v };
        let (settling_min, settling_max) = match self.t90 {
            Some(_) => (
                Some(snap(self.smin.0.min(yf))),
                Some(snap(self.smax.0.max(yf))),
            ),
            None => (None, None),
        };
        let rise_time = match (self.t10, self.t90) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        let shape = Shape::from_extremes(
            rise_time,
            (settling_min, settling_max),
            (self.gmax, self.gmin),
            (self.y0, yf),
            self.eps,
        );
        if shape.peak <= yf.abs() + self.eps {
            // The supremum is the steady state, approached and reached only as t → ∞.
            return Shape {
                peak: yf.abs(),
                peak_time: None,
                ..shape
            };
        }
        shape
    }
}
