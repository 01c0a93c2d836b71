//! `pumpgrind simulate`: the loop on the nonlinear plant beside its linearisation (the
//! corrected variant), the facts of the run (saturation, end stops, pressures, air) and the
//! amplitude sweep; text, JSON, CSV and a plot.

use std::fmt::Write as _;
use std::path::Path;

use ctrlkit::runtime::{AntiWindup, Law};
use pumpgrind::control::Pid;
use pumpgrind::pneumatic::loops::{Contact, Loop};
use pumpgrind::study::simulate::{
    self as study, Case, MAX_RATE_HZ, Models, Outcome, Setpoint, Spec,
};
use serde::Serialize;

use super::cli::{AntiWindupArg, LoopArg, ModelsArg, SimulateArgs};
use super::fmt::sci;
use super::plot::{Figure, HLine, Panel, Series};
use super::{InputError, output, render, units};

/// Largest relative tolerance accepted: at 1e-6 a 1-mm step's overshoot is 4e-4 from the
/// converged one (1.9512 % against 1.9505 % at 1e-7 and 1e-9); at 1e-4 its settling time was
/// 6.31 s against 1.81 s, and at the old top, 1e-2, the "metrics" were noise (115 % overshoot).
const MAX_RTOL: f64 = 1e-6;

/// The most rows a profile may have.
const MAX_PROFILE_ROWS: usize = 100_000;

pub fn run(a: &SimulateArgs) -> anyhow::Result<String> {
    let (plot_out, csv_out) =
        output::OutputTarget::plot_and_csv(a.plot.as_deref(), a.csv.as_deref())?;
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.valve)?;
    // `--load`: the balance (and the static load the nonlinear piston starts against) that
    // holds the given force, for both models and the tuner.
    let op = super::operating(&a.operating)?;
    let params = match super::cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, &set)? {
        Some(c) => super::plant_params(&set, &params, &c, op)?,
        None => params,
    };
    let (spec, source) = spec(a, &set, &params)?;
    let out = study::simulate_loop(&params, &spec)
        .map_err(|e| solver_failure(e, spec.loop_kind.name(), spec.rtol))?;
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(&figure(&out), t.format())?)?;
    }
    if let Some(t) = &csv_out {
        t.write(csv(&out)?.as_bytes())?;
    }
    let input = match &spec.setpoint {
        Setpoint::Step(_) => "step",
        Setpoint::Pulses { .. } => "pulses",
        Setpoint::Profile(_) => "profile",
    };
    if a.common.json {
        return render::json(&SimulateJson {
            input,
            gains: source,
            outcome: &out,
        });
    }
    text(&out, &spec, source)
}

/// A nonlinear run the solver could not finish, as one line without the state: what
/// stopped, when, and what the user can change (exit 1: not bad input). Other errors pass.
fn solver_failure(e: pumpgrind::Error, loop_name: &str, rtol: f64) -> anyhow::Error {
    use ctrlkit::error::NumericalError;
    let pumpgrind::Error::Core(ctrlkit::Error::Numerical(NumericalError::SolverFailed {
        t,
        why,
        ..
    })) = &e
    else {
        return e.into();
    };
    anyhow::anyhow!(
        "the nonlinear solver could not finish the {loop_name} loop: it stopped at t = {} s ({why}); a looser --rtol (now {}), a shorter --t-final, other --pid gains or --no-sweep asks fewer steps",
        sci(*t),
        sci(rtol)
    )
}

