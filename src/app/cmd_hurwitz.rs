//! `pumpgrind hurwitz`: Hurwitz minors, Routh array, margins and steady-state errors of the
//! cylinders' loops (Section 5), or of any polynomial or open loop.

use std::fmt::Write as _;

use pumpgrind::num::Num;
use pumpgrind::pneumatic::loops::{self, Contact, Loop, Margins};
use pumpgrind::stability::{
    RootCheck, RouthSpecial, Split, Stability, SteadyState, Verdict, analyze, root_check,
    steady_state,
};
use pumpgrind::study::Dimensions;
use pumpgrind::{Plant, Poly, Tf, Variant, pneumatic};
use serde::Serialize;

use super::cli::HurwitzArgs;
use super::fmt::{mm, sci};
use super::{InputError, cylinder, loop_kind, operating, plant_params, polyarg, render, variant};

/// One analysed case: the polynomial's stability, and for loops the steady state.
struct Case {
    label: String,
    stability: Stability,
    /// The counts cross-checked against the roots (`None` when the roots could not be
    /// computed).
    check: Option<RootCheck>,
    steady: Option<SteadyState>,
    cylinder: Option<(Plant, Loop, Margins)>,
}

pub fn run(a: &HurwitzArgs) -> anyhow::Result<String> {
    if !a.amplitude.is_finite() || a.amplitude == 0.0 {
        return Err(InputError(format!(
            "--amplitude = {}: must be a finite non-zero number",
            super::fmt::num(a.amplitude)
        ))
        .into());
    }
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    if let Some(text) = &a.poly {
        let p = polyarg::parse("--poly", text, false)?;
        let stability = analyze(&p)?;
        let case = Case {
            label: "polynomial".into(),
            check: root_check(&stability).ok(),
            stability,
            steady: None,
            cylinder: None,
        };
        return output(a, &[case], false);
    }
    if let (Some(n), Some(d)) = (&a.num, &a.den) {
        let g = polyarg::transfer_function(n, d)?;
        let one = Tf::one();
        let stability = analyze(&pumpgrind::stability::characteristic(&g, &one))?;
        let case = Case {
            label: format!("unity feedback of G = {g}"),
            check: root_check(&stability).ok(),
            stability,
            steady: Some(steady_state(&g, &one, a.amplitude)?),
            cylinder: None,
        };
        return output(a, &[case], false);
    }
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let l = loop_kind(a.loop_, &a.model);
    let cylinders = match cylinder(&a.cyl, &set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(&set)?,
    };
    let all = cylinders.len() > 1 || a.cyl.bore.is_none();
    let mut cases = Vec::with_capacity(cylinders.len());
    for c in cylinders {
        let plant = Plant::build(&plant_params(&set, &params, &c, op)?, c, v)?;
        let g = l.open_loop(&plant).clone();
        let chi = loops::characteristic(&plant, l, 1.0);
        let m = loops::margins(&plant, l);
        let stability = analyze(&chi)?;
        cases.push(Case {
            check: root_check(&stability).ok(),
            label: format!(
                "{} loop, {}, variant {}",
                l.name(),
                super::fmt::cylinder(&c),
                v.name()
            ),
            stability,
            steady: Some(steady_state(&g, &Tf::one(), a.amplitude)?),
            cylinder: Some((plant, l, m)),
        });
    }
    output(a, &cases, all)
}

fn output(a: &HurwitzArgs, cases: &[Case], table: bool) -> anyhow::Result<String> {
    if a.common.json {
        let mut list: Vec<Shown> = cases.iter().map(|c| shown(c, a.amplitude)).collect();
        return if cases.iter().any(|c| c.cylinder.is_some()) {
            #[derive(Serialize)]
            struct Cylinders<'a> {
                cylinders: Vec<Shown<'a>>,
            }
            render::json(&Cylinders { cylinders: list })
        } else if list.len() == 1 {
            render::json(&list.remove(0))
        } else {
            anyhow::bail!("internal error: {} cases without a cylinder", list.len())
        };
    }
    if table {
        return summary_table(cases, a.amplitude);
    }
    let mut o = String::new();
    for c in cases {
        detail(&mut o, c, a.amplitude)?;
    }
    Ok(o)
}

