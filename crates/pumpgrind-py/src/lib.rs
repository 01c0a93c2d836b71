//! `pumpgrind._pumpgrind`: the compiled half of the Python package `pumpgrind`
//! (docs/python.md). Each function calls the study layer or the core and returns either
//! numpy arrays or the JSON of a typed result (serialised exactly as the CLI's `--json`,
//! through [`pumpgrind::num`]), which the pure-Python half turns into dicts.
//!
//! Units are the CLI's: cylinder dimensions in mm, everything else SI (s, N, V), overshoot
//! in %, margins in degrees and dB. Long computations (tuning, Fig. 19) run with the GIL
//! released.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use numpy::PyArray1;
use pyo3::prelude::*;
use serde::Serialize;

use pumpgrind::control::{Form, Pid};
use pumpgrind::pneumatic::loops::{Contact, Loop};
use pumpgrind::pneumatic::params::Origin;
use pumpgrind::pneumatic::params_text;
use pumpgrind::pneumatic::{self, BORE_RANGE_MM, check_dimension};
use pumpgrind::sim::ss::StateSpace;
use pumpgrind::sim::stepinfo::{StepWorkspace, step_metrics};
use pumpgrind::sim::{StepOptions, step_response};
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::hurwitz::Subject;
use pumpgrind::study::metrics::{MarginSummary, StepMetrics};
use pumpgrind::tune::Target;
use pumpgrind::{ParamSet, Params, Poly, Tf, Variant};

mod errors;
mod views;

use errors::{PumpgrindInputError, PumpgrindNumericalError};

type Res<T> = PyResult<T>;

/// Two float64 arrays, `(t, y)`.
type Arrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn json<T: Serialize>(x: &T) -> Res<String> {
    serde_json::to_string(x).map_err(|e| PumpgrindNumericalError::new_err(e.to_string()))
}

/// The parameter set: the defaults, a params file's values on them (as `--params FILE`),
/// then `overrides` (a JSON object of key → number or null), validated.
fn load(file: Option<&str>, overrides: Option<&str>) -> Res<(ParamSet, Params)> {
    let (mut set, params) = match file {
        // Read as the CLI's `--params FILE` reads it, parsed by the same library function,
        // so `params(file=…)` accepts and refuses exactly what the CLI does, in its words.
        Some(f) => {
            let bytes =
                std::fs::read(f).map_err(|e| errors::input(format!("{f}: cannot read: {e}")))?;
            params_text::parse(&bytes, f).map_err(|e| errors::input(e.to_string()))?
        }
        None => {
            let set = ParamSet::defaults();
            let p = set.resolve().map_err(errors::domain)?;
            (set, p)
        }
    };
    let Some(text) = overrides else {
        return Ok((set, params));
    };
    let map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(text).map_err(|e| errors::input(format!("overrides: {e}")))?;
    for (k, v) in &map {
        let value = match v {
            serde_json::Value::Null => None,
            serde_json::Value::Number(n) => n.as_f64(),
            other => {
                return Err(errors::input(format!(
                    "overrides: {k} = {other}: give a number (or None for a derived parameter)"
                )));
            }
        };
        set.set(k, value, Origin::Override("overrides".into()))
            .map_err(errors::domain)?;
    }
    let params = set.resolve().map_err(errors::domain)?;
    Ok((set, params))
}

/// The effective parameter set as JSON: each key with its value (null when derived), unit,
/// symbol, source and origin, and the derived values.
#[pyfunction]
#[pyo3(signature = (file=None, overrides=None))]
fn params_json(file: Option<&str>, overrides: Option<&str>) -> Res<String> {
    let (set, p) = load(file, overrides)?;
    let entries: serde_json::Map<String, serde_json::Value> = set
        .entries()
        .iter()
        .map(|e| {
            let origin = match &e.origin {
                Origin::Default => "default".to_string(),
                Origin::Override(s) => s.clone(),
            };
            let v = serde_json::json!({
                "value": e.value, "unit": e.unit, "symbol": e.symbol,
                "source": e.source, "origin": origin,
            });
            (e.key.to_string(), v)
        })
        .collect();
    let bores: Vec<_> = set
        .bores
        .iter()
        .map(|b| serde_json::json!({"bore_mm": b.bore_mm, "rod_mm": b.rod_mm}))
        .collect();
    json(&serde_json::json!({
        "parameters": entries,
        "derived": {
            "rodless_pressure_mpa": p.p10() / 1e6,
            "rod_pressure_mpa": p.p20() / 1e6,
            "polytropic_index": p.polytropic_index(),
        },
        "cylinders": {"bores": bores, "strokes_mm": set.strokes_mm},
    }))
}