/// The spec the flags ask for, and where the gains come from (`given` or `tuned`).
fn spec(
    a: &SimulateArgs,
    set: &pumpgrind::ParamSet,
    params: &pumpgrind::Params,
) -> anyhow::Result<(Spec, &'static str)> {
    let cylinder = super::cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, set)?
        .ok_or_else(|| InputError("give a cylinder with --bore MM --stroke MM".into()))?;
    let (loop_kind, setpoint) = setpoint(a, &cylinder, params)?;
    let rate_hz = a.rate.as_deref().map(rate).transpose()?;
    check_rtol(a.rtol)?;
    let (pid, source) = match &a.pid {
        Some(text) => (parse_pid(text)?, "given"),
        None => (study::tuned_pid_for(params, cylinder, loop_kind)?, "tuned"),
    };
    let anti_windup = anti_windup(a.anti_windup, &pid)?;
    let given = a
        .t_final
        .as_deref()
        .map(|t| units::duration("--t-final", t).map_err(InputError))
        .transpose()?;
    // The sweep's steps: the step's horizon, or the default one beside pulses or a profile.
    let default = study::default_horizon(params, cylinder, loop_kind, &pid)?;
    let (t_final, sweep_t_final) = match (given, &setpoint) {
        (Some(t), Setpoint::Step(_)) => (t, t),
        (Some(t), _) => (t, default),
        (None, Setpoint::Pulses { .. }) => {
            (pumpgrind::disturbance::Scenario::default().t_final, default)
        }
        (None, Setpoint::Profile(rows)) => (rows.last().map_or(0.0, |r| r.0) + default, default),
        (None, Setpoint::Step(_)) => (default, default),
    };
    let spec = Spec {
        cylinder,
        loop_kind,
        models: match a.model {
            ModelsArg::Linear => Models::Linear,
            ModelsArg::Nonlinear => Models::Nonlinear,
            ModelsArg::Both => Models::Both,
        },
        setpoint,
        pid,
        anti_windup,
        rate_hz,
        rtol: a.rtol,
        t_final,
        sweep: !a.no_sweep,
        sweep_t_final,
    };
    Ok((spec, source))
}

/// The checks of [`spec`] without the tuner or any simulation (for the input property tests):
/// the same parsers and ranges.
#[cfg(test)]
pub(super) fn check(a: &SimulateArgs, set: &pumpgrind::ParamSet) -> anyhow::Result<()> {
    let cylinder = super::cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, set)?
        .ok_or_else(|| InputError("give a cylinder".into()))?;
    let op = super::operating(&a.operating)?;
    let params = super::plant_params(set, &set.resolve()?, &cylinder, op)?;
    setpoint(a, &cylinder, &params)?;
    a.rate.as_deref().map(rate).transpose()?;
    check_rtol(a.rtol)?;
    if let Some(text) = &a.pid {
        anti_windup(a.anti_windup, &parse_pid(text)?)?;
    }
    if let Some(t) = &a.t_final {
        units::duration("--t-final", t).map_err(InputError)?;
    }
    Ok(())
}

/// The loop and its setpoint: for the position loop a length (a step, pulses or a profile,
/// inside the stroke); for the force loop (through the contact) a force change, N, from the
/// preload (a step, pulses or a profile) inside the reach's accepted range.
fn setpoint(
    a: &SimulateArgs,
    cylinder: &pumpgrind::Cylinder,
    params: &pumpgrind::Params,
) -> Result<(Loop, Setpoint), InputError> {
    if a.loop_ == LoopArg::Force {
        let setpoint = match &a.profile {
            Some(p) => Setpoint::Profile(profile(p, "N", 1.0)?),
            None => {
                let f = units::force("--step", &a.step).map_err(InputError)?;
                if f == 0.0 {
                    return Err(InputError(format!(
                        "--step = {:?}: must be a non-zero force step (e.g. 10N, -0.1kN)",
                        a.step
                    )));
                }
                if a.pulses {
                    Setpoint::fig19(f)
                } else {
                    Setpoint::Step(f)
                }
            }
        };
        check_force(&setpoint, &study::ForceReach::of(params, cylinder), a)?;
        check_resolution(&setpoint, (study::SMALLEST_STEP.1, "N", 1.0), a)?;
        return Ok((Loop::Force(Contact::SpringDamper), setpoint));
    }
    let stroke = cylinder.stroke();
    let step = length("--step", &a.step)?;
    let setpoint = match (&a.profile, a.pulses) {
        (Some(p), _) => Setpoint::Profile(profile(p, "mm", 1e-3)?),
        (None, true) => Setpoint::fig19(step),
        (None, false) => Setpoint::Step(step),
    };
    check_setpoint(&setpoint, stroke, a)?;
    check_resolution(&setpoint, (study::SMALLEST_STEP.0, "mm", 1e3), a)?;
    Ok((Loop::Position, setpoint))
}