/// One case of `hurwitz --json` (docs/json.md).
#[derive(Serialize)]
struct Shown<'a> {
    label: &'a str,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    cylinder: Option<CylinderShown>,
    #[serde(serialize_with = "pumpgrind::num::poly")]
    characteristic: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::poly")]
    normalized: &'a Poly,
    scaling: Scaling,
    #[serde(serialize_with = "rows")]
    hurwitz_matrix: &'a [Vec<f64>],
    #[serde(serialize_with = "minors")]
    minors: &'a [Split],
    #[serde(serialize_with = "pumpgrind::num::vec_f64")]
    relative_minors: &'a [f64],
    stable: bool,
    marginal: bool,
    verdict: &'static str,
    #[serde(serialize_with = "pumpgrind::num::display")]
    reason: pumpgrind::stability::Reason,
    #[serde(serialize_with = "count")]
    rhp_roots: Option<usize>,
    #[serde(serialize_with = "count")]
    imag_roots: Option<usize>,
    count_method: &'static str,
    root_check: Option<RootCheckShown>,
    #[serde(serialize_with = "rows")]
    routh: &'a [Vec<f64>],
    routh_special: Vec<Special<'a>>,
    steady_state: Option<SteadyShown>,
}

/// The keys a cylinder's loop adds to its case.
#[derive(Serialize)]
struct CylinderShown {
    #[serde(flatten)]
    dims: Dimensions,
    #[serde(rename = "loop")]
    loop_: &'static str,
    variant: Variant,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    f_min: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k_crit: f64,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    w_crit: Option<f64>,
}

#[derive(Serialize)]
struct Scaling {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    alpha: f64,
    exponent: i64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    leading: f64,
    note: &'static str,
}

#[derive(Serialize)]
struct RootCheckShown {
    rhp: usize,
    lhp: usize,
    near_axis: usize,
    agrees: bool,
}

#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Special<'a> {
    Epsilon {
        power: usize,
        #[serde(serialize_with = "pumpgrind::num::f64")]
        epsilon: f64,
    },
    ZeroRow {
        power: usize,
        #[serde(serialize_with = "pumpgrind::num::poly")]
        auxiliary: &'a Poly,
    },
}

#[derive(Serialize)]
struct SteadyShown {
    #[serde(rename = "type")]
    system_type: usize,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    kp: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    kv: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    ka: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    amplitude: f64,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    step: Option<f64>,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    ramp: Option<f64>,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    parabola: Option<f64>,
    final_value_theorem: String,
}

/// Rows of numbers (the Hurwitz matrix, the Routh array).
fn rows<S: serde::Serializer>(rows: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(
        rows.iter()
            .map(|r| r.iter().map(|&x| Num(x)).collect::<Vec<_>>()),
    )
}

/// A root count, or `"undecided"`.
fn count<S: serde::Serializer>(c: &Option<usize>, s: S) -> Result<S::Ok, S::Error> {
    match c {
        Some(n) => s.serialize_u64(*n as u64),
        None => s.serialize_str("undecided"),
    }
}

/// The Hurwitz minors: a number in the f64 range, else its decimal text (documented in
/// docs/json.md), never inf or 0 for a minor that is neither.
fn minors<S: serde::Serializer>(ms: &[Split], s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    #[serde(untagged)]
    enum Minor {
        Number(Num),
        Text(String),
    }
    s.collect_seq(ms.iter().map(|&m| {
        if m.in_range() {
            Minor::Number(Num(m.value()))
        } else {
            Minor::Text(minor_text(m))
        }
    }))
}