fn variant(v: &str) -> Res<Variant> {
    match v {
        "paper" => Ok(Variant::Paper),
        "corrected" => Ok(Variant::Corrected),
        _ => Err(errors::input(format!(
            "variant = {v:?}: must be \"paper\" or \"corrected\""
        ))),
    }
}

fn loop_kind(l: &str, contact: &str) -> Res<Loop> {
    let k = match contact {
        "spring-damper" => Contact::SpringDamper,
        "none" => Contact::None,
        _ => {
            return Err(errors::input(format!(
                "contact = {contact:?}: must be \"spring-damper\" or \"none\""
            )));
        }
    };
    match l {
        "position" => Ok(Loop::Position),
        "force" => Ok(Loop::Force(k)),
        _ => Err(errors::input(format!(
            "loop = {l:?}: must be \"position\" or \"force\""
        ))),
    }
}

fn form(f: &str) -> Res<Form> {
    match f {
        "p" => Ok(Form::P),
        "pi" => Ok(Form::Pi),
        "pd" => Ok(Form::Pd),
        "pid" => Ok(Form::Pid),
        _ => Err(errors::input(format!(
            "form = {f:?}: must be \"p\", \"pi\", \"pd\" or \"pid\""
        ))),
    }
}

/// The cylinder of `bore_mm`/`stroke_mm`/`rod_mm`; the rod from the cylinder table for a
/// standard bore (as the CLI's `--bore/--stroke/--rod`).
fn cylinder(set: &ParamSet, bore: f64, stroke: f64, rod: Option<f64>) -> Res<pumpgrind::Cylinder> {
    check_dimension(
        pumpgrind::Param::Cylinder(pumpgrind::error::Dimension::Bore),
        bore,
        BORE_RANGE_MM,
    )
    .map_err(errors::domain)?;
    let rod = match rod.or_else(|| set.rod_for_bore(bore)) {
        Some(r) => r,
        None => {
            let std: Vec<String> = set
                .bores
                .iter()
                .map(|b| pumpgrind::error::number(b.bore_mm))
                .collect();
            return Err(errors::input(format!(
                "bore_mm {} is not a bore of the cylinder table ({} mm): give its rod with rod_mm=MM",
                pumpgrind::error::number(bore),
                std.join(", ")
            )));
        }
    };
    pumpgrind::Cylinder::from_mm(bore, rod, stroke).map_err(errors::domain)
}

/// The plants asked for: one cylinder, or with `bore_mm` None every cylinder of the table.
#[allow(clippy::too_many_arguments)]
fn plants(
    set: &ParamSet,
    params: &Params,
    bore: Option<f64>,
    stroke: Option<f64>,
    rod: Option<f64>,
    v: Variant,
) -> Res<Vec<CylinderPlant>> {
    let cylinders = match (bore, stroke) {
        (Some(b), Some(s)) => vec![cylinder(set, b, s, rod)?],
        (None, None) => pneumatic::table2(set).map_err(errors::domain)?,
        _ => {
            return Err(errors::input(
                "give both bore_mm and stroke_mm, or neither (every cylinder of the table)",
            ));
        }
    };
    cylinders
        .into_iter()
        .map(|c| CylinderPlant::build(params, c, v).map_err(errors::domain))
        .collect()
}

/// One cylinder's plant (Eq. 20–27) as JSON: dimensions, coefficients, the transfer
/// functions Y/U, Y/F_L, F/U and, through the contact, F_c/U and the sensed K_s·F_c/U.
#[pyfunction]
#[pyo3(signature = (bore_mm, stroke_mm, rod_mm=None, variant="paper", file=None, overrides=None))]
fn plant_json(
    bore_mm: f64,
    stroke_mm: f64,
    rod_mm: Option<f64>,
    variant: &str,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    let v = self::variant(variant)?;
    let (set, params) = load(file, overrides)?;
    let c = cylinder(&set, bore_mm, stroke_mm, rod_mm)?;
    let cp = CylinderPlant::build(&params, c, v).map_err(errors::domain)?;
    let p = &cp.plant;
    let tf = |t| views::TfView::of(t).map_err(errors::domain);
    #[derive(Serialize)]
    struct Shown<'a> {
        #[serde(flatten)]
        dims: pumpgrind::study::Dimensions,
        variant: &'static str,
        coefficients: pumpgrind::pneumatic::plant::Coefficients,
        position: views::TfView<'a>,
        load: views::TfView<'a>,
        force: views::TfView<'a>,
        contact_force: views::TfView<'a>,
        contact_sensed: views::TfView<'a>,
    }
    json(&Shown {
        dims: cp.dims,
        variant: v.name(),
        coefficients: p.coefficients(),
        position: tf(&p.position.tf)?,
        load: tf(&p.load)?,
        force: tf(&p.force.tf)?,
        contact_force: tf(&p.contact.force.tf)?,
        contact_sensed: tf(&p.contact.sensed)?,
    })
}