/// A setpoint the nonlinear solver resolves: a step (the pulses' height, a profile's largest
/// row) of at least [`study::SMALLEST_STEP`] (`smallest`, SI, with its unit and the factor
/// from SI to it): 1e-4 mm or 0.01 N.
fn check_resolution(
    s: &Setpoint,
    (smallest, unit, to_unit): (f64, &str, f64),
    a: &SimulateArgs,
) -> Result<(), InputError> {
    let (r, flag) = match s {
        Setpoint::Step(r) => (r.abs(), format!("--step = {}", a.step.trim())),
        Setpoint::Pulses { amplitude, .. } => (
            amplitude.abs(),
            format!("--step = {} with --pulses", a.step.trim()),
        ),
        Setpoint::Profile(rows) => (
            rows.iter().fold(0.0, |m: f64, r| m.max(r.1.abs())),
            format!(
                "--profile {} (its largest setpoint)",
                a.profile
                    .as_deref()
                    .map_or(String::new(), |p| p.display().to_string())
            ),
        ),
    };
    if r >= smallest {
        return Ok(());
    }
    Err(InputError(format!(
        "{flag}: below what the nonlinear solver resolves; accepted: at least {} {unit} in size (the smallest step whose tolerance it tightens in proportion; below it the metrics turn into rounding noise)",
        super::fmt::rounded(smallest * to_unit),
    )))
}

fn check_rtol(rtol: f64) -> Result<(), InputError> {
    if rtol.is_finite() && rtol > 0.0 && rtol <= MAX_RTOL {
        Ok(())
    } else {
        Err(InputError(format!(
            "--rtol = {}: accepted: (0, {MAX_RTOL:e}]",
            super::fmt::num(rtol)
        )))
    }
}

/// The JSON of `simulate` (docs/json.md).
#[derive(Serialize)]
struct SimulateJson<'a> {
    input: &'static str,
    gains: &'static str,
    #[serde(flatten)]
    outcome: &'a Outcome,
}

/// A length in m from `1mm`, `0.5cm`, `200um`, `0.001m` (a bare number is mm), non-zero.
fn length(flag: &str, text: &str) -> Result<f64, InputError> {
    let m = units::length(flag, text, 1e-3).map_err(InputError)?;
    if m == 0.0 {
        return Err(InputError(format!(
            "{flag} = {text:?}: must be a finite, non-zero length"
        )));
    }
    Ok(m)
}

/// A sample rate in Hz from `1kHz`, `500Hz`, `1MHz` (a bare number is Hz), in (0, 1 MHz].
fn rate(text: &str) -> Result<f64, InputError> {
    let t = text.trim();
    let (number, factor) = if let Some(v) = t.strip_suffix("MHz") {
        (v, 1e6)
    } else if let Some(v) = t.strip_suffix("kHz") {
        (v, 1e3)
    } else if let Some(v) = t.strip_suffix("Hz") {
        (v, 1.0)
    } else {
        (t, 1.0)
    };
    let x: f64 = number.trim().parse().map_err(|_| {
        InputError(format!(
            "--rate = {text:?}: not a frequency (write e.g. 1kHz, 500Hz)"
        ))
    })?;
    let f = x * factor;
    if !(f.is_finite() && f > 0.0 && f <= MAX_RATE_HZ) {
        return Err(InputError(format!("--rate = {text}: accepted: (0, 1 MHz]")));
    }
    Ok(f)
}

/// `--pid KP,KI,KD` or `KP,KI,KD,TF` (TF = 0 when left out).
fn parse_pid(text: &str) -> Result<Pid, InputError> {
    match text.split(',').count() {
        3 => super::parse_pid(&format!("{text},0")),
        4 => super::parse_pid(text),
        _ => Err(InputError(format!(
            "--pid {text:?}: give three or four numbers KP,KI,KD[,TF] (e.g. 2.36,0.094,0)"
        ))),
    }
}