fn shown(c: &Case, amplitude: f64) -> Shown<'_> {
    let s = &c.stability;
    Shown {
        label: &c.label,
        cylinder: c.cylinder.as_ref().map(|(plant, l, mg)| {
            let cy = plant.cylinder;
            CylinderShown {
                dims: Dimensions::of(&cy),
                loop_: l.name(),
                variant: plant.variant,
                f_min: mg.f_min,
                k_crit: mg.k_crit,
                w_crit: mg.w_crit,
            }
        }),
        characteristic: &s.characteristic,
        normalized: &s.normalization.poly,
        scaling: Scaling {
            alpha: s.normalization.alpha,
            exponent: s.normalization.exponent,
            leading: s.normalization.leading,
            note: "normalized(z) = characteristic(alpha·z) / (leading·alpha^n); matrix, minors and Routh array are of the normalized polynomial",
        },
        hurwitz_matrix: &s.hurwitz_matrix,
        minors: &s.minors_split,
        relative_minors: &s.relative_minors,
        stable: s.verdict == Verdict::Stable,
        marginal: s.verdict == Verdict::Marginal,
        verdict: s.verdict.name(),
        reason: s.reason(),
        rhp_roots: s.rhp_roots,
        imag_roots: s.imag_roots,
        count_method: s.method.name(),
        root_check: c.check.map(|k| RootCheckShown {
            rhp: k.rhp,
            lhp: k.lhp,
            near_axis: k.near_axis,
            agrees: k.agrees,
        }),
        routh: &s.routh.rows,
        routh_special: s
            .routh
            .specials
            .iter()
            .map(|sp| match sp {
                RouthSpecial::Epsilon { power, epsilon } => Special::Epsilon {
                    power: *power,
                    epsilon: *epsilon,
                },
                RouthSpecial::ZeroRow { power, auxiliary } => Special::ZeroRow {
                    power: *power,
                    auxiliary,
                },
            })
            .collect(),
        steady_state: c.steady.as_ref().map(|e| steady(e, amplitude)),
    }
}

fn steady(e: &SteadyState, amplitude: f64) -> SteadyShown {
    let final_value_theorem = if e.step.is_some() {
        "applies: closed loop stable".to_string()
    } else {
        format!(
            "does not apply: the closed loop is {}",
            e.closed_loop.name()
        )
    };
    SteadyShown {
        system_type: e.constants.system_type,
        kp: e.constants.kp,
        kv: e.constants.kv,
        ka: e.constants.ka,
        amplitude,
        step: e.step,
        ramp: e.ramp,
        parabola: e.parabola,
        final_value_theorem,
    }
}

/// A Hurwitz minor as text: [`sci`] in the f64 range, the same notation from its split form
/// beyond it (a degree-60 minor can exceed 1e308).
fn minor_text(m: Split) -> String {
    if m.in_range() {
        sci(m.value())
    } else {
        let (d, k) = m.decimal();
        format!("{d:.4}e{k}")
    }
}

fn opt_sci(x: Option<f64>) -> String {
    match x {
        None => "n/a".into(),
        Some(v) if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Some(v) => sci(v),
    }
}

fn num_text(x: f64) -> String {
    opt_sci(Some(x))
}

/// The text block of one case: polynomial, Hurwitz minors, Routh array, root counts,
/// verdict, and for cylinders the margins and steady state, then a blank line.
fn detail(o: &mut String, c: &Case, amplitude: f64) -> anyhow::Result<()> {
    let s = &c.stability;
    writeln!(o, "{}", c.label)?;
    writeln!(o, "  characteristic polynomial: {}", s.characteristic)?;
    normalised_text(o, s)?;
    hurwitz_text(o, s)?;
    routh_text(o, s)?;
    verdict_text(o, c)?;
    if let Some((plant, l, m)) = &c.cylinder {
        margins_text(o, plant, *l, m, s.verdict)?;
    }
    if let Some(e) = &c.steady {
        steady_text(o, e, amplitude)?;
    }
    writeln!(o)?;
    Ok(())
}