/// A polynomial from coefficients in descending powers, refused as the CLI's `--poly`.
fn poly(name: &str, c: &[f64], allow_zero: bool) -> Res<Poly> {
    if c.is_empty() {
        return Err(errors::input(format!(
            "{name} is empty: give the coefficients in descending powers of s, e.g. [1, 2, 3]"
        )));
    }
    let n = c.len() - 1;
    for (i, x) in c.iter().enumerate() {
        if !x.is_finite() {
            return Err(errors::input(format!(
                "{name}: coefficient {} (of s^{}) is {}: coefficients must be finite",
                i + 1,
                n - i,
                pumpgrind::error::number(*x)
            )));
        }
    }
    if c[0] == 0.0 && !(allow_zero && c.len() == 1) {
        return Err(errors::input(format!(
            "{name}: the leading coefficient (coefficient 1, of s^{n}) is zero: drop it or give a non-zero one"
        )));
    }
    Poly::from_descending(c).map_err(|e| errors::input(format!("{name}: {e}")))
}

fn transfer_function(num: &[f64], den: &[f64]) -> Res<Tf> {
    Tf::new(poly("num", num, true)?, poly("den", den, false)?).map_err(errors::core)
}

fn amplitude(a: f64) -> Res<f64> {
    if !a.is_finite() || a == 0.0 {
        return Err(errors::input(format!(
            "amplitude = {}: must be a finite non-zero number",
            pumpgrind::error::number(a)
        )));
    }
    Ok(a)
}

fn hurwitz_json(subject: Subject<'_>, amplitude: f64) -> Res<String> {
    json(&pumpgrind::study::hurwitz::hurwitz(subject, amplitude).map_err(errors::domain)?)
}

/// The Hurwitz study of a polynomial (descending powers), as `hurwitz --poly --json`
/// (`amplitude` is checked as the CLI's `--amplitude`; a polynomial has no steady state).
#[pyfunction]
#[pyo3(signature = (coefficients, amplitude=1.0))]
fn hurwitz_poly_json(coefficients: Vec<f64>, amplitude: f64) -> Res<String> {
    let a = self::amplitude(amplitude)?;
    let p = poly("poly", &coefficients, false)?;
    hurwitz_json(Subject::Polynomial(&p), a)
}

/// The Hurwitz study of the unity-feedback loop of num/den with its steady-state errors
/// for inputs of amplitude `amplitude`, as `hurwitz --num --den --amplitude --json`.
#[pyfunction]
#[pyo3(signature = (num, den, amplitude=1.0))]
fn hurwitz_tf_json(num: Vec<f64>, den: Vec<f64>, amplitude: f64) -> Res<String> {
    let a = self::amplitude(amplitude)?;
    let g = transfer_function(&num, &den)?;
    hurwitz_json(Subject::OpenLoop(&g), a)
}

/// The Hurwitz study of the cylinders' loops (one cylinder, or with `bore_mm` None every
/// cylinder of the table), as `hurwitz [--bore --stroke] --loop --contact --variant --json`.
#[pyfunction]
#[pyo3(signature = (bore_mm, stroke_mm, rod_mm, variant, loop_, contact, amplitude=1.0, file=None, overrides=None))]
#[allow(clippy::too_many_arguments)]
fn hurwitz_plants_json(
    bore_mm: Option<f64>,
    stroke_mm: Option<f64>,
    rod_mm: Option<f64>,
    variant: &str,
    loop_: &str,
    contact: &str,
    amplitude: f64,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    let a = self::amplitude(amplitude)?;
    let (v, l) = (self::variant(variant)?, loop_kind(loop_, contact)?);
    let (set, params) = load(file, overrides)?;
    let ps = plants(&set, &params, bore_mm, stroke_mm, rod_mm, v)?;
    hurwitz_json(Subject::Cylinders(&ps, l), a)
}

