//! The Hurwitz study (Eq. 28–42) of `pumpgrind hurwitz` and of Python's `pumpgrind.hurwitz`:
//! the Hurwitz minors, the Routh array, the root counts cross-checked against the roots, and
//! for loops the steady-state errors, of any polynomial, of any open loop closed with unity
//! feedback, or of the cylinders' loops with their closed-form margins. One typed result
//! ([`HurwitzStudy`]) whose serialisation is the `--json` contract (docs/json.md); the CLI
//! renders its text from the same fields.

use serde::{Serialize, Serializer};

use super::{CylinderPlant, Dimensions};
use crate::error::{Result, number};
use crate::num::Num;
use crate::pneumatic::loops::{self, Loop, Margins};
use crate::stability::{
    Reason, RootCheck, RouthSpecial, Split, Stability, SteadyState, Verdict, analyze, root_check,
    steady_state,
};
use crate::{Poly, Tf, Variant};

/// What is analysed.
#[derive(Debug, Clone, Copy)]
pub enum Subject<'a> {
    /// Any polynomial (its stability only, no steady state).
    Polynomial(&'a Poly),
    /// Any open loop G closed with unity feedback: 1 + G.
    OpenLoop(&'a Tf),
    /// Loop `Loop` of each cylinder, closed with unity feedback ([`loops::characteristic`]).
    Cylinders(&'a [CylinderPlant], Loop),
}

/// The study: one case for a polynomial or an open loop, one per cylinder otherwise
/// (serialised as the case itself, or as `{"cylinders": [cases]}`).
#[derive(Debug, Clone)]
pub enum HurwitzStudy {
    /// A polynomial or an open loop (boxed: a case is large, a list of cases is not).
    One(Box<HurwitzCase>),
    /// The cylinders' loops, in the order given.
    Cylinders(Vec<HurwitzCase>),
}

impl HurwitzStudy {
    /// The cases, in order.
    pub fn cases(&self) -> &[HurwitzCase] {
        match self {
            HurwitzStudy::One(c) => std::slice::from_ref(&**c),
            HurwitzStudy::Cylinders(cs) => cs,
        }
    }
}

/// One analysed polynomial.
#[derive(Debug, Clone)]
pub struct HurwitzCase {
    /// What it is the polynomial of: `polynomial`, `unity feedback of G = …`, or the loop,
    /// the cylinder and the variant.
    pub label: String,
    /// The Hurwitz and Routh analysis of the characteristic polynomial.
    pub stability: Stability,
    /// The counts cross-checked against the computed roots (`None` when the roots could not
    /// be computed).
    pub root_check: Option<RootCheck>,
    /// The steady state of a loop (Eq. 31–42) for inputs of amplitude [`Self::amplitude`];
    /// `None` for a bare polynomial.
    pub steady_state: Option<SteadyState>,
    /// The amplitude A of the step, ramp and parabola inputs.
    pub amplitude: f64,
    /// The cylinder's loop, for the cylinders' study.
    pub cylinder: Option<CylinderLoop>,
}

/// A cylinder's loop and its closed-form margins.
#[derive(Debug, Clone)]
pub struct CylinderLoop {
    /// The cylinder and its plant.
    pub plant: CylinderPlant,
    /// The loop closed.
    pub loop_: Loop,
    /// f_min, K_crit and ω_crit ([`loops::margins`]).
    pub margins: Margins,
}

/// The Hurwitz study of `subject`, with the steady-state errors of a loop for inputs of
/// amplitude `amplitude` (finite and non-zero: the caller's flag or argument checks it).
pub fn hurwitz(subject: Subject<'_>, amplitude: f64) -> Result<HurwitzStudy> {
    match subject {
        Subject::Polynomial(p) => Ok(HurwitzStudy::One(Box::new(case(
            "polynomial".into(),
            p,
            None,
            amplitude,
            None,
        )?))),
        Subject::OpenLoop(g) => {
            let one = Tf::one();
            let closed = super::closable(g)?;
            let chi = crate::stability::characteristic(&closed, &one);
            let steady = steady_state(&closed, &one, amplitude)?;
            let label = if closed == *g {
                format!("unity feedback of G = {g}")
            } else {
                format!(
                    "unity feedback of G = {g} (numerator and denominator divided by 4 first: den + num leaves f64)"
                )
            };
            Ok(HurwitzStudy::One(Box::new(case(
                label,
                &chi,
                Some(steady),
                amplitude,
                None,
            )?)))
        }
        Subject::Cylinders(plants, l) => plants
            .iter()
            .map(|c| {
                let p = &c.plant;
                let chi = loops::characteristic(p, l, 1.0);
                let steady = steady_state(l.open_loop(p), &Tf::one(), amplitude)?;
                let label = format!(
                    "{} loop, D = {} mm, d = {} mm, L = {} mm, variant {}",
                    l.name(),
                    number(c.dims.bore_mm),
                    number(c.dims.rod_mm),
                    number(c.dims.stroke_mm),
                    p.variant.name()
                );
                let cyl = CylinderLoop {
                    plant: c.clone(),
                    loop_: l,
                    margins: loops::margins(p, l),
                };
                case(label, &chi, Some(steady), amplitude, Some(cyl))
            })
            .collect::<Result<Vec<_>>>()
            .map(HurwitzStudy::Cylinders),
    }
}

fn case(
    label: String,
    chi: &Poly,
    steady_state: Option<SteadyState>,
    amplitude: f64,
    cylinder: Option<CylinderLoop>,
) -> Result<HurwitzCase> {
    let stability = analyze(chi)?;
    Ok(HurwitzCase {
        label,
        root_check: root_check(&stability).ok(),
        stability,
        steady_state,
        amplitude,
        cylinder,
    })
}

/// A Hurwitz minor as text, five significant digits (`2.1341e-3`), from its split form
/// beyond the f64 range (a degree-60 minor can exceed 1e308).
pub fn minor_text(m: Split) -> String {
    if !m.is_computed() {
        NOT_COMPUTABLE.to_string()
    } else if m.in_range() {
        format!("{:.4e}", m.value() + 0.0)
    } else {
        let (d, k) = m.decimal();
        format!("{d:.4}e{k}")
    }
}

/// How a minor (or its relative value) that floating point could not compute reads, in text
/// and JSON (`Split::NOT_COMPUTABLE`).
pub const NOT_COMPUTABLE: &str = "not computable";

/// Why the final-value theorem applies to a loop's steady state or does not.
pub fn final_value_theorem(e: &SteadyState) -> String {
    if e.step.is_some() {
        "applies: closed loop stable".to_string()
    } else {
        format!(
            "does not apply: the closed loop is {}",
            e.closed_loop.name()
        )
    }
}

impl Serialize for HurwitzStudy {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Cylinders<'a> {
            cylinders: &'a [HurwitzCase],
        }
        match self {
            HurwitzStudy::One(c) => c.serialize(s),
            HurwitzStudy::Cylinders(cs) => Cylinders { cylinders: cs }.serialize(s),
        }
    }
}