/// The normalised polynomial and how it was scaled (s = α·z, divided by the leading term).
fn normalised_text(o: &mut String, s: &Stability) -> anyhow::Result<()> {
    let nz = &s.normalization;
    if nz.exponent == 0 {
        writeln!(
            o,
            "  normalised (divided by {}; coefficients already O(1), not rescaled): {}",
            sci(nz.leading),
            nz.poly.format_with("z")
        )?;
    } else {
        writeln!(
            o,
            "  normalised: s = α·z, α = 2^{} = {}, divided by {}·α^n:",
            nz.exponent,
            sci(nz.alpha),
            sci(nz.leading)
        )?;
        writeln!(o, "    {}", nz.poly.format_with("z"))?;
    }
    Ok(())
}

/// The Hurwitz matrix (Eq. 29) and its leading minors with their scale-relative values.
fn hurwitz_text(o: &mut String, s: &Stability) -> anyhow::Result<()> {
    writeln!(o, "  Hurwitz matrix of the normalised polynomial (Eq. 29):")?;
    for row in &s.hurwitz_matrix {
        let cells: Vec<String> = row.iter().map(|&x| format!("{:>11}", sci(x))).collect();
        writeln!(o, "    [{} ]", cells.join(""))?;
    }
    for (k, (d, r)) in s.minors_split.iter().zip(&s.relative_minors).enumerate() {
        writeln!(
            o,
            "  Δ{} = {:>11}   (Δ{}/scale = {:.3e})",
            k + 1,
            minor_text(*d),
            k + 1,
            r
        )?;
    }
    Ok(())
}

/// The Routh array, the roots removed at the origin, and the special cases met.
fn routh_text(o: &mut String, s: &Stability) -> anyhow::Result<()> {
    writeln!(o, "  Routh array of the normalised polynomial:")?;
    let n = s.routh.rows.len();
    for (i, row) in s.routh.rows.iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|&x| format!("{:>12}", sci(x))).collect();
        writeln!(
            o,
            "    z^{:<2} |{}",
            n - 1 - i + s.zero_roots,
            cells.join("")
        )?;
    }
    if s.zero_roots > 0 {
        writeln!(
            o,
            "    ({} root(s) at the origin removed first)",
            s.zero_roots
        )?;
    }
    for sp in &s.routh.specials {
        match sp {
            RouthSpecial::Epsilon { power, epsilon } => writeln!(
                o,
                "    special: zero first entry in row z^{power}, replaced by ε = {}",
                sci(*epsilon)
            )?,
            RouthSpecial::ZeroRow { power, auxiliary } => writeln!(
                o,
                "    special: row z^{power} all zero; auxiliary polynomial {} and its derivative used",
                auxiliary.format_with("z")
            )?,
        }
    }
    Ok(())
}

/// The root counts and how they were obtained, the cross-check against the computed
/// roots, and the verdict.
fn verdict_text(o: &mut String, c: &Case) -> anyhow::Result<()> {
    let s = &c.stability;
    let count = |c: Option<usize>| c.map_or("undecided".to_string(), |n| n.to_string());
    writeln!(
        o,
        "  roots: {} in the right half-plane, {} on the imaginary axis (counted by {})",
        count(s.rhp_roots),
        count(s.imag_roots),
        match s.method {
            pumpgrind::stability::CountMethod::Float =>
                "the Routh array, certified against rounding",
            pumpgrind::stability::CountMethod::Exact =>
                "exact integer arithmetic on the coefficients",
            pumpgrind::stability::CountMethod::Undecided => "nothing: undecided",
        }
    )?;
    if let Some(k) = &c.check {
        writeln!(
            o,
            "  cross-check with the computed roots: {} right, {} left, {} within {:e}·|s| of the axis: {}",
            k.rhp,
            k.lhp,
            k.near_axis,
            pumpgrind::stability::ROOT_AXIS_REL,
            if k.agrees {
                "consistent with the counts"
            } else {
                "DISAGREES with the counts (the counts are exact for the coefficients as given; the roots are not)"
            }
        )?;
    }
    writeln!(
        o,
        "  verdict: {} — {}",
        s.verdict.name().to_uppercase(),
        s.reason()
    )?;
    Ok(())
}