/// The exact step metrics of num/den (settling band `band`, a fraction), as the
/// `step_info` of `step --num --den --json`.
#[pyfunction]
#[pyo3(signature = (num, den, band=0.02))]
fn step_info_json(num: Vec<f64>, den: Vec<f64>, band: f64) -> Res<String> {
    let g = transfer_function(&num, &den)?;
    let opts = StepOptions {
        band,
        ..StepOptions::default()
    };
    opts.validate().map_err(errors::core)?;
    let ss = StateSpace::from_tf(&g).map_err(errors::core)?;
    let info =
        step_metrics(&ss, 0, 0, &g, band, &mut StepWorkspace::default()).map_err(errors::core)?;
    json(&StepMetrics::from(&info))
}

/// The unit step response of num/den: `(t, y)` on the CLI's automatic grid, or on
/// `samples` points over [0, t_final].
#[pyfunction]
#[pyo3(signature = (num, den, t_final=None, samples=None))]
fn step_arrays<'py>(
    py: Python<'py>,
    num: Vec<f64>,
    den: Vec<f64>,
    t_final: Option<f64>,
    samples: Option<usize>,
) -> Res<Arrays<'py>> {
    let g = transfer_function(&num, &den)?;
    let opts = StepOptions {
        t_final,
        samples,
        ..StepOptions::default()
    };
    let r = py
        .detach(|| {
            let ss = StateSpace::from_tf(&g)?;
            step_response(&ss, 0, 0, &g, &opts)
        })
        .map_err(errors::core)?;
    let t = r.trajectory.times();
    let y = r.trajectory.y()[0].clone();
    Ok((PyArray1::from_vec(py, t), PyArray1::from_vec(py, y)))
}

/// Gain, phase and delay margins of the open loop num/den, as `margins` of
/// `bode --num --den --json`.
#[pyfunction]
fn margins_json(num: Vec<f64>, den: Vec<f64>) -> Res<String> {
    let g = transfer_function(&num, &den)?;
    let m = pumpgrind::freq::margins(&g).map_err(errors::core)?;
    json(&MarginSummary::from(&m))
}

fn pid(kp: f64, ki: f64, kd: f64, tf: f64) -> Res<Pid> {
    let p = Pid { kp, ki, kd, tf };
    p.validate().map_err(errors::core)?;
    Ok(p)
}

/// The closed loop C·G/(1 + C·G) of the PID (kp, ki, kd, tf) on num/den, as (num, den).
#[pyfunction]
fn closed_loop(
    num: Vec<f64>,
    den: Vec<f64>,
    kp: f64,
    ki: f64,
    kd: f64,
    tf: f64,
) -> Res<(Vec<f64>, Vec<f64>)> {
    let g = transfer_function(&num, &den)?;
    let c = pid(kp, ki, kd, tf)?.tf().map_err(errors::core)?;
    let l = c
        .series(&g)
        .and_then(|l| l.unity_feedback())
        .map_err(errors::core)?;
    Ok((l.num().descending(), l.den().descending()))
}

/// The tuning target: settling time (s), overshoot (%), phase margin (degrees), gain margin
/// (dB), settling band (fraction).
fn target(settle: f64, overshoot: f64, pm: f64, gm: f64, band: f64) -> Res<Target> {
    let t = Target {
        settling_time: settle,
        overshoot,
        phase_margin: pm,
        gain_margin_db: gm,
        band,
    };
    t.validate().map_err(errors::core)?;
    Ok(t)
}

/// A progress callback called from worker threads as `progress(done, total)`; the first
/// exception it raises is kept and raised once the work is done.
struct Progress {
    callback: Option<Py<PyAny>>,
    done: AtomicUsize,
    total: usize,
    error: Mutex<Option<PyErr>>,
}

