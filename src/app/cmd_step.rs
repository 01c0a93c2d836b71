//! `pumpgrind step`: step responses of the cylinders' loops (Fig. 7–10) or of any transfer
//! function, with exact step metrics, a plot and the samples as CSV.

use std::fmt::Write as _;

use pumpgrind::pneumatic::loops::Loop;
use pumpgrind::sim::{StepOptions, StepResponse};
use pumpgrind::study::metrics::StepMetrics;
use pumpgrind::study::steps::{Channel, step_case, tf_step};
use pumpgrind::study::{CylinderPlant, Dimensions};
use pumpgrind::{ParamSet, Params, Tf, pneumatic};
use serde::Serialize;

use super::cli::{OutputArg, StepArgs};
use super::fmt::sci;
use super::plot::{Figure, HLine, Panel, Series, VLine};
use super::{InputError, cylinder, loop_kind, operating, output, polyarg, render, units, variant};

/// Points per plotted series at most (min/max decimation keeps the envelope).
const PLOT_POINTS: usize = 4000;

/// One simulated case.
struct Case {
    label: String,
    short: String,
    channel: Tf,
    response: StepResponse,
    cylinder: Option<CylKey>,
}

/// A cylinder case: bore, rod and stroke in mm, and the loop.
type CylKey = (f64, f64, f64, Loop);

fn options(a: &StepArgs) -> anyhow::Result<StepOptions> {
    let band = units::fraction_in(
        "--settle-band",
        &a.settle_band,
        "[1e-10, 50) %, i.e. [1e-12, 0.5)",
    )
    .map_err(InputError)?;
    let t_final = a
        .t_final
        .as_deref()
        .map(|t| units::duration("--t-final", t))
        .transpose()
        .map_err(InputError)?;
    let samples = a.samples.as_deref().map(parse_samples).transpose()?;
    let opts = StepOptions {
        amplitude: a.amplitude,
        band,
        t_final,
        samples,
        resolve: None,
    };
    opts.validate()?;
    Ok(opts)
}

pub fn run(a: &StepArgs) -> anyhow::Result<String> {
    let opts = options(a)?;
    let (plot_out, csv_out) =
        output::OutputTarget::plot_and_csv(a.plot.as_deref(), a.csv.as_deref())?;
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    let cases = if let (Some(n), Some(d)) = (&a.num, &a.den) {
        let g = polyarg::proper_transfer_function(n, d)?;
        let case = tf_step(&g, &opts)?;
        vec![Case {
            label: format!("G(s) = {g}"),
            short: "G(s)".into(),
            channel: case.channel,
            response: case.response,
            cylinder: None,
        }]
    } else {
        cylinder_cases(a, &set, &params, &opts)?
    };
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(
            &figure(&cases, a, &super::fmt::cylinder_table(&set)),
            t.format(),
        )?)?;
    }
    if let Some(t) = &csv_out {
        t.write(csv(&cases)?.as_bytes())?;
    }
    if a.common.json {
        let cases: Vec<CaseJson> = cases.iter().map(CaseJson::of).collect();
        return render::json(&StepJson { cases });
    }
    text(&cases, opts.band)
}

/// Refuse a run whose trajectories together exceed the sample budget, before allocating.
fn budget(a: &StepArgs, samples: Option<usize>, count: usize) -> Result<(), InputError> {
    let budget = pumpgrind::sim::simulate::RUN_SAMPLE_BUDGET;
    match (samples, a.samples.as_deref()) {
        (Some(n), Some(s)) if n.saturating_mul(count) > budget => Err(InputError(format!(
            "--samples = {s}: {count} cases × {n} samples exceed the budget of {budget} samples per run (≈ 12 bytes each); accepted: --samples in [2, {}]",
            budget / count
        ))),
        _ => Ok(()),
    }
}