/// The margins of a cylinder's loop: why none exist when b0 ≤ 0, else the position
/// loop's closed forms or the force loop's unconditional stability.
fn margins_text(
    o: &mut String,
    plant: &Plant,
    l: Loop,
    m: &Margins,
    verdict: Verdict,
) -> anyhow::Result<()> {
    writeln!(o, "  margins ({} loop, unity feedback):", l.name())?;
    let fnow = plant.a2 / (plant.v1 * plant.v2);
    if plant.b0 <= 0.0 {
        return no_margins_text(o, plant.b0);
    }
    match l {
        Loop::Position => position_margins_text(o, m, fnow, verdict)?,
        Loop::Force(Contact::SpringDamper) => contact_margins_text(o, plant, m, fnow)?,
        Loop::Force(Contact::None) => {
            writeln!(
                o,
                "    1 + K·F/U ∝ (M·s² + f·s + K_p)·(V1·V2·s + K·b0): stable for every K > 0 while f > 0 (f = {} N·s/m)",
                sci(fnow)
            )?;
            writeln!(o, "    f_min = 0 (any f > 0), K_crit: none (every K > 0)")?;
        }
    }
    Ok(())
}

/// The force loop through the contact: the Routh condition c2·c1 > c3·c0 of its cubic
/// (`loops::contact_margins`) as f_min and K_crit.
fn contact_margins_text(
    o: &mut String,
    plant: &Plant,
    m: &Margins,
    fnow: f64,
) -> anyhow::Result<()> {
    let c = &plant.contact;
    writeln!(
        o,
        "    1 + K·K_s·F_c/U ∝ M·V1V2·s³ + (f + Ce)·V1V2·s² + ((K_p + Ke)·V1V2 + K·K_s·b0·Ce)·s + K·K_s·b0·Ke (Ke = {} N/m, Ce = {} N·s/m, K_s = {} V/N)",
        sci(c.stiffness),
        sci(c.damping),
        sci(c.sensor_gain)
    )?;
    writeln!(
        o,
        "    f_min  = max(0, K_s·b0·M·Ke/((K_p + Ke)·V1V2 + K_s·b0·Ce) − Ce) = {} N·s/m; f = {} N·s/m",
        num_text(m.f_min),
        sci(fnow)
    )?;
    if m.k_crit.is_finite() {
        writeln!(
            o,
            "    K_crit = (f + Ce)·(K_p + Ke)·V1V2/(K_s·b0·(M·Ke − (f + Ce)·Ce)) = {}   crossing at ω = {} rad/s",
            num_text(m.k_crit),
            opt_sci(m.w_crit)
        )?;
    } else {
        writeln!(
            o,
            "    K_crit: none (M·Ke ≤ (f + Ce)·Ce: every K > 0 is stable)"
        )?;
    }
    Ok(())
}

/// Why f_min and K_crit have no finite value when b0 ≤ 0 (instead of printing "= inf").
fn no_margins_text(o: &mut String, b0: f64) -> anyhow::Result<()> {
    writeln!(
        o,
        "    b0 = {} {}: the constant term of the characteristic polynomial is K·b0, so no K > 0 and no damping f stabilise this loop{}",
        sci(b0),
        if b0 < 0.0 {
            "< 0: the valve gain is reversed (opening the valve drives the force the wrong way)"
        } else {
            "= 0: the valve has no effect on the force"
        },
        if b0 < 0.0 {
            "; a negative gain K < 0 is needed"
        } else {
            ""
        }
    )?;
    Ok(())
}

