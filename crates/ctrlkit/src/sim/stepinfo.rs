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
use super::ss::StateSpace;
use crate::error::{Error, Result};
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

/// The step-response metrics. Times in s, overshoot/undershoot in %.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// 10 → 90 % rise time.
    pub rise_time: Option<f64>,
    /// Settling time to the band.
    pub settling_time: Option<f64>,
    /// Minimum of y after the rise.
    pub settling_min: Option<f64>,
    /// Maximum of y after the rise.
    pub settling_max: Option<f64>,
    /// Overshoot, %.
    pub overshoot: Option<f64>,
    /// Undershoot, %.
    pub undershoot: Option<f64>,
    /// Peak |y|.
    pub peak: Option<f64>,
    /// Time of the peak; `None` when the peak is the steady state itself, approached
    /// monotonically and reached only as t → ∞.
    pub peak_time: Option<f64>,
    /// Steady-state value y_final (from the DC gain); +∞/−∞ for an integrating response,
    /// `None` when there is none (unstable, undamped).
    pub steady_state: Option<f64>,
    /// `true` when the response settles into the band.
    pub settled: bool,
    /// Why not, when it does not.
    pub not_settled: Option<NotSettled>,
    /// The band used (fraction of |Δ|).
    pub band: f64,
}

impl StepInfo {
    /// The metrics of a response that does not settle: none, only the steady state if any.
    pub fn unsettled(reason: NotSettled, steady_state: Option<f64>, band: f64) -> StepInfo {
        StepInfo {
            rise_time: None,
            settling_time: None,
            settling_min: None,
            settling_max: None,
            overshoot: None,
            undershoot: None,
            peak: None,
            peak_time: None,
            steady_state,
            settled: false,
            not_settled: Some(reason),
            band,
        }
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
}

/// The exact step metrics of output `output` of `sys` for a unit step into input `input`
/// from rest (other inputs zero). `channel` is that channel's transfer function, for the
/// steady state (its DC gain); the poles of the realisation decide stability, hidden modes
/// included.
///
/// The metrics do not depend on any user grid: the response is followed on a grid of its
/// own, piecewise uniform, whose step resolves the fastest mode still alive (ω·h ≤ 1/4) and
/// grows as fast modes die, until every mode has decayed by e⁻⁴⁸, so a time-scale separation
/// of 1e12 costs a few hundred points per decade of poles, not 1e12. At each grid point y and
/// y' = C·(A·x + B·u) are known exactly; every interval where y' changes sign (the first
/// included, with the sign of the first non-zero derivative at t = 0) holds an extremum,
/// refined as the root of y' in continuous time whenever it could change a metric. Beyond
/// the last point the response is within rounding of y_final, so suprema over [t, ∞) are
/// max(found, y_final) — exact, not read at a horizon.
pub fn step_metrics(
    sys: &StateSpace,
    input: usize,
    output: usize,
    channel: &Tf,
    band: f64,
    ws: &mut StepWorkspace,
) -> Result<StepInfo> {
    let empty = |reason, steady| StepInfo::unsettled(reason, steady, band);
    if input >= sys.inputs() || output >= sys.outputs() {
        return Err(Error::InvalidParameter {
            name: "channel".into(),
            value: format!("input {input}, output {output}"),
            accepted: format!(
                "the system has {} input(s) and {} output(s)",
                sys.inputs(),
                sys.outputs()
            ),
        });
    }
    let poles = sys.poles()?;
    let modes = Modes::of(&poles);
    if modes.max_real > 0.0 {
        return Ok(empty(NotSettled::Unstable, None));
    }
    let yf = match channel.dc_gain() {
        DcGain::Finite(g) => g,
        DcGain::Differentiating { .. } => 0.0,
        DcGain::Integrating { gain, .. } => {
            return Ok(empty(
                NotSettled::Integrating,
                Some(gain.signum() * f64::INFINITY),
            ));
        }
    };
    if modes.undamped {
        return Ok(empty(NotSettled::Undamped, None));
    }
    if !yf.is_finite() {
        return Ok(empty(NotSettled::Unstable, None));
    }
    // The grid: (end time, fastest alive |pole|) per segment. Every decaying pole counts,
    // however slow next to the fastest (a separation of 1e12 is a real slow mode when the DC
    // gain is finite).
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
    let mut plan = Vec::with_capacity(ws.segments.len());
    for &(end, w) in &ws.segments {
        let k = ((RESOLUTION / w / h0).log2().floor().max(0.0)) as u32;
        let h = h0 * 2f64.powi(k as i32);
        let count = ((end - start) / h).ceil().max(1.0);
        total += count;
        plan.push((k, h, count as usize, start, w));
        start += count * h;
    }
    if !(total <= METRIC_BUDGET as f64 && h0.is_finite() && h0 > 0.0 && start.is_finite()) {
        return Ok(empty(NotSettled::Unresolved, Some(yf)));
    }

    let n = sys.states();
    let mut u = vec![0.0; sys.inputs()];
    u[input] = 1.0;
    ws.c.clear();
    ws.c.extend((0..n).map(|j| sys.c()[(output, j)]));
    let ca = sys.c().row(output) * sys.a();
    ws.ca.clear();
    ws.ca.extend(ca.iter().copied());
    let bu: Vec<f64> = (0..n).map(|i| sys.b()[(i, input)]).collect();
    let a: Vec<f64> = (0..n * n).map(|e| sys.a()[(e / n, e % n)]).collect();
    let du = sys.d()[(output, input)];
    let cbu: f64 = ws.c.iter().zip(&bu).map(|(a, b)| a * b).sum();
    let y0 = du;
    // The sign of y' just after 0: that of the first non-zero Markov parameter C·A^j·B·u.
    let mut first_sign = cbu;
    let mut v = bu.clone();
    for _ in 0..n {
        if first_sign != 0.0 {
            break;
        }
        let av: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| sys.a()[(i, j)] * v[j]).sum())
            .collect();
        first_sign = ws.c.iter().zip(&av).map(|(a, b)| a * b).sum();
        v = av;
    }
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
    let delta = yf - y0;
    let run = |ws: &mut StepWorkspace, scale: f64, rise: bool| -> Tracker {
        let mut tr = Tracker::new(y0, yf, delta, band * scale, rise, scale);
        ws.x.clear();
        ws.x.resize(n, 0.0);
        ws.nx.clear();
        ws.nx.resize(n, 0.0);
        let (mut ya, mut dya) = (y0, cbu);
        let mut first = true;
        let mut level = None;
        for &(k, h, count, start, w) in &plan {
            // E = Φ(h) − I and g = Γ(h)·u, doubled from the previous segment's (E ← 2E + E²,
            // g ← 2g + E·g): kept as Φ − I, the slow modes' 1 − e^{−σ·h} keep their digits.
            match level {
                Some(l) => {
                    for _ in l..k {
                        double(&mut ws.phi, &mut ws.g, &mut ws.tmp, n);
                    }
                }
                None => expm1(&a, &bu, n, h, &mut ws.phi, &mut ws.g, &mut ws.tmp),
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
                let (yb, dyb) = (du + cy, cbu + cdy);
                let tb = start + (i + 1) as f64 * h;
                let sa = if first && dya == 0.0 {
                    first_sign.signum() * f64::MIN_POSITIVE
                } else {
                    dya
                };
                first = false;
                // Most intervals change nothing: no turn of y, no new extreme, the rise
                // measured, the band status unchanged. Only the others are examined.
                if !tr.quiet(sa, dyb, yb) {
                    tr.interval(
                        &eval,
                        &mut ws.exit_x,
                        &ws.x,
                        (ta, h, w),
                        (ya, sa),
                        (yb, dyb),
                    );
                }
                std::mem::swap(&mut ws.x, &mut ws.nx);
                (ya, dya, ta) = (yb, dyb, tb);
            }
        }
        tr
    };
    let scale = if delta != 0.0 {
        delta.abs()
    } else {
        // No net change: the band is relative to the largest excursion, found first.
        let tr = run(ws, f64::INFINITY, false);
        (tr.gmax.0 - yf).max(yf - tr.gmin.0)
    };
    let tr = run(ws, scale, delta != 0.0);
    Ok(tr.finish(&eval, &ws.exit_x, band))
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
        let model = self.model.get_or_init(|| Model::new(self.sys, self.output));
        // The series' coefficients grow like ‖A‖^j: outside a moderate range of ‖A‖ they
        // would overflow (time constants of 1e-200 s), where the exponentials do not.
        if model.norm() * h <= 64.0 && (1e-60..1e60).contains(&model.norm()) {
            Local::Series(model.interval(x, self.u, h))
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

    /// Nothing can change over an interval ending at y_b with y' of one sign (and no
    /// interior extremum): no new extreme, the rise measured, the band status the same.
    #[inline]
    fn quiet(&self, dya: f64, dyb: f64, yb: f64) -> bool {
        (dya > 0.0) == (dyb > 0.0)
            && dya != 0.0
            && dyb != 0.0
            && self.t90.is_some()
            && yb <= self.smax.0
            && yb >= self.smin.0
            && yb <= self.gmax.0
            && yb >= self.gmin.0
            && ((yb - self.yf).abs() > self.limit) == self.out_last
    }

    fn above(&self, v: f64, level: f64) -> bool {
        self.dir * (v - level) >= 0.0
    }

    /// One grid interval [t_a, t_a + h] from state `x`: `w` the fastest alive |pole|, y and
    /// y' at both ends.
    // The memo of the refined extremum is written by its last use too.
    #[allow(clippy::too_many_arguments, unused_assignments)]
    fn interval(
        &mut self,
        ev: &Evaluator<'_>,
        exit_x: &mut Vec<f64>,
        x: &[f64],
        (ta, h, w): (f64, f64, f64),
        (ya, dya): (f64, f64),
        (yb, dyb): (f64, f64),
    ) {
        let tb = ta + h;
        // +1: an interior maximum, −1: an interior minimum.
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
            let amp =
                ((ya - self.yf).abs() + dya.abs() / w).max((yb - self.yf).abs() + dyb.abs() / w);
            let exc = 0.5 * h * dya.abs().max(dyb.abs()) + 0.02 * amp;
            if kind > 0.0 {
                (ya.max(yb) + exc, ya.min(yb))
            } else {
                (ya.max(yb), ya.min(yb) - exc)
            }
        };
        let mut ext: Option<(f64, f64)> = None;
        let mut local: Option<Local<'_>> = None;
        // The interior extremum (time, value), refined once per interval on demand.
        macro_rules! refine {
            () => {
                match ext {
                    Some(e) => e,
                    None => {
                        let l = local.get_or_insert_with(|| ev.local(x, h));
                        let (tau, v) = l.turn(h, dya);
                        let e = (ta + tau, v);
                        ext = Some(e);
                        e
                    }
                }
            };
        }
        // Extremes over [0, ∞).
        if yb > self.gmax.0 {
            self.gmax = (yb, tb);
        }
        if yb < self.gmin.0 {
            self.gmin = (yb, tb);
        }
        if kind > 0.0 && hi > self.gmax.0 + self.eps {
            let (t, v) = refine!();
            if v > self.gmax.0 {
                self.gmax = (v, t);
            }
        }
        if kind < 0.0 && lo < self.gmin.0 - self.eps {
            let (t, v) = refine!();
            if v < self.gmin.0 {
                self.gmin = (v, t);
            }
        }
        // Rise: the first crossings of the 10 % and 90 % levels.
        let mut fresh90 = false;
        if let Some((l10, l90)) = self.levels {
            for (which, level) in [(0, l10), (1, l90)] {
                if (which == 0 && self.t10.is_some()) || (which == 1 && self.t90.is_some()) {
                    continue;
                }
                let toward = kind * self.dir > 0.0;
                let reach = if toward {
                    self.above(if self.dir > 0.0 { hi } else { lo }, level)
                } else {
                    false
                };
                let t = if self.above(yb, level) || reach {
                    let (a, b) = if kind == 0.0 {
                        (0.0, h)
                    } else {
                        let (te, ve) = refine!();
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
                        let l = local.get_or_insert_with(|| ev.local(x, h));
                        Some(ta + l.crossing(level, -self.dir, a, b, h))
                    }
                } else {
                    None
                };
                if let Some(t) = t {
                    if which == 0 {
                        self.t10 = Some(t);
                    } else {
                        self.t90 = Some(t);
                        fresh90 = true;
                        // [t90, t_b]: y(t90), y_b and an extremum after t90.
                        self.smax = if yb > level { (yb, tb) } else { (level, t) };
                        self.smin = if yb < level { (yb, tb) } else { (level, t) };
                        if kind != 0.0 {
                            let (te, ve) = refine!();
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
                }
            }
        }
        // Extremes over [t90, ∞).
        if self.t90.is_some() && !fresh90 {
            if yb > self.smax.0 {
                self.smax = (yb, tb);
            }
            if yb < self.smin.0 {
                self.smin = (yb, tb);
            }
            if kind > 0.0 && hi > self.smax.0 + self.eps {
                let (t, v) = refine!();
                if v > self.smax.0 {
                    self.smax = (v, t);
                }
            }
            if kind < 0.0 && lo < self.smin.0 - self.eps {
                let (t, v) = refine!();
                if v < self.smin.0 {
                    self.smin = (v, t);
                }
            }
        }
        // Settling: the interval of the last exit from the band.
        let dev = |v: f64| (v - self.yf).abs();
        if dev(yb) > self.limit {
            self.out_last = true;
            self.exit = None;
        } else {
            let from = if self.out_last {
                Some(0.0)
            } else if kind != 0.0 && (hi - self.yf).max(self.yf - lo) > self.limit {
                let (t, v) = refine!();
                (dev(v) > self.limit).then_some(t - ta)
            } else {
                None
            };
            if let Some(from) = from {
                self.exit = Some((ta, h, from, dya));
                exit_x.clear();
                exit_x.extend_from_slice(x);
            }
            self.out_last = false;
        }
    }

    fn finish(self, ev: &Evaluator<'_>, exit_x: &[f64], band: f64) -> StepInfo {
        let yf = self.yf;
        let dev = |v: f64| (v - yf).abs();
        let settling_time = if self.out_last {
            None
        } else if let Some((ta, h, from, sa)) = self.exit {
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
        } else {
            Some(0.0)
        };
        let settled = settling_time.is_some();
        let delta = yf - self.y0;
        // Beyond the grid y is within rounding of y_final: the suprema over [t, ∞) include it.
        let snap = |v: f64| if dev(v) <= self.eps { yf } else { v };
        let (settling_min, settling_max) = match self.t90 {
            Some(_) if settled => (
                Some(snap(self.smin.0.min(yf))),
                Some(snap(self.smax.0.max(yf))),
            ),
            _ => (None, None),
        };
        let rise_time = match (self.t10, self.t90) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        let (mut peak, mut peak_time) = if self.gmax.0.abs() >= self.gmin.0.abs() {
            (self.gmax.0.abs(), Some(self.gmax.1))
        } else {
            (self.gmin.0.abs(), Some(self.gmin.1))
        };
        if peak <= yf.abs() + self.eps {
            // The supremum is the steady state, approached and reached only as t → ∞.
            (peak, peak_time) = (yf.abs(), None);
        }
        let (toward, away) = if self.dir > 0.0 {
            (self.gmax.0, self.gmin.0)
        } else {
            (self.gmin.0, self.gmax.0)
        };
        let pct = |excess: f64| {
            if excess <= self.eps {
                0.0
            } else {
                100.0 * excess / delta.abs()
            }
        };
        let (overshoot, undershoot) = if delta != 0.0 {
            (
                Some(pct(self.dir * (toward - yf))),
                Some(pct(self.dir * (self.y0 - away))),
            )
        } else {
            (None, None)
        };
        if !settled {
            return StepInfo::unsettled(NotSettled::Horizon, Some(yf), band);
        }
        StepInfo {
            rise_time,
            settling_time,
            settling_min,
            settling_max,
            overshoot,
            undershoot,
            peak: Some(peak),
            peak_time,
            steady_state: Some(yf),
            settled,
            not_settled: None,
            band,
        }
    }
}