impl Serialize for HurwitzCase {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        Shown::of(self).serialize(s)
    }
}

/// One case as `hurwitz --json` prints it (docs/json.md).
#[derive(Serialize)]
struct Shown<'a> {
    label: &'a str,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    cylinder: Option<CylinderShown>,
    #[serde(serialize_with = "crate::num::poly")]
    characteristic: &'a Poly,
    #[serde(serialize_with = "crate::num::poly")]
    normalized: &'a Poly,
    scaling: Scaling,
    #[serde(serialize_with = "rows")]
    hurwitz_matrix: &'a [Vec<f64>],
    #[serde(serialize_with = "minors")]
    minors: &'a [Split],
    #[serde(serialize_with = "relative_minors")]
    relative_minors: &'a [f64],
    stable: bool,
    marginal: bool,
    verdict: &'static str,
    #[serde(serialize_with = "crate::num::display")]
    reason: Reason,
    #[serde(serialize_with = "count")]
    rhp_roots: Option<usize>,
    #[serde(serialize_with = "count")]
    imag_roots: Option<usize>,
    count_method: &'static str,
    root_check: Option<RootCheckShown>,
    #[serde(serialize_with = "rows")]
    routh: &'a [Vec<f64>],
    routh_special: Vec<Special<'a>>,
    routh_scaled: Vec<ScaledRow>,
    routh_overflow: Option<usize>,
    steady_state: Option<SteadyShown>,
}

/// A Routh row multiplied by 2^log2_factor to stay inside the floats.
#[derive(Serialize)]
struct ScaledRow {
    power: usize,
    log2_factor: i32,
}

