//! `pumpgrind hurwitz`: Hurwitz minors, Routh array, margins and steady-state errors of the
//! cylinders' loops (Section 5), or of any polynomial or open loop.

use std::fmt::Write as _;

use pumpgrind::pneumatic::loops::{Contact, Loop, Margins};
use pumpgrind::stability::{RouthSpecial, Stability, SteadyState, Verdict};
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::hurwitz::{HurwitzCase, HurwitzStudy, Subject, hurwitz, minor_text};
use pumpgrind::{Plant, pneumatic};

use super::cli::HurwitzArgs;
use super::fmt::{mm, sci};
use super::{InputError, cylinder, loop_kind, operating, polyarg, render, variant};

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
        return output(a, &hurwitz(Subject::Polynomial(&p), a.amplitude)?, false);
    }
    if let (Some(n), Some(d)) = (&a.num, &a.den) {
        let g = polyarg::open_loop(n, d)?;
        return output(a, &hurwitz(Subject::OpenLoop(&g), a.amplitude)?, false);
    }
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let l = loop_kind(a.loop_, &a.model);
    let cylinders = match cylinder(&a.cyl, &set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(&set)?,
    };
    let all = cylinders.len() > 1 || a.cyl.bore.is_none();
    let plants = cylinders
        .into_iter()
        .map(|c| CylinderPlant::build_at(&set, &params, c, v, op, "--load"))
        .collect::<pumpgrind::Result<Vec<_>>>()?;
    output(
        a,
        &hurwitz(Subject::Cylinders(&plants, l), a.amplitude)?,
        all,
    )
}

/// The study as text or JSON; an undecided verdict is a computation not completed on valid
/// input: the output in full, and exit 1 (docs/cli.md, exit codes), in text and JSON alike.
fn output(a: &HurwitzArgs, study: &HurwitzStudy, table: bool) -> anyhow::Result<String> {
    let out = if a.common.json {
        render::json(study)?
    } else if table {
        summary_table(study.cases(), a.amplitude)?
    } else {
        let mut o = String::new();
        for c in study.cases() {
            detail(&mut o, c, a.amplitude)?;
        }
        o
    };
    let undecided: Vec<&str> = study
        .cases()
        .iter()
        .filter(|c| c.stability.verdict == Verdict::Undecided)
        .map(|c| c.label.as_str())
        .collect();
    if undecided.is_empty() {
        return Ok(out);
    }
    Err(super::Unmet {
        output: out,
        summary: format!(
            "a decided stability verdict: undecided for {} of {} (floating point could not decide the root counts and the exact count is over its cost bound): {}",
            undecided.len(),
            study.cases().len(),
            undecided.join("; ")
        ),
    }
    .into())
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
fn detail(o: &mut String, c: &HurwitzCase, amplitude: f64) -> anyhow::Result<()> {
    let s = &c.stability;
    writeln!(o, "{}", c.label)?;
    writeln!(o, "  characteristic polynomial: {}", s.characteristic)?;
    normalised_text(o, s)?;
    hurwitz_text(o, s)?;
    routh_text(o, s)?;
    verdict_text(o, c)?;
    if let Some(k) = &c.cylinder {
        margins_text(o, &k.plant.plant, k.loop_, &k.margins, s.verdict)?;
    }
    if let Some(e) = &c.steady_state {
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
        writeln!(o, "    [{} ]", cells.join(" "))?;
    }
    for (k, (d, r)) in s.minors_split.iter().zip(&s.relative_minors).enumerate() {
        if !d.is_computed() {
            let n = s.minors_split.len();
            let which = if k + 1 == n {
                format!("Δ{n}")
            } else {
                format!("Δ{} … Δ{n}", k + 1)
            };
            writeln!(
                o,
                "  {which}: not computable in floating point (the elimination leaves the f64 range; the root counts below decide)"
            )?;
            break;
        }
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
    // The power of the first row: the degree (the rows run down to z^0, or stop above the
    // row that overflowed, z^p: then there are degree − p of them).
    let top = match s.routh.overflow {
        Some(p) => s.routh.rows.len() + p,
        None => s.routh.rows.len().saturating_sub(1),
    };
    for (i, row) in s.routh.rows.iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|&x| format!("{:>12}", sci(x))).collect();
        writeln!(
            o,
            "    z^{:<2} |{}",
            top - i + s.zero_roots,
            cells.join(" ")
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
    if let Some(power) = s.routh.overflow {
        writeln!(
            o,
            "    row z^{power} leaves the floats (an entry beyond 1.8e308): the array stops above it, and the counts do not come from it"
        )?;
    }
    for (power, k) in &s.routh.scaled {
        writeln!(
            o,
            "    row z^{power} multiplied by 2^{k} to stay inside the floats (a positive factor changes no sign)"
        )?;
    }
    Ok(())
}

/// The root counts and how they were obtained, the cross-check against the computed
/// roots, and the verdict.
fn verdict_text(o: &mut String, c: &HurwitzCase) -> anyhow::Result<()> {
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
    if let Some(k) = &c.root_check {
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

fn summary_table(cases: &[HurwitzCase], amplitude: f64) -> anyhow::Result<String> {
    let mut o = String::new();
    let first = cases.first().and_then(|c| c.cylinder.as_ref());
    let (l, v) = first.map_or(("position", "paper"), |k| {
        (k.loop_.name(), k.plant.plant.variant.name())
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
        let Some(k) = &c.cylinder else {
            continue;
        };
        let (m, s, cy) = (&k.margins, &c.stability, k.plant.cylinder);
        let minor = |k: usize| {
            s.minors_split
                .get(k)
                .map_or("—".to_string(), |&x| minor_text(x))
        };
        let step = c.steady_state.as_ref().and_then(|e| e.step);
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