/// The steps of the cylinders named by the flags (one, or `--all`).
fn cylinder_cases(
    a: &StepArgs,
    set: &ParamSet,
    params: &Params,
    opts: &StepOptions,
) -> anyhow::Result<Vec<Case>> {
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let l = loop_kind(a.loop_, &a.model);
    let cylinders = match cylinder(&a.cyl, set)? {
        Some(c) => vec![c],
        None if a.all => pneumatic::table2(set)?,
        None => {
            return Err(InputError(
                "give a cylinder with --bore MM --stroke MM, --all for Table 2, or --num/--den"
                    .into(),
            )
            .into());
        }
    };
    budget(a, opts.samples, cylinders.len())?;
    let channel = match a.output {
        OutputArg::Y => Channel::Y,
        OutputArg::E => Channel::E,
        OutputArg::U => Channel::U,
    };
    let kind = if a.open { "open" } else { "closed" };
    let mut cases = Vec::new();
    for c in cylinders {
        let p = CylinderPlant::build_at(set, params, c, v, op, "--load")?;
        let case = step_case(&p, l, a.open, channel, opts)?;
        let (d, rod, stroke) = (p.dims.bore_mm, p.dims.rod_mm, p.dims.stroke_mm);
        cases.push(Case {
            label: format!(
                "{kind} {} loop{}, D = {d} mm, d = {rod} mm, L = {stroke} mm, variant {}",
                l.name(),
                match (a.open, a.output) {
                    (false, OutputArg::E) => " (error e = r − y)",
                    (false, OutputArg::U) => " (valve voltage u)",
                    _ => "",
                },
                v.name()
            ),
            short: format!("D={d} L={stroke}"),
            channel: case.channel,
            response: case.response,
            cylinder: Some((d, rod, stroke, l)),
        });
    }
    Ok(cases)
}

fn parse_samples(s: &str) -> Result<usize, InputError> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| InputError(format!("--samples = {s:?}: not a number")))?;
    let max = pumpgrind::sim::simulate::MAX_SAMPLES as f64;
    if !(x.is_finite() && x.fract() == 0.0 && x >= 2.0) {
        return Err(InputError(format!(
            "--samples = {s}: must be a whole number in [2, {max:e}]"
        )));
    }
    if x > max {
        return Err(InputError(format!(
            "--samples = {s}: more than {max:e} samples (≈ 12 bytes each) would use too much memory; accepted: [2, {max:e}]"
        )));
    }
    Ok(x as usize)
}

/// The JSON of `step` (docs/json.md).
#[derive(Serialize)]
struct StepJson<'a> {
    cases: Vec<CaseJson<'a>>,
}

#[derive(Serialize)]
struct CaseJson<'a> {
    label: &'a str,
    #[serde(serialize_with = "pumpgrind::num::vec_f64")]
    num: Vec<f64>,
    #[serde(serialize_with = "pumpgrind::num::vec_f64")]
    den: Vec<f64>,
    #[serde(flatten)]
    cylinder: Option<CylinderJson>,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    t_final: f64,
    samples: usize,
    step_info: StepMetrics,
}

#[derive(Serialize)]
struct CylinderJson {
    #[serde(flatten)]
    dims: Dimensions,
    #[serde(rename = "loop")]
    loop_name: &'static str,
}

impl<'a> CaseJson<'a> {
    fn of(c: &'a Case) -> Self {
        let g = c.response.trajectory.grid();
        CaseJson {
            label: &c.label,
            num: c.channel.num().descending(),
            den: c.channel.den().descending(),
            cylinder: c
                .cylinder
                .map(|(bore_mm, rod_mm, stroke_mm, l)| CylinderJson {
                    dims: Dimensions {
                        bore_mm,
                        rod_mm,
                        stroke_mm,
                    },
                    loop_name: l.name(),
                }),
            t_final: g.t_final(),
            samples: g.samples(),
            step_info: StepMetrics::from(&c.response.info),
        }
    }
}

fn opt(x: Option<f64>, unit: &str) -> String {
    match x {
        Some(v) if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Some(v) => format!("{}{unit}", sci(v)),
        None => "—".into(),
    }
}