/// The keys a cylinder's loop adds to its case.
#[derive(Serialize)]
struct CylinderShown {
    #[serde(flatten)]
    dims: Dimensions,
    #[serde(rename = "loop")]
    loop_: &'static str,
    variant: Variant,
    #[serde(serialize_with = "crate::num::f64")]
    f_min: f64,
    #[serde(serialize_with = "crate::num::f64")]
    k_crit: f64,
    #[serde(serialize_with = "crate::num::opt_f64")]
    w_crit: Option<f64>,
}

#[derive(Serialize)]
struct Scaling {
    #[serde(serialize_with = "crate::num::f64")]
    alpha: f64,
    exponent: i64,
    #[serde(serialize_with = "crate::num::f64")]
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
        #[serde(serialize_with = "crate::num::f64")]
        epsilon: f64,
    },
    ZeroRow {
        power: usize,
        #[serde(serialize_with = "crate::num::poly")]
        auxiliary: &'a Poly,
    },
}

#[derive(Serialize)]
struct SteadyShown {
    #[serde(rename = "type")]
    system_type: usize,
    #[serde(serialize_with = "crate::num::f64")]
    kp: f64,
    #[serde(serialize_with = "crate::num::f64")]
    kv: f64,
    #[serde(serialize_with = "crate::num::f64")]
    ka: f64,
    #[serde(serialize_with = "crate::num::f64")]
    amplitude: f64,
    #[serde(serialize_with = "crate::num::opt_f64")]
    step: Option<f64>,
    #[serde(serialize_with = "crate::num::opt_f64")]
    ramp: Option<f64>,
    #[serde(serialize_with = "crate::num::opt_f64")]
    parabola: Option<f64>,
    final_value_theorem: String,
}