fn anti_windup(a: AntiWindupArg, pid: &Pid) -> Result<AntiWindup, InputError> {
    Ok(match a {
        AntiWindupArg::None => AntiWindup::None,
        AntiWindupArg::Clamping => AntiWindup::Clamping,
        AntiWindupArg::BackCalculation => match Law::default_tracking_time(pid) {
            Some(tt) => AntiWindup::BackCalculation { tt },
            None => {
                return Err(InputError(
                    "--anti-windup back-calculation: needs a controller with KP ≠ 0 and KI ≠ 0 (its tracking time is √(Ti·Td), or Ti); accepted for this --pid: none, clamping".into(),
                ));
            }
        },
    })
}

/// Every setpoint inside the stroke: |r| < L/2.
fn check_setpoint(s: &Setpoint, stroke: f64, a: &SimulateArgs) -> Result<(), InputError> {
    let h = stroke / 2.0;
    let mm = |x: f64| super::fmt::num(pumpgrind::study::mm(x));
    let range = format!("accepted: |r| < L/2 = {} mm", mm(h));
    match s {
        Setpoint::Step(r) if r.abs() >= h => Err(InputError(format!(
            "--step = {}: the setpoint leaves the stroke; {range}",
            a.step
        ))),
        Setpoint::Pulses { amplitude, .. } if 2.0 * amplitude.abs() >= h => {
            Err(InputError(format!(
                "--step = {} with --pulses: the pulses reach 2 × the step, {} mm, outside the stroke; {range}",
                a.step,
                mm(2.0 * amplitude)
            )))
        }
        Setpoint::Profile(rows) => match rows.iter().position(|r| r.1.abs() >= h) {
            Some(i) => Err(InputError(format!(
                "--profile {}: data row {}: setpoint {} mm leaves the stroke; {range}",
                a.profile
                    .as_deref()
                    .map_or(String::new(), |p| p.display().to_string()),
                i + 1,
                mm(rows[i].1)
            ))),
            None => Ok(()),
        },
        _ => Ok(()),
    }
}

/// Every force setpoint inside the reach's accepted range (`study::ForceReach`): a step, the
/// pulses' 2 × the step, each profile row.
fn check_force(
    s: &Setpoint,
    reach: &study::ForceReach,
    a: &SimulateArgs,
) -> Result<(), InputError> {
    let n = super::fmt::num;
    let range = reach.range_text();
    let beyond = "beyond what the cylinder can hold on the part";
    match s {
        Setpoint::Step(f) if !reach.accepts(*f) => Err(InputError(format!(
            "--step = {}: {beyond}; {range}",
            a.step
        ))),
        Setpoint::Pulses { amplitude, .. } if !reach.accepts(2.0 * amplitude) => {
            Err(InputError(format!(
                "--step = {} with --pulses: the pulses reach 2 × the step, {} N, {beyond}; {range}",
                a.step,
                n(2.0 * amplitude)
            )))
        }
        Setpoint::Profile(rows) => match rows.iter().position(|r| !reach.accepts(r.1)) {
            Some(i) => Err(InputError(format!(
                "--profile {}: data row {}: setpoint {} N is {beyond}; {range}",
                a.profile
                    .as_deref()
                    .map_or(String::new(), |p| p.display().to_string()),
                i + 1,
                n(rows[i].1)
            ))),
            None => Ok(()),
        },
        _ => Ok(()),
    }
}

/// The smallest positive time of a profile row, and the smallest spacing of two, s.
const MIN_PROFILE_TIME: f64 = 1e-12;