impl Progress {
    fn tick(&self) {
        let Some(cb) = &self.callback else { return };
        let n = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (n, self.total)) {
                let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert(e);
            }
        });
    }

    fn finish(self) -> Res<()> {
        match self.error.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// Controllers tuned on the cylinders' loops (or with `paper` the paper's evaluated), as
/// `results` of `tune --json`. With `bore_mm` None, every cylinder of the table.
#[pyfunction]
#[pyo3(signature = (bore_mm, stroke_mm, rod_mm, variant, loop_, contact, form, target_settle, overshoot, phase_margin, gain_margin_db, band, step_amplitude, paper, progress=None, file=None, overrides=None))]
#[allow(clippy::too_many_arguments)]
fn tune_plants_json(
    py: Python<'_>,
    bore_mm: Option<f64>,
    stroke_mm: Option<f64>,
    rod_mm: Option<f64>,
    variant: &str,
    loop_: &str,
    contact: &str,
    form: &str,
    target_settle: f64,
    overshoot: f64,
    phase_margin: f64,
    gain_margin_db: f64,
    band: f64,
    step_amplitude: Option<f64>,
    paper: bool,
    progress: Option<Py<PyAny>>,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    let t = target(target_settle, overshoot, phase_margin, gain_margin_db, band)?;
    let (v, l, f) = (
        self::variant(variant)?,
        loop_kind(loop_, contact)?,
        self::form(form)?,
    );
    if let Some(a) = step_amplitude
        && !(a.is_finite() && a != 0.0)
    {
        return Err(errors::input(format!(
            "step_amplitude = {}: must be finite and non-zero",
            pumpgrind::error::number(a)
        )));
    }
    let (set, params) = load(file, overrides)?;
    let ps = plants(&set, &params, bore_mm, stroke_mm, rod_mm, v)?;
    let amplitude = match (step_amplitude, l) {
        (Some(a), _) => a,
        (None, Loop::Position) => 0.01,
        (None, Loop::Force(_)) => default_force_amplitude()?,
    };
    let prog = Progress {
        callback: progress,
        done: AtomicUsize::new(0),
        total: ps.len(),
        error: Mutex::new(None),
    };
    let rows = py.detach(|| {
        if paper {
            pumpgrind::study::tuning::paper_rows(&ps, l, t, Some(amplitude))
        } else {
            pumpgrind::study::tuning::tuned_rows(&ps, l, f, t, Some(amplitude), &|| prog.tick())
        }
    });
    prog.finish()?;
    json(&rows.map_err(errors::domain)?)
}

/// The force step of the CLI's peak-voltage check: Eq. 1's normal force at a_p = 0.02 mm,
/// v_w = 1.5 m/min, v_s = 30 m/min, ratio 2.
fn default_force_amplitude() -> Res<f64> {
    let c = pumpgrind::grinding::Conditions {
        depth_mm: 0.02,
        feed_m_min: 1.5,
        speed_m_min: 30.0,
    };
    Ok(pumpgrind::grinding::setpoint(&c, Some(2.0))
        .map_err(errors::domain)?
        .normal_n
        .0)
}

/// A controller of form `form` tuned on any transfer function num/den.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn tune_tf_json(
    py: Python<'_>,
    num: Vec<f64>,
    den: Vec<f64>,
    form: &str,
    target_settle: f64,
    overshoot: f64,
    phase_margin: f64,
    gain_margin_db: f64,
    band: f64,
) -> Res<String> {
    let t = target(target_settle, overshoot, phase_margin, gain_margin_db, band)?;
    let f = self::form(form)?;
    let g = transfer_function(&num, &den)?;
    let tuned = py
        .detach(|| pumpgrind::tune::tune(&g, f, t))
        .map_err(errors::core)?;
    json(&views::TunedView::of(&tuned))
}

/// Table 3: the paper's gains beside PI controllers tuned to the target on every cylinder.
#[pyfunction]
#[pyo3(signature = (variant, target_settle, overshoot, phase_margin, gain_margin_db, band, file=None, overrides=None))]
#[allow(clippy::too_many_arguments)]
fn table3_json(
    py: Python<'_>,
    variant: &str,
    target_settle: f64,
    overshoot: f64,
    phase_margin: f64,
    gain_margin_db: f64,
    band: f64,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    let t = target(target_settle, overshoot, phase_margin, gain_margin_db, band)?;
    let v = self::variant(variant)?;
    let (set, params) = load(file, overrides)?;
    let ps = plants(&set, &params, None, None, None, v)?;
    let table = py
        .detach(|| pumpgrind::study::tuning::table3(&ps, t))
        .map_err(errors::domain)?;
    json(&table)
}