impl<'a> Shown<'a> {
    fn of(c: &'a HurwitzCase) -> Shown<'a> {
        let s = &c.stability;
        Shown {
            label: &c.label,
            cylinder: c.cylinder.as_ref().map(|k| CylinderShown {
                dims: k.plant.dims,
                loop_: k.loop_.name(),
                variant: k.plant.plant.variant,
                f_min: k.margins.f_min,
                k_crit: k.margins.k_crit,
                w_crit: k.margins.w_crit,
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
            root_check: c.root_check.map(|k| RootCheckShown {
                rhp: k.rhp,
                lhp: k.lhp,
                near_axis: k.near_axis,
                agrees: k.agrees,
            }),
            routh: &s.routh.rows,
            routh_special: s.routh.specials.iter().map(Special::of).collect(),
            routh_scaled: s
                .routh
                .scaled
                .iter()
                .map(|&(power, log2_factor)| ScaledRow { power, log2_factor })
                .collect(),
            routh_overflow: s.routh.overflow,
            steady_state: c.steady_state.as_ref().map(|e| SteadyShown {
                system_type: e.constants.system_type,
                kp: e.constants.kp,
                kv: e.constants.kv,
                ka: e.constants.ka,
                amplitude: c.amplitude,
                step: e.step,
                ramp: e.ramp,
                parabola: e.parabola,
                final_value_theorem: final_value_theorem(e),
            }),
        }
    }
}

impl<'a> Special<'a> {
    fn of(sp: &'a RouthSpecial) -> Special<'a> {
        match sp {
            RouthSpecial::Epsilon { power, epsilon } => Special::Epsilon {
                power: *power,
                epsilon: *epsilon,
            },
            RouthSpecial::ZeroRow { power, auxiliary } => Special::ZeroRow {
                power: *power,
                auxiliary,
            },
        }
    }
}

/// Rows of numbers (the Hurwitz matrix, the Routh array).
fn rows<S: Serializer>(rows: &[Vec<f64>], s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_seq(
        rows.iter()
            .map(|r| r.iter().map(|&x| Num(x)).collect::<Vec<_>>()),
    )
}

/// A root count, or `"undecided"`.
fn count<S: Serializer>(c: &Option<usize>, s: S) -> std::result::Result<S::Ok, S::Error> {
    match c {
        Some(n) => s.serialize_u64(*n as u64),
        None => s.serialize_str("undecided"),
    }
}

/// The Hurwitz minors: a number in the f64 range, else its decimal text (documented in
/// docs/json.md), never inf or 0 for a minor that is neither.
fn minors<S: Serializer>(ms: &[Split], s: S) -> std::result::Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    #[serde(untagged)]
    enum Minor {
        Number(Num),
        Text(String),
    }
    s.collect_seq(ms.iter().map(|&m| {
        if m.is_computed() && m.in_range() {
            Minor::Number(Num(m.value()))
        } else {
            Minor::Text(minor_text(m))
        }
    }))
}

/// Δk/scale: a number, or [`NOT_COMPUTABLE`] where the minor is (NaN, never printed).
fn relative_minors<S: Serializer>(rs: &[f64], s: S) -> std::result::Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    #[serde(untagged)]
    enum Relative {
        Number(Num),
        Text(&'static str),
    }
    s.collect_seq(rs.iter().map(|&r| {
        if r.is_nan() {
            Relative::Text(NOT_COMPUTABLE)
        } else {
            Relative::Number(Num(r))
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cylinder, Params};

    fn poly(c: &[f64]) -> Poly {
        Poly::from_descending(c).unwrap()
    }

    #[test]
    fn a_polynomial_has_no_steady_state_and_a_loop_has_one() {
        // s² + 2s + 3: Δ1 = 2, Δ2 = 2·3 = 6 (normalised: scaling keeps the signs), stable.
        let HurwitzStudy::One(c) =
            hurwitz(Subject::Polynomial(&poly(&[1.0, 2.0, 3.0])), 1.0).unwrap()
        else {
            panic!("one case expected")
        };
        assert_eq!(c.label, "polynomial");
        assert!(c.steady_state.is_none() && c.cylinder.is_none());
        assert_eq!(c.stability.verdict, Verdict::Stable);
        // G = 4/(s² + 2s): 1 + G ∝ s² + 2s + 4, type 1, K_v = lim s·G = 4/2 = 2, so the ramp
        // error of amplitude 3 is 3/2 and the step error 0.
        let g = Tf::new(poly(&[4.0]), poly(&[1.0, 2.0, 0.0])).unwrap();
        let st = hurwitz(Subject::OpenLoop(&g), 3.0).unwrap();
        let c = &st.cases()[0];
        assert_eq!(c.stability.characteristic.descending(), [1.0, 2.0, 4.0]);
        let e = c.steady_state.as_ref().unwrap();
        assert_eq!(e.constants.system_type, 1);
        assert!((e.constants.kv - 2.0).abs() < 1e-12);
        assert!((e.ramp.unwrap() - 1.5).abs() < 1e-12);
        assert_eq!(e.step, Some(0.0));
        let j = serde_json::to_value(&st).unwrap();
        assert_eq!(j["steady_state"]["amplitude"], 3.0);
        assert_eq!(j["root_check"]["lhp"], 2);
        assert_eq!(j["minors"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn cylinders_carry_their_margins_and_serialise_as_a_list() {
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let p = CylinderPlant::build(&Params::defaults().unwrap(), c, Variant::Paper).unwrap();
        let st = hurwitz(
            Subject::Cylinders(std::slice::from_ref(&p), Loop::Position),
            1.0,
        )
        .unwrap();
        let case = &st.cases()[0];
        assert_eq!(
            case.label,
            "position loop, D = 80 mm, d = 25 mm, L = 100 mm, variant paper"
        );
        let m = loops::margins(&p.plant, Loop::Position);
        let j = serde_json::to_value(&st).unwrap();
        let row = &j["cylinders"][0];
        assert_eq!(row["bore_mm"], 80.0);
        assert_eq!(row["loop"], "position");
        assert_eq!(row["k_crit"], m.k_crit);
        // Eq. 24's closed loop: a3·s³ + a2·s² + a1·s + b0.
        let pl = &p.plant;
        let want = [pl.a3, pl.a2, pl.a1, pl.b0];
        for (got, w) in row["characteristic"].as_array().unwrap().iter().zip(want) {
            let g = got.as_f64().unwrap();
            assert!((g - w).abs() <= 1e-12 * w.abs(), "{g} vs {w}");
        }
    }

    #[test]
    fn minors_beyond_the_f64_range_read_from_their_split_form() {
        assert_eq!(minor_text(Split { m: 0.5, e: 2 }), "2.0000e0");
        let big = Split { m: 0.5, e: 2000 };
        assert!(!big.in_range());
        // 0.5·2^2000 = 2^1999 = 10^(1999·log10 2) = 10^601.7589… = 5.74065…e601.
        assert_eq!(minor_text(big), "5.7407e601");
    }
}
