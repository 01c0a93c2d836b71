//! `pumpgrind hurwitz`: Hurwitz minors, Routh array, margins and steady-state errors of the
//! cylinders' loops (Section 5), or of any polynomial or open loop.

use std::fmt::Write as _;

use pumpgrind::pneumatic::loops::{self, Loop, Margins};
use pumpgrind::stability::{
    RootCheck, RouthSpecial, Split, Stability, SteadyState, Verdict, analyze, root_check,
    steady_state,
};
use pumpgrind::{Plant, Poly, Tf, pneumatic};
use serde_json::{Map, Value, json};

use super::cli::HurwitzArgs;
use super::fmt::{mm, sci};
use super::{InputError, cylinder, json, loop_kind, params_file, polyarg, variant};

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
    let (set, params) = params_file::load(a.common.params.as_deref())?;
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
    let l = loop_kind(a.loop_);
    let cylinders = match cylinder(&a.cyl, &set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(&set)?,
    };
    let all = cylinders.len() > 1 || a.cyl.bore.is_none();
    let mut cases = Vec::with_capacity(cylinders.len());
    for c in cylinders {
        let plant = Plant::build(&params, c, v)?;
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
        let list: Vec<Value> = cases.iter().map(|c| case_json(c, a.amplitude)).collect();
        return if cases.iter().any(|c| c.cylinder.is_some()) {
            json::to_string(&json!({ "cylinders": list }))
        } else {
            json::to_string(&list[0])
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

fn poly_json(p: &Poly) -> Value {
    json::poly(p)
}

fn case_json(c: &Case, amplitude: f64) -> Value {
    let s = &c.stability;
    let mut m = Map::new();
    m.insert("label".into(), json!(c.label));
    if let Some((plant, l, mg)) = &c.cylinder {
        let cy = plant.cylinder;
        m.insert("bore_mm".into(), json::num(mm(cy.bore())));
        m.insert("rod_mm".into(), json::num(mm(cy.rod())));
        m.insert("stroke_mm".into(), json::num(mm(cy.stroke())));
        m.insert("loop".into(), json!(l.name()));
        m.insert("variant".into(), json!(plant.variant.name()));
        m.insert("f_min".into(), json::num(mg.f_min));
        m.insert("k_crit".into(), json::num(mg.k_crit));
        m.insert("w_crit".into(), mg.w_crit.map_or(Value::Null, json::num));
    }
    m.insert("characteristic".into(), poly_json(&s.characteristic));
    m.insert("normalized".into(), poly_json(&s.normalization.poly));
    m.insert(
        "scaling".into(),
        json!({
            "alpha": json::num(s.normalization.alpha),
            "exponent": s.normalization.exponent,
            "leading": json::num(s.normalization.leading),
            "note": "normalized(z) = characteristic(alpha·z) / (leading·alpha^n); matrix, minors and Routh array are of the normalized polynomial",
        }),
    );
    let matrix: Vec<Value> = s
        .hurwitz_matrix
        .iter()
        .map(|r| Value::Array(r.iter().map(|&x| json::num(x)).collect()))
        .collect();
    m.insert("hurwitz_matrix".into(), Value::Array(matrix));
    m.insert(
        "minors".into(),
        Value::Array(s.minors_split.iter().map(|&x| minor_json(x)).collect()),
    );
    m.insert(
        "relative_minors".into(),
        Value::Array(s.relative_minors.iter().map(|&x| json::num(x)).collect()),
    );
    m.insert("stable".into(), json!(s.verdict == Verdict::Stable));
    m.insert("marginal".into(), json!(s.verdict == Verdict::Marginal));
    m.insert("verdict".into(), json!(s.verdict.name()));
    m.insert("reason".into(), json!(s.reason()));
    let count = |c: Option<usize>| c.map_or(json!("undecided"), |n| json!(n));
    m.insert("rhp_roots".into(), count(s.rhp_roots));
    m.insert("imag_roots".into(), count(s.imag_roots));
    m.insert("count_method".into(), json!(s.method.name()));
    m.insert(
        "root_check".into(),
        c.check.map_or(
            Value::Null,
            |k| json!({"rhp": k.rhp, "lhp": k.lhp, "near_axis": k.near_axis, "agrees": k.agrees}),
        ),
    );
    let routh: Vec<Value> = s
        .routh
        .rows
        .iter()
        .map(|r| Value::Array(r.iter().map(|&x| json::num(x)).collect()))
        .collect();
    m.insert("routh".into(), Value::Array(routh));
    let specials: Vec<Value> = s
        .routh
        .specials
        .iter()
        .map(|sp| match sp {
            RouthSpecial::Epsilon { power, epsilon } => {
                json!({"kind": "epsilon", "power": power, "epsilon": json::num(*epsilon)})
            }
            RouthSpecial::ZeroRow { power, auxiliary } => {
                json!({"kind": "zero_row", "power": power, "auxiliary": poly_json(auxiliary)})
            }
        })
        .collect();
    m.insert("routh_special".into(), Value::Array(specials));
    m.insert(
        "steady_state".into(),
        c.steady
            .as_ref()
            .map_or(Value::Null, |e| steady_json(e, amplitude)),
    );
    Value::Object(m)
}

fn steady_json(e: &SteadyState, amplitude: f64) -> Value {
    let opt = |x: Option<f64>| x.map_or(Value::Null, json::num);
    let fvt = if e.step.is_some() {
        "applies: closed loop stable".to_string()
    } else {
        format!(
            "does not apply: the closed loop is {}",
            e.closed_loop.name()
        )
    };
    json!({
        "type": e.constants.system_type,
        "kp": json::num(e.constants.kp),
        "kv": json::num(e.constants.kv),
        "ka": json::num(e.constants.ka),
        "amplitude": json::num(amplitude),
        "step": opt(e.step),
        "ramp": opt(e.ramp),
        "parabola": opt(e.parabola),
        "final_value_theorem": fvt,
    })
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

/// A Hurwitz minor in JSON: a number in the f64 range, else its decimal text (documented in
/// docs/json.md), never inf or 0 for a minor that is neither.
fn minor_json(m: Split) -> Value {
    if m.in_range() {
        json::num(m.value())
    } else {
        json!(minor_text(m))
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

fn detail(o: &mut String, c: &Case, amplitude: f64) -> anyhow::Result<()> {
    let s = &c.stability;
    let nz = &s.normalization;
    writeln!(o, "{}", c.label)?;
    writeln!(o, "  characteristic polynomial: {}", s.characteristic)?;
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
    if let Some((plant, l, m)) = &c.cylinder {
        writeln!(o, "  margins ({} loop, unity feedback):", l.name())?;
        let fnow = plant.a2 / (plant.cylinder.v1() * plant.cylinder.v2());
        if plant.b0 <= 0.0 {
            // f_min and K_crit have no finite value: say why instead of printing "= inf".
            writeln!(
                o,
                "    b0 = {} {}: the constant term of the characteristic polynomial is K·b0, so no K > 0 and no damping f stabilise this loop{}",
                sci(plant.b0),
                if plant.b0 < 0.0 {
                    "< 0: the valve gain is reversed (opening the valve drives the force the wrong way)"
                } else {
                    "= 0: the valve has no effect on the force"
                },
                if plant.b0 < 0.0 {
                    "; a negative gain K < 0 is needed"
                } else {
                    ""
                }
            )?;
        } else {
            match l {
                Loop::Position => {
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
                        match (closed_form_stable, s.verdict) {
                            (true, Verdict::Stable)
                            | (false, Verdict::Unstable | Verdict::Marginal) => "",
                            _ =>
                                " (the Routh verdict differs: f is at the boundary within rounding)",
                        }
                    )?;
                    writeln!(
                        o,
                        "    K_crit = a1·a2/(a3·b0)     = {}   crossing at ω = √(a1/a3) = {} rad/s",
                        num_text(m.k_crit),
                        opt_sci(m.w_crit)
                    )?;
                }
                Loop::Force => {
                    writeln!(
                        o,
                        "    1 + K·F/U ∝ (M·s² + f·s + K_p)·(V1·V2·s + K·b0): stable for every K > 0 while f > 0 (f = {} N·s/m)",
                        sci(fnow)
                    )?;
                    writeln!(o, "    f_min = 0 (any f > 0), K_crit: none (every K > 0)")?;
                }
            }
        }
    }
    if let Some(e) = &c.steady {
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
    }
    writeln!(o)?;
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