/// The profile CSV: rows `time,setpoint` (s, `unit`; the setpoint multiplied by `factor` to
/// SI), an optional header, times ≥ 0 strictly ascending. Errors name the file and the line.
fn profile(path: &Path, unit: &str, factor: f64) -> Result<Vec<(f64, f64)>, InputError> {
    let shown = path.display();
    let text =
        super::input::read_text(path).map_err(|e| InputError(format!("--profile {shown}: {e}")))?;
    // A UTF-8 byte-order mark (spreadsheets write one) is not part of the first row: left
    // in, it made that row a "header" and dropped it.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut rows: Vec<(f64, f64)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let bad = |why: &str| {
            InputError(format!(
                "--profile {shown}: line {}: {line:?}: {why}",
                i + 1
            ))
        };
        let parts: Vec<&str> = line.split(',').map(str::trim).collect();
        if parts.len() != 2 {
            return Err(bad(&format!(
                "expected two fields time,setpoint (s, {unit})"
            )));
        }
        let (Ok(t), Ok(r)) = (parts[0].parse::<f64>(), parts[1].parse::<f64>()) else {
            if rows.is_empty() && parts[0].parse::<f64>().is_err() {
                continue; // a header
            }
            return Err(bad(&format!("not two numbers time,setpoint (s, {unit})")));
        };
        if !(t.is_finite() && r.is_finite()) {
            return Err(bad("time and setpoint must be finite"));
        }
        if t < 0.0 {
            return Err(bad("time must be >= 0 s"));
        }
        // The solver cannot start a piece that short from t = 0 ("stop time is at the
        // current state time" below about 1e-16 s); nothing the loop does is that fast.
        if t > 0.0 && t < MIN_PROFILE_TIME {
            return Err(bad(&format!(
                "time must be 0 or at least {MIN_PROFILE_TIME:e} s"
            )));
        }
        if rows.last().is_some_and(|p| t <= p.0) {
            return Err(bad("times must be strictly ascending"));
        }
        // Nor can it run a piece between two rows that close (0.1 and 0.1 + 1 ulp failed).
        if let Some(p) = rows.last()
            && t - p.0 < MIN_PROFILE_TIME
        {
            return Err(bad(&format!(
                "times must be at least {MIN_PROFILE_TIME:e} s apart (this row is {} s after the last)",
                super::fmt::rounded(t - p.0)
            )));
        }
        if rows.len() == MAX_PROFILE_ROWS {
            return Err(bad(&format!("more than {MAX_PROFILE_ROWS} rows")));
        }
        rows.push((t, r * factor));
    }
    if rows.is_empty() {
        return Err(InputError(format!(
            "--profile {shown}: no rows time,setpoint (s, {unit})"
        )));
    }
    Ok(rows)
}

fn opt(x: Option<f64>, unit: &str) -> String {
    match x {
        Some(v) if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Some(v) => format!("{}{unit}", sci(v)),
        None => "—".into(),
    }
}

fn case_text(o: &mut String, c: &Case, umax: f64) -> anyhow::Result<()> {
    writeln!(o, "{}", c.label)?;
    // The position loop's output in mm, the force loop's (the change from the preload) in N.
    let (scale, unit) = if c.loop_name == "force" {
        (1.0, "N")
    } else {
        (1e3, "mm")
    };
    if let Some(i) = &c.step_info {
        if let Some(why) = i.not_settled {
            writeln!(o, "  does not settle: {why}")?;
        }
        writeln!(
            o,
            "  rise {}   settling {}   overshoot {}   undershoot {}   peak {} at {}",
            opt(i.rise_time, " s"),
            opt(i.settling_time, " s"),
            opt(i.overshoot, " %"),
            opt(i.undershoot, " %"),
            opt(i.peak.map(|p| p * scale), &format!(" {unit}")),
            opt(i.peak_time, " s"),
        )?;
    }
    match (c.saturated_s, c.beyond_limit_s) {
        (Some(s), _) if s > 0.0 => writeln!(
            o,
            "  the valve saturated (|u| held at u_max = {} V) for {} s",
            sci(umax),
            sci(s)
        )?,
        (Some(_), _) => writeln!(o, "  the valve never saturated")?,
        (None, Some(b)) if b > 0.0 => writeln!(
            o,
            "  the linear design asks for |u| > u_max = {} V for {} s (peak {} V): the real valve would saturate",
            sci(umax),
            sci(b),
            sci(c.peak_voltage)
        )?,
        (None, _) => writeln!(
            o,
            "  peak voltage {} V (within ±u_max)",
            sci(c.peak_voltage)
        )?,
    }
    if let (Some(stop), Some(p), Some(m)) = (c.hit_end_stop, &c.peak_pressure_mpa, c.air_mass_kg) {
        writeln!(
            o,
            "  end stop {}   peak P1 {} MPa, P2 {} MPa   air used {} kg   solver steps {}",
            if stop { "HIT" } else { "not reached" },
            sci(p[0]),
            sci(p[1]),
            sci(m),
            c.solver_steps.unwrap_or(0)
        )?;
    }
    if let Some(true) = c.contact_opened {
        writeln!(o, "  the contact OPENED (the head left the part)")?;
    }
    if let Some(d) = c.max_abs_difference {
        writeln!(
            o,
            "  largest |y_nonlinear − y_linear| = {} {unit}",
            sci(d * scale)
        )?;
    }
    Ok(())
}