fn text(cases: &[Case], band: f64) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(
        o,
        "Step responses (settling band {}%, times refined in continuous time)",
        band * 100.0
    )?;
    for c in cases {
        let i = &c.response.info;
        writeln!(o, "{}", c.label)?;
        if !i.is_settled() {
            let n = i.not_settled();
            let why = n.map_or("", |n| n.name());
            // Unresolved is a stable response (every mode decays) whose metrics are not
            // given: "does not settle" would say the opposite of the truth.
            if n == Some(pumpgrind::sim::stepinfo::NotSettled::Unresolved) {
                writeln!(o, "  no metrics (stable: it settles, but {why})")?;
            } else {
                writeln!(o, "  does not settle: {why}")?;
            }
        }
        writeln!(
            o,
            "  rise {}   settling {}   overshoot {}   undershoot {}",
            opt(i.rise_time(), " s"),
            opt(i.settling_time(), " s"),
            opt(i.overshoot(), " %"),
            opt(i.undershoot(), " %")
        )?;
        writeln!(
            o,
            "  peak {} at {}   settling min {} max {}   steady state {}",
            opt(i.peak(), ""),
            opt(i.peak_time(), " s"),
            opt(i.settling_min(), ""),
            opt(i.settling_max(), ""),
            opt(i.steady_state(), "")
        )?;
    }
    Ok(o)
}

/// Time and output of a case, decimated to at most `PLOT_POINTS` points (min and max of each
/// bucket, in time order) and, on the automatic horizon, cut at twice the settling time
/// where there is one; a horizon the user gave (`whole`) is plotted whole (a 100-s
/// `--t-final` showed 12 s of it, 1e10 s no curve at all).
fn series(c: &Case, label: String, whole: bool) -> Series {
    let tr = &c.response.trajectory;
    let t = tr.times();
    let y = &tr.y()[0];
    let end = match c.response.info.settling_time() {
        Some(ts) if ts > 0.0 && !whole => t.partition_point(|&x| x <= 2.0 * ts).max(2).min(t.len()),
        _ => t.len(),
    };
    let (xs, ys) = super::plot::decimate(&t[..end], &y[..end], PLOT_POINTS);
    Series {
        label,
        x: xs,
        y: ys,
        dashed: false,
    }
}

fn y_label(c: &Case) -> String {
    match c.cylinder {
        Some((_, _, _, Loop::Position)) => "displacement y (m per m of reference)".into(),
        Some((_, _, _, Loop::Force(_))) => "force F (N per N of setpoint)".into(),
        None => "output y".into(),
    }
}

fn band_lines(c: &Case) -> Vec<HLine> {
    let i = &c.response.info;
    match i.steady_state() {
        Some(yf) if yf.is_finite() && i.is_settled() => {
            let w = i.band() * (yf - c.response.trajectory.y()[0][0]).abs();
            vec![
                HLine {
                    y: yf + w,
                    label: Some(format!("±{}% band", i.band() * 100.0)),
                },
                HLine {
                    y: yf - w,
                    label: None,
                },
            ]
        }
        _ => Vec::new(),
    }
}

/// The time axis of a horizon the user gave (`whole`): [0, its last sample], so the axis is
/// the horizon asked for (a 3-s `--t-final` ran its axis to 6 s); `None` lets the axis fit.
fn time_range(c: &Case, whole: bool) -> Option<(f64, f64)> {
    let end = c.response.trajectory.times().last().copied()?;
    (whole && end > 0.0).then_some((0.0, end))
}

/// The figure of a single case, its band and settling time (when inside the plotted horizon)
/// marked.
fn single(c: &Case, whole: bool) -> Figure {
    let i = &c.response.info;
    let shown = |ts: f64| time_range(c, whole).is_none_or(|(_, end)| ts <= end);
    let vlines = i
        .settling_time()
        .filter(|&ts| shown(ts))
        .map(|ts| VLine {
            x: ts,
            label: Some(format!("t_s = {:.4} s", ts)),
        })
        .into_iter()
        .collect();
    let label = match i.settling_time() {
        Some(ts) => format!("{} (t_s = {ts:.4} s)", c.short),
        None => format!("{} (does not settle)", c.short),
    };
    Figure {
        title: format!("Step response, {}", c.label),
        panels: vec![Panel {
            title: c.short.clone(),
            x_label: "time t (s)".into(),
            y_label: y_label(c),
            series: vec![series(c, label, whole)],
            hlines: band_lines(c),
            vlines,
            log_x: false,
            x_range: time_range(c, whole),
            y_range: None,
        }],
        columns: 1,
        panel_width: 1100,
        panel_height: 560,
    }
}