/// The position loop's f_min and K_crit closed forms, compared with the damping f now
/// and with the Routh verdict.
fn position_margins_text(
    o: &mut String,
    m: &Margins,
    fnow: f64,
    verdict: Verdict,
) -> anyhow::Result<()> {
    let closed_form_stable = fnow > m.f_min;
    writeln!(
        o,
        "    f_min  = M·b0/(K_p·V1·V2) = {} N·s/m; f = {} N·s/m {} f_min: {} by the closed form{}",
        num_text(m.f_min),
        sci(fnow),
        if closed_form_stable { ">" } else { "≤" },
        if closed_form_stable {
            "stable"
        } else {
            "not stable"
        },
        match (closed_form_stable, verdict) {
            (true, Verdict::Stable) | (false, Verdict::Unstable | Verdict::Marginal) => "",
            _ => " (the Routh verdict differs: f is at the boundary within rounding)",
        }
    )?;
    writeln!(
        o,
        "    K_crit = a1·a2/(a3·b0)     = {}   crossing at ω = √(a1/a3) = {} rad/s",
        num_text(m.k_crit),
        opt_sci(m.w_crit)
    )?;
    Ok(())
}

/// The steady state (Eq. 31–42): error constants and the final-value errors, or why the
/// final-value theorem does not apply.
fn steady_text(o: &mut String, e: &SteadyState, amplitude: f64) -> anyhow::Result<()> {
    writeln!(
        o,
        "  steady state (Eq. 31–42, unity feedback, amplitude {amplitude}):"
    )?;
    writeln!(
        o,
        "    type {}, K_p = {}, K_v = {}, K_a = {}",
        e.constants.system_type,
        num_text(e.constants.kp),
        num_text(e.constants.kv),
        num_text(e.constants.ka)
    )?;
    if e.step.is_some() {
        writeln!(
            o,
            "    e_ss: step {}, ramp {}, parabola {}   (final-value theorem with its factor s, erratum 10)",
            opt_sci(e.step),
            opt_sci(e.ramp),
            opt_sci(e.parabola)
        )?;
    } else {
        writeln!(
            o,
            "    e_ss: the final-value theorem does not apply: the closed loop is {}",
            e.closed_loop.name()
        )?;
    }
    Ok(())
}

fn summary_table(cases: &[Case], amplitude: f64) -> anyhow::Result<String> {
    let mut o = String::new();
    let first = cases.first().and_then(|c| c.cylinder.as_ref());
    let (l, v) = first.map_or(("position", "paper"), |(p, l, _)| {
        (l.name(), p.variant.name())
    });
    writeln!(
        o,
        "Hurwitz stability of the closed {l} loop (unity feedback), variant {v}; minors of the normalised polynomial"
    )?;
    writeln!(
        o,
        "{:>5} {:>4} {:>5}  {:>10} {:>10} {:>10}  {:<9} {:>10} {:>10} {:>10}  {:>9}  characteristic polynomial",
        "D mm",
        "d mm",
        "L mm",
        "Δ1",
        "Δ2",
        "Δ3",
        "verdict",
        "f_min",
        "K_crit",
        "ω_crit",
        "e_ss step"
    )?;
    for c in cases {
        let Some((plant, _, m)) = &c.cylinder else {
            continue;
        };
        let s = &c.stability;
        let cy = plant.cylinder;
        let minor = |k: usize| {
            s.minors_split
                .get(k)
                .map_or("—".to_string(), |&x| minor_text(x))
        };
        let step = c.steady.as_ref().and_then(|e| e.step);
        writeln!(
            o,
            "{:>5} {:>4} {:>5}  {:>10} {:>10} {:>10}  {:<9} {:>10} {:>10} {:>10}  {:>9}  {}",
            mm(cy.bore()),
            mm(cy.rod()),
            mm(cy.stroke()),
            minor(0),
            minor(1),
            minor(2),
            s.verdict.name(),
            num_text(m.f_min),
            num_text(m.k_crit),
            opt_sci(m.w_crit),
            opt_sci(step),
            s.characteristic
        )?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "f_min in N·s/m (the loop needs f > f_min), K_crit = largest proportional gain before instability, ω_crit in rad/s,"
    )?;
    writeln!(
        o,
        "e_ss for a step of amplitude {amplitude} by the final-value theorem (n/a: closed loop not stable). Details: --bore B --stroke L."
    )?;
    Ok(o)
}