/// The force loop's reach from the preload and, for a setpoint beyond it, that the cylinder
/// cannot hold it.
fn reach_text(o: &mut String, r: &study::ForceReach, beyond: bool) -> anyhow::Result<()> {
    let by = |stroke: bool| if stroke { "the stroke" } else { "the supply" };
    writeln!(
        o,
        "reach from the preload F0 = {} N: ΔF from −{} N (limited by {}) to +{} N (limited by {})",
        sci(r.preload_n),
        sci(r.release_n),
        if r.release_by_stroke {
            "the stroke"
        } else {
            "the contact opening"
        },
        sci(r.push_n),
        by(r.push_by_stroke)
    )?;
    if beyond {
        writeln!(
            o,
            "  the setpoint is BEYOND what the cylinder can produce on the part: the nonlinear loop saturates at the reach (the linear design does not)"
        )?;
    }
    Ok(())
}

fn text(out: &Outcome, spec: &Spec, source: &str) -> anyhow::Result<String> {
    let mut o = String::new();
    let g = &out.pid;
    writeln!(
        o,
        "Simulation of the {} loop ({source} PID Kp = {}, Ki = {}, Kd = {}, Tf = {}; {}; horizon {} s, rtol {})",
        spec.loop_kind.name(),
        sci(g.kp),
        sci(g.ki),
        sci(g.kd),
        sci(g.tf),
        match out.rate_hz {
            Some(f) => format!("controller sampled at {} Hz", sci(f)),
            None => "continuous controller".into(),
        },
        sci(out.t_final),
        sci(spec.rtol)
    )?;
    if let Some(r) = &out.force_reach {
        reach_text(&mut o, r, out.beyond_reach == Some(true))?;
    }
    for c in &out.cases {
        case_text(&mut o, c, out.voltage_limit)?;
    }
    if !out.amplitude_sweep.is_empty() {
        sweep_text(&mut o, out, spec.loop_kind)?;
    }
    Ok(o)
}