fn figure(cases: &[Case], a: &StepArgs, table: &str) -> Figure {
    let kind = if a.open { "open" } else { "closed" };
    let whole = a.t_final.is_some();
    if let [c] = cases {
        return single(c, whole);
    }
    // The paper's layout: one panel per bore (its strokes), then one per stroke (its bores).
    let mut bores: Vec<f64> = Vec::new();
    let mut strokes: Vec<f64> = Vec::new();
    for c in cases {
        if let Some((d, _, l, _)) = c.cylinder {
            if !bores.contains(&d) {
                bores.push(d);
            }
            if !strokes.contains(&l) {
                strokes.push(l);
            }
        }
    }
    let label_of = |c: &Case, what: String| match c.response.info.settling_time() {
        Some(ts) => format!("{what} (t_s = {ts:.3} s)"),
        None => format!("{what} (does not settle)"),
    };
    let group =
        |title: String, keep: &dyn Fn(&CylKey) -> bool, name: &dyn Fn(&CylKey) -> String| {
            let members: Vec<&Case> = cases
                .iter()
                .filter(|c| c.cylinder.as_ref().is_some_and(keep))
                .collect();
            Panel {
                title,
                x_label: "time t (s)".into(),
                y_label: members.first().map_or_else(String::new, |c| y_label(c)),
                series: members
                    .iter()
                    .filter_map(|c| {
                        c.cylinder
                            .map(|cy| series(c, label_of(c, name(&cy)), whole))
                    })
                    .collect(),
                hlines: members.first().map_or_else(Vec::new, |c| band_lines(c)),
                vlines: Vec::new(),
                log_x: false,
                x_range: members.first().and_then(|c| time_range(c, whole)),
                y_range: None,
            }
        };
    let mut panels: Vec<Panel> = bores
        .iter()
        .map(|&d| {
            let rod = cases
                .iter()
                .filter_map(|c| c.cylinder)
                .find(|c| c.0 == d)
                .map_or(0.0, |c| c.1);
            group(format!("D = {d} mm, d = {rod} mm"), &|c| c.0 == d, &|c| {
                format!("L = {} mm", c.2)
            })
        })
        .collect();
    panels.extend(strokes.iter().map(|&l| {
        group(format!("L = {l} mm"), &|c| c.2 == l, &|c| {
            format!("D = {} mm", c.0)
        })
    }));
    let lp = cases
        .first()
        .and_then(|c| c.cylinder)
        .map_or("position", |c| c.3.name());
    Figure {
        title: format!(
            "Step responses of the {kind} {lp} loops ({table}): by bore (top), by stroke (bottom)"
        ),
        columns: bores.len().max(1),
        panels,
        panel_width: 640,
        panel_height: 420,
    }
}

/// The trajectories as CSV: `t,y,u` (with a quoted `case` column first for several cases).
fn csv(cases: &[Case]) -> anyhow::Result<String> {
    let multi = cases.len() > 1;
    let header: &[&str] = if multi {
        &["case", "t", "y", "u"]
    } else {
        &["t", "y", "u"]
    };
    let mut out = render::Csv::new(header)?;
    for c in cases {
        let tr = &c.response.trajectory;
        let u = tr.input_values(0)?; // input 0: the step
        if multi {
            out.key([c.short.as_str()])?;
        }
        for ((t, y), u) in tr.times().iter().zip(&tr.y()[0]).zip(&u) {
            out.numbers(&[*t, *y, *u], None)?;
        }
    }
    out.finish()
}