/// Fig. 19: the force loop under the paper's pulse disturbance, without PID, with PID, and
/// with PID without the pulses (`pid` None: the paper's controller).
#[pyfunction]
#[pyo3(signature = (bore_mm, stroke_mm, rod_mm, variant, contact, pid=None, t_final=None, file=None, overrides=None))]
#[allow(clippy::too_many_arguments)]
fn fig19_json(
    py: Python<'_>,
    bore_mm: f64,
    stroke_mm: f64,
    rod_mm: Option<f64>,
    variant: &str,
    contact: &str,
    pid: Option<(f64, f64, f64, f64)>,
    t_final: Option<f64>,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    let v = self::variant(variant)?;
    let Loop::Force(k) = loop_kind("force", contact)? else {
        unreachable!("loop_kind(\"force\", …) is a force loop")
    };
    let controller = pid
        .map(|(kp, ki, kd, tf)| self::pid(kp, ki, kd, tf))
        .transpose()?;
    let mut scenario = pumpgrind::disturbance::Scenario::default();
    if let Some(t) = t_final {
        scenario.t_final = t;
    }
    scenario.validate().map_err(errors::domain)?;
    scenario.validate_pulses().map_err(errors::domain)?;
    let (set, params) = load(file, overrides)?;
    let c = cylinder(&set, bore_mm, stroke_mm, rod_mm)?;
    let cp = CylinderPlant::build(&params, c, v).map_err(errors::domain)?;
    let study = py
        .detach(|| pumpgrind::study::fig19::fig19(&cp, k, controller.as_ref(), &scenario))
        .map_err(errors::domain)?;
    json(&study)
}

/// The paper's numbers beside ours, computed as `pumpgrind report` does: the settling times
/// without PID (position; force by Eq. 27) and with Fig. 13's gains at L = 100 mm, and
/// Fig. 19's average errors (D = 80/L = 100, Eq. 27, the paper's controller).
#[pyfunction]
#[pyo3(signature = (variant, file=None, overrides=None))]
fn compare_json(
    py: Python<'_>,
    variant: &str,
    file: Option<&str>,
    overrides: Option<&str>,
) -> Res<String> {
    use pumpgrind::study::steps::closed_responses;
    let v = self::variant(variant)?;
    let (set, params) = load(file, overrides)?;
    let ps = plants(&set, &params, None, None, None, v)?;
    let cmp = py
        .detach(|| -> pumpgrind::Result<_> {
            let opts = StepOptions::default();
            let ts = |r: pumpgrind::sim::StepResponse| r.info.settling_time();
            let pos = closed_responses(&ps, Loop::Position, &|_, _| None, &opts, &ts)?;
            let eq27 = Loop::Force(Contact::None);
            let frc = closed_responses(&ps, eq27, &|_, _| None, &opts, &ts)?;
            let fig13: Vec<Option<f64>> =
                pumpgrind::study::tuning::fig13_responses(&ps, &opts, &ts)?
                    .into_iter()
                    .map(Option::flatten)
                    .collect();
            let f19 = match ps.iter().find(|c| c.is(80.0, 100.0)) {
                Some(c) => Some(pumpgrind::study::fig19::fig19(
                    c,
                    Contact::None,
                    None,
                    &Default::default(),
                )?),
                None => None,
            };
            Ok(pumpgrind::study::compare::paper_vs_ours(
                &ps,
                &pos,
                &frc,
                &fig13,
                f19.as_ref(),
            ))
        })
        .map_err(errors::domain)?;
    json(&cmp)
}

#[pymodule]
fn _pumpgrind(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PumpgrindInputError", py.get_type::<PumpgrindInputError>())?;
    m.add(
        "PumpgrindNumericalError",
        py.get_type::<PumpgrindNumericalError>(),
    )?;
    m.add_function(wrap_pyfunction!(params_json, m)?)?;
    m.add_function(wrap_pyfunction!(plant_json, m)?)?;
    m.add_function(wrap_pyfunction!(hurwitz_poly_json, m)?)?;
    m.add_function(wrap_pyfunction!(hurwitz_tf_json, m)?)?;
    m.add_function(wrap_pyfunction!(hurwitz_plants_json, m)?)?;
    m.add_function(wrap_pyfunction!(step_info_json, m)?)?;
    m.add_function(wrap_pyfunction!(step_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(margins_json, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop, m)?)?;
    m.add_function(wrap_pyfunction!(tune_plants_json, m)?)?;
    m.add_function(wrap_pyfunction!(tune_tf_json, m)?)?;
    m.add_function(wrap_pyfunction!(table3_json, m)?)?;
    m.add_function(wrap_pyfunction!(fig19_json, m)?)?;
    m.add_function(wrap_pyfunction!(compare_json, m)?)?;
    Ok(())
}