/// The amplitude sweep's table and verdict (the force loop's amplitudes in N).
fn sweep_text(o: &mut String, out: &Outcome, l: Loop) -> anyhow::Result<()> {
    let (unit, scale) = match l {
        Loop::Position => ("mm", 1e3),
        Loop::Force(_) => ("N", 1.0),
    };
    writeln!(
        o,
        "Amplitude sweep (difference: largest relative difference of settling time, rise time, overshoot and trajectory)"
    )?;
    writeln!(
        o,
        "  {:>10}  {:>12}  {:>12}  {:>10}  {:>10}  {:>9}",
        format!("step {unit}"),
        "t_s linear",
        "t_s nonlin",
        "difference",
        "saturated",
        if l == Loop::Position {
            "end stop"
        } else {
            "opened"
        }
    )?;
    for r in &out.amplitude_sweep {
        writeln!(
            o,
            "  {:>10}  {:>12}  {:>12}  {:>10}  {:>10}  {:>9}",
            sci(r.amplitude_mm.unwrap_or(r.amplitude * scale)),
            opt(r.linear.settling_time, " s"),
            opt(r.nonlinear.settling_time, " s"),
            // Infinite when only one model settles: said, not printed as inf (JSON: "inf").
            if r.difference.is_finite() {
                opt(Some(100.0 * r.difference), " %")
            } else {
                "unsettled".to_string()
            },
            format!("{} s", sci(r.saturated_s)),
            match (l, r.hit_end_stop, r.contact_opened) {
                (Loop::Position, true, _) => "hit",
                (Loop::Force(_), _, Some(true)) => "yes",
                _ => "no",
            }
        )?;
    }
    match out.linear_fails_from {
        Some(a) => writeln!(
            o,
            "The linear design stops holding (difference > {} %) from a {} {unit} step.",
            sci(100.0 * out.threshold),
            sci(out.linear_fails_from_mm.unwrap_or(a * scale))
        )?,
        None => writeln!(
            o,
            "The linear design holds (difference ≤ {} %) over the whole sweep.",
            sci(100.0 * out.threshold)
        )?,
    }
    Ok(())
}

/// The trajectories on the common grid: `t,r` then `y,u` per case (and the nonlinear
/// pressures), SI units but pressures in MPa.
fn csv(out: &Outcome) -> anyhow::Result<String> {
    let mut header = vec!["t".to_string(), "r".to_string()];
    for c in &out.cases {
        header.push(format!("y_{}", c.model));
        header.push(format!("u_{}", c.model));
        if c.trace.p.is_some() {
            header.push(format!("p1_mpa_{}", c.model));
            header.push(format!("p2_mpa_{}", c.model));
        }
    }
    let mut w = render::Csv::new(&header)?;
    let Some(first) = out.cases.first() else {
        return w.finish();
    };
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for k in 0..first.trace.t.len() {
        row.clear();
        row.push(format!("{:e}", first.trace.t[k]));
        row.push(format!("{:e}", first.trace.r[k]));
        for c in &out.cases {
            row.push(format!("{:e}", c.trace.y[k]));
            row.push(format!("{:e}", c.trace.u[k]));
            if let Some((p1, p2)) = &c.trace.p {
                row.push(format!("{:e}", p1[k] / 1e6));
                row.push(format!("{:e}", p2[k] / 1e6));
            }
        }
        w.record(&row)?;
    }
    w.finish()
}

fn panel(title: &str, y_label: &str, series: Vec<Series>, hlines: Vec<HLine>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time t (s)".into(),
        y_label: y_label.into(),
        series,
        hlines,
        vlines: Vec::new(),
        log_x: false,
        x_range: None,
        y_range: None,
    }
}

fn figure(out: &Outcome) -> Figure {
    let series = |c: &Case, y: &[f64], scale: f64| Series {
        label: c.model.to_string(),
        x: c.trace.t.clone(),
        y: y.iter().map(|v| v * scale).collect(),
        dashed: c.model == "linear",
    };
    // The position loop in mm; the force loop's change from the preload in N.
    let force = out.cases.first().is_some_and(|c| c.loop_name == "force");
    let scale = if force { 1.0 } else { 1e3 };
    let mut pos: Vec<Series> = out
        .cases
        .iter()
        .map(|c| series(c, &c.trace.y, scale))
        .collect();
    if let Some(c) = out.cases.first() {
        pos.push(Series {
            label: "setpoint r".into(),
            x: c.trace.t.clone(),
            y: c.trace.r.iter().map(|v| v * scale).collect(),
            dashed: true,
        });
    }
    let volt = out
        .cases
        .iter()
        .map(|c| series(c, &c.trace.u, 1.0))
        .collect();
    let limits = vec![
        HLine {
            y: out.voltage_limit,
            label: Some("±u_max".into()),
        },
        HLine {
            y: -out.voltage_limit,
            label: None,
        },
    ];
    let mut panels = vec![
        if force {
            panel(
                "Contact force",
                "force change F_c − F0 (N)",
                pos,
                Vec::new(),
            )
        } else {
            panel("Position", "displacement y (mm)", pos, Vec::new())
        },
        panel("Valve voltage", "voltage u (V)", volt, limits),
    ];
    if !out.amplitude_sweep.is_empty() {
        panels.push(sweep_panel(out, force));
    }
    let title = out
        .cases
        .first()
        .map_or_else(String::new, |c| c.label.clone());
    Figure {
        title: format!("Linear design vs nonlinear plant: {title}"),
        columns: 1,
        panels,
        panel_width: 1000,
        panel_height: 380,
    }
}

/// The sweep's largest difference (%) against the amplitude (mm, or |ΔF| in N), log x.
fn sweep_panel(out: &Outcome, force: bool) -> Panel {
    let mut p = panel(
        "Amplitude sweep",
        "difference nonlinear vs linear (%)",
        vec![Series {
            label: "largest relative metric difference".into(),
            x: out
                .amplitude_sweep
                .iter()
                .map(|r| r.amplitude_mm.unwrap_or(r.amplitude.abs()))
                .collect(),
            y: out
                .amplitude_sweep
                .iter()
                .map(|r| (100.0 * r.difference).min(1e4))
                .collect(),
            dashed: false,
        }],
        vec![HLine {
            y: 100.0 * out.threshold,
            label: Some("10 %".into()),
        }],
    );
    p.x_label = if force {
        "force step |ΔF| (N)".into()
    } else {
        "step amplitude (mm)".into()
    };
    p.log_x = true;
    p
}

#[cfg(test)]
mod tests {
    use super::solver_failure;
    use pumpgrind::error::NumericalError;

    /// A profile saved with a UTF-8 byte-order mark keeps its first row (0 s, 1 mm): the mark
    /// made it a "header" and the setpoint was 0 until the second row. With a real header
    /// the BOM is before the header, which is still skipped.
    #[test]
    fn a_profile_with_a_byte_order_mark_keeps_its_first_row() {
        let dir = std::env::temp_dir().join(format!("pumpgrind-bom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, text) in [
            ("bom.csv", "\u{feff}0,1\n5,2\n"),
            ("bom_header.csv", "\u{feff}time,setpoint\n0,1\n5,2\n"),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, text).unwrap();
            let rows = super::profile(&path, "mm", 1e-3).unwrap();
            assert_eq!(rows, vec![(0.0, 1e-3), (5.0, 2e-3)], "{name}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A solver that stopped is one line without its 10-number state: what stopped, when,
    /// what to change; exit 1 (not bad input). Other errors pass through unchanged.
    #[test]
    fn a_solver_failure_is_one_line_without_the_state() {
        let e = pumpgrind::Error::Core(ctrlkit::Error::Numerical(NumericalError::SolverFailed {
            t: 1.6348,
            state: vec![1.0e-3, 2.0, 6.8e5, 7.0e5, 1e-4, 2e-4, 3e-4, 0.5, 0.0, 0.0],
            why: "step limit of 2000000 reached before t_final = 7.32".into(),
        }));
        let plain = e.to_string();
        assert!(plain.contains("x = ["), "{plain}");
        let e = solver_failure(e, "force", 1e-9);
        let argv: Vec<String> = ["pumpgrind", "simulate"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let line = super::super::error_line(&e, &argv);
        assert_eq!(line.lines().count(), 1, "{line}");
        for needle in [
            "force loop",
            "t = 1.6348e0 s",
            "step limit of 2000000",
            "--rtol (now 1.0000e-9)",
            "--t-final",
        ] {
            assert!(line.contains(needle), "{line} lacks {needle}");
        }
        assert!(
            !line.contains("x = [") && !line.contains("680000"),
            "{line}"
        );
        assert_eq!(super::super::exit_code(&e), 1);
        let other = pumpgrind::Error::invalid(pumpgrind::Param::Load, "1 N", "test");
        let passed = solver_failure(other, "force", 1e-9);
        assert!(passed.downcast_ref::<pumpgrind::Error>().is_some());
    }
}
