//! The linear plant (Eq. 19–27), composed from the blocks of Eq. 20–23 with the transfer
//! function algebra, so that the cancellations of the composition are found by `minreal` and
//! reported rather than typed in.
//!
//! Blocks (Laplace domain, deviations about the balance point):
//! - Eq. 20–22: P1/U = R·T0·k·K1/(V1·s) and P2/U = ±R·T0·k·K3/(V2·s)
//!   (`+` as printed, `Variant::Paper`; `−` physically, `Variant::Corrected`, erratum 6);
//! - Eq. 23: F_p = A1·P1 − A2·P2 drives Y = (F_p − F_L)/(M·s² + f·s + K_p).

use serde::Serialize;

use super::Cylinder;
use super::contact::{self, ContactForce};
use super::params::Params;
use super::valve::{Linearization, linearize};
use crate::C64;
use crate::error::{Error, Param, Result};
use crate::poly::Poly;
use crate::tf::{MINREAL_REL_TOL, Tf};

/// Which reading of the paper's equations the plant follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// The equations as printed (default; the fitted valve gain K_u is calibrated for it).
    #[default]
    Paper,
    /// Errata 6 and 7 (docs/paper.md) applied: the sign of the K3 term in b0 and the asymmetric
    /// air-spring stiffness; and the chambers' dead volumes in V1, V2. This is exactly the
    /// linearisation of the nonlinear plant (`super::nonlinear`) at mid-stroke for u → 0⁺
    /// (tests/nonlinear_linearisation.rs).
    Corrected,
}

impl Variant {
    /// Lower-case name, as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Corrected => "corrected",
        }
    }

    /// The deviations from the printed paper that are in force for this variant: the errata
    /// every variant applies, then the two that only [`Variant::Corrected`] applies (or, for
    /// [`Variant::Paper`], the statement that they are not applied).
    pub fn deviations(self) -> Vec<Deviation> {
        use Erratum::*;
        let mut d: Vec<Deviation> = [
            FlowIndex,
            FlowFunction,
            ValveGains,
            AreaGradient,
            LinearFlow,
        ]
        .into_iter()
        .map(Deviation::Applied)
        .collect();
        match self {
            Variant::Paper => d.push(Deviation::NotApplied {
                variant: self,
                errata: [B0Sign, AirSpring],
            }),
            Variant::Corrected => {
                d.push(Deviation::Applied(B0Sign));
                d.push(Deviation::Applied(AirSpring));
                d.push(Deviation::DeadVolume);
            }
        }
        d
    }

    /// The formula of b0 for this variant, as printed in reports.
    pub fn b0_formula(self) -> &'static str {
        match self {
            Variant::Paper => "b0 = R·T0·k·(K1·A1·V2 − K3·A2·V1)",
            Variant::Corrected => "b0 = R·T0·k·(K1·A1·V2 + K3·A2·V1)",
        }
    }

    /// The formula of the air-spring stiffness K_p for this variant.
    pub fn air_spring_formula(self) -> &'static str {
        match self {
            Variant::Paper => "K_p = 4·k·P10·A1/L",
            Variant::Corrected => "K_p = n·(P10·A1²/V1 + P20·A2²/V2)",
        }
    }
}

/// An erratum of the printed paper that the model corrects (docs/paper.md, "Errata"), by
/// its number there. `Display` gives the number and the correction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Erratum {
    /// 1: Eq. 10's second line uses q_m2.
    FlowIndex,
    /// 2: Φ of Eq. 12 with the square root over the whole bracket.
    FlowFunction,
    /// 3: K1, K3 use Eq. 12's √(k/(k−1)).
    ValveGains,
    /// 4: the valve area gradient uses the spool diameter.
    AreaGradient,
    /// 6: the sign of the K3 term in b0 (Eq. 24).
    B0Sign,
    /// 7: the asymmetric air-spring stiffness K_p.
    AirSpring,
    /// 8: K2 = K4 = 0 (flow proportional to u).
    LinearFlow,
    /// 5: several names for one quantity, and one name for two.
    Names,
    /// 9: Eq. 27 cancels exactly to an integrator.
    ForceCancels,
    /// 10: the final-value theorem keeps its factor s.
    FinalValue,
    /// 11: Fig. 9(b)'s caption names the wrong cylinder.
    Fig9Caption,
    /// 12: the paper's controllers are proportional in effect.
    Proportional,
}

impl Erratum {
    /// The errata that change how the paper is read, not an equation of the linear model:
    /// in force for every variant, listed by the report beside [`Variant::deviations`].
    pub const READINGS: [Erratum; 5] = [
        Erratum::Names,
        Erratum::ForceCancels,
        Erratum::FinalValue,
        Erratum::Fig9Caption,
        Erratum::Proportional,
    ];
}

impl Erratum {
    /// Its number in docs/paper.md.
    pub fn number(self) -> u8 {
        match self {
            Erratum::FlowIndex => 1,
            Erratum::FlowFunction => 2,
            Erratum::ValveGains => 3,
            Erratum::AreaGradient => 4,
            Erratum::B0Sign => 6,
            Erratum::AirSpring => 7,
            Erratum::LinearFlow => 8,
            Erratum::Names => 5,
            Erratum::ForceCancels => 9,
            Erratum::FinalValue => 10,
            Erratum::Fig9Caption => 11,
            Erratum::Proportional => 12,
        }
    }

    /// What the model does instead of the printed equation.
    pub fn correction(self) -> &'static str {
        match self {
            Erratum::FlowIndex => "Eq. 10 second line uses q_m2 (printed q_m1)",
            Erratum::FlowFunction => {
                "Φ of Eq. 12 with the square root over the whole bracket (continuous at the critical ratio), critical ratio computed from k"
            }
            Erratum::ValveGains => {
                "K1, K3 use Eq. 12's √(k/(k−1)), not the √(k/RT) printed under Eq. 18"
            }
            Erratum::AreaGradient => {
                "valve area gradient ω = π·d_v uses the spool diameter, not the bore"
            }
            Erratum::B0Sign => "P2/U = −R·T0·k·K3/(V2·s), so b0 = R·T0·k·(K1·A1·V2 + K3·A2·V1)",
            Erratum::AirSpring => {
                "K_p = n·(P10·A1²/V1 + P20·A2²/V2) (asymmetric air spring; n = k unless polytropic_index is set)"
            }
            Erratum::LinearFlow => "K2 = K4 = 0 (flow proportional to u); all damping is f",
            Erratum::Names => {
                "P_p = P_s, P_k = P_a, T = T0; the air-spring K_p and the proportional gain Kp are kept apart"
            }
            Erratum::ForceCancels => {
                "Eq. 27 cancels exactly, F/U = b0/(V1·V2·s); the paper's force transients need a contact model the paper does not give"
            }
            Erratum::FinalValue => {
                "the final-value theorem is applied with its factor s (Eq. 37, 40)"
            }
            Erratum::Fig9Caption => {
                "Fig. 9(b)'s caption names D = 50, d = 25 for the 80/25 cylinder"
            }
            Erratum::Proportional => {
                "with Ki = 1e-9 and Kd = 1e-6 the paper's controllers are proportional in effect"
            }
        }
    }

    /// The erratum in a few words, for a list of errata not applied.
    pub fn topic(self) -> &'static str {
        match self {
            Erratum::FlowIndex => "q_m2 in Eq. 10",
            Erratum::FlowFunction => "Φ of Eq. 12",
            Erratum::ValveGains => "√(k/(k−1)) in K1, K3",
            Erratum::AreaGradient => "area gradient from the spool",
            Erratum::B0Sign => "sign of the K3 term in b0",
            Erratum::AirSpring => "asymmetric air spring",
            Erratum::LinearFlow => "K2 = K4 = 0",
            Erratum::Names => "names of P_s, P_a, T0 and K_p",
            Erratum::ForceCancels => "Eq. 27 cancels",
            Erratum::FinalValue => "factor s of the final-value theorem",
            Erratum::Fig9Caption => "Fig. 9(b)'s caption",
            Erratum::Proportional => "proportional controllers",
        }
    }
}

/// `erratum N: correction`.
impl std::fmt::Display for Erratum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "erratum {}: {}", self.number(), self.correction())
    }
}

/// A deviation from the printed paper in force for a [`Variant`] ([`Variant::deviations`]).
/// `Display` gives the sentence printed and written in JSON (`deviations`, docs/json.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Deviation {
    /// The erratum is corrected.
    Applied(Erratum),
    /// The chamber volumes include the dead volume of ports and tubing, as in the nonlinear
    /// model the corrected variant linearises (the paper neglects it).
    DeadVolume,
    /// The variant follows the printed equations for these errata.
    NotApplied {
        /// The variant.
        variant: Variant,
        /// The errata it does not correct.
        errata: [Erratum; 2],
    },
}

impl std::fmt::Display for Deviation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Deviation::Applied(e) => write!(f, "{e}"),
            Deviation::DeadVolume => f.write_str(
                "dead volume: V1 = A1·(L/2 + l0), V2 = A2·(L/2 + l0) (dead_length_mm), as in the nonlinear model this variant linearises",
            ),
            Deviation::NotApplied {
                variant,
                errata: [a, b],
            } => write!(
                f,
                "not applied (variant {}): errata {} ({}) and {} ({})",
                variant.name(),
                a.number(),
                a.topic(),
                b.number(),
                b.topic()
            ),
        }
    }
}

/// Serialised as its `Display` text.
impl Serialize for Deviation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Serialised as its [`Variant::name`].
impl Serialize for Variant {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The coefficients of Eq. 24 and the air-spring stiffness, SI (`tf --json`, `coefficients`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coefficients {
    /// b0 of Eq. 24.
    #[serde(serialize_with = "crate::num::f64")]
    pub b0: f64,
    /// a3 = M·V1·V2.
    #[serde(serialize_with = "crate::num::f64")]
    pub a3: f64,
    /// a2 = f·V1·V2.
    #[serde(serialize_with = "crate::num::f64")]
    pub a2: f64,
    /// a1 = K_p·V1·V2.
    #[serde(serialize_with = "crate::num::f64")]
    pub a1: f64,
    /// Air-spring stiffness K_p, N/m.
    #[serde(rename = "air_spring_n_per_m", serialize_with = "crate::num::f64")]
    pub air_spring: f64,
}

/// The formulas of the remaining coefficients of Eq. 24 (same in both variants).
pub const COEFFICIENT_FORMULAS: [(&str, &str); 3] = [
    ("a3", "a3 = M·V1·V2"),
    ("a2", "a2 = f·V1·V2"),
    ("a1", "a1 = K_p·V1·V2"),
];

/// A transfer function of the plant with what `minreal` cancelled while composing it.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// The composition before cancellation.
    pub raw: Tf,
    /// The composition after `minreal`.
    pub tf: Tf,
    /// The roots cancelled between numerator and denominator.
    pub cancelled: Vec<C64>,
}

/// The linear plant of one cylinder under one parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    /// The cylinder.
    pub cylinder: Cylinder,
    /// The model variant.
    pub variant: Variant,
    /// The linearised valve.
    pub valve: Linearization,
    /// Rodless-chamber volume at mid-stroke used by this variant, m³: A1·L/2 (paper) or
    /// A1·(L/2 + l0) with the dead volume (corrected).
    pub v1: f64,
    /// Rod-chamber volume at mid-stroke used by this variant, m³: A2·L/2 or A2·(L/2 + l0).
    pub v2: f64,
    /// Air-spring stiffness K_p, N/m.
    pub air_spring: f64,
    /// b0 of Eq. 24 (from the formula).
    pub b0: f64,
    /// a3 = M·V1·V2.
    pub a3: f64,
    /// a2 = f·V1·V2.
    pub a2: f64,
    /// a1 = K_p·V1·V2.
    pub a1: f64,
    /// P1/U (Eq. 22, first line), Pa/V.
    pub p1_u: Tf,
    /// P2/U (Eq. 22, second line, sign per variant), Pa/V.
    pub p2_u: Tf,
    /// Y/U, m/V (Eq. 24).
    pub position: Reduced,
    /// Y/F_L with U = 0, m/N (Eq. 25: −1/(M·s² + f·s + K_p); Eq. 26 is its negative, the
    /// displacement per unit grinding (reaction) force).
    pub load: Tf,
    /// F/U, N/V (Eq. 27), which cancels to b0/(V1·V2·s) (erratum 9).
    pub force: Reduced,
    /// F_c/U and K_s·F_c/U through the contact spring-damper (`super::contact`).
    pub contact: ContactForce,
}

impl Plant {
    /// Build the plant of `cylinder` under `params` by composing Eq. 20–23.
    pub fn build(params: &Params, cylinder: Cylinder, variant: Variant) -> Result<Plant> {
        let p = params;
        let c = cylinder;
        let (a1_area, a2_area) = (c.a1(), c.a2());
        let (v1, v2) = chamber_volumes(p, &c, variant);
        let valve = linearize(p);
        let rtk = p.gas_constant() * p.t0() * p.k();

        let air_spring = air_spring(p, &c, variant);
        let k3_sign = k3_sign(variant);
        let b0 = rtk * (valve.k1 * a1_area * v2 - k3_sign * valve.k3 * a2_area * v1);
        let vv = v1 * v2;
        check_coefficients(air_spring, b0, p.mass() * vv, air_spring * vv)?;

        // Eq. 20–22: each chamber is an integrator of its valve flow.
        let p1_u = Tf::new(Poly::constant(rtk * valve.k1), Poly::monomial(v1, 1))?;
        let p2_u = Tf::new(
            Poly::constant(k3_sign * rtk * valve.k3),
            Poly::monomial(v2, 1),
        )?;
        // Eq. 23: net pneumatic force A1·P1 − A2·P2 into the mass–damper–air-spring.
        let fp_u = p1_u.scale(a1_area)?.parallel(&p2_u.scale(-a2_area)?)?;
        let mech_poly = Poly::from_ascending(vec![air_spring, p.damping(), p.mass()])?;
        let mech = Tf::new(Poly::constant(1.0), mech_poly.clone())?;

        let raw_position = fp_u.series(&mech)?;
        let position = reduce(raw_position)?;
        if position.tf.num().is_zero() {
            return Err(Error::invalid(
                Param::Valve,
                "b0 = 0",
                "K1·A1·V2 and K3·A2·V1 must not balance exactly: the valve would not move the piston",
            ));
        }

        // Eq. 25: Y/F_L with U = 0.
        let load = mech.neg();
        // Eq. 27: the contact force equals the force the piston stack transmits,
        // F = (M·s² + f·s + K_p)·Y, i.e. Y/U divided by Eq. 26.
        let raw_force = position
            .tf
            .series(&Tf::new(mech_poly, Poly::constant(1.0))?)?;
        let force = reduce(raw_force)?;
        let contact = contact::compose(&fp_u, &mech, p)?;

        Ok(Plant {
            cylinder,
            variant,
            valve,
            v1,
            v2,
            air_spring,
            b0,
            a3: p.mass() * vv,
            a2: p.damping() * vv,
            a1: air_spring * vv,
            p1_u,
            p2_u,
            position,
            load,
            force,
            contact,
        })
    }

    /// The coefficients of Eq. 24 with K_p.
    pub fn coefficients(&self) -> Coefficients {
        Coefficients {
            b0: self.b0,
            a3: self.a3,
            a2: self.a2,
            a1: self.a1,
            air_spring: self.air_spring,
        }
    }

    /// Y/U written with the coefficients of Eq. 24, b0/(a3·s³ + a2·s² + a1·s), for comparison
    /// with the composed [`Plant::position`].
    pub fn eq24(&self) -> Result<Tf> {
        Ok(Tf::new(
            Poly::constant(self.b0),
            Poly::from_ascending(vec![0.0, self.a1, self.a2, self.a3])?,
        )?)
    }
}

/// The chamber volumes at mid-stroke, m³: the paper's A1·L/2 and A2·L/2 (no dead volume), or
/// with the dead volume V0i = Ai·l0 of the nonlinear model, Ai·(L/2 + l0) (corrected).
pub fn chamber_volumes(p: &Params, c: &Cylinder, variant: Variant) -> (f64, f64) {
    match variant {
        Variant::Paper => (c.v1(), c.v2()),
        Variant::Corrected => {
            let l = c.stroke() / 2.0 + p.dead_length();
            (c.a1() * l, c.a2() * l)
        }
    }
}

/// K_p, the air spring of the two chambers at mid-stroke: the paper's 4·k·P10·A1/L or the
/// corrected n·(P10·A1²/V1 + P20·A2²/V2) with the volumes of [`chamber_volumes`] and the
/// polytropic index n of the nonlinear model's volume term (= k by default; see [`Variant`]).
fn air_spring(p: &Params, c: &Cylinder, variant: Variant) -> f64 {
    let (a1_area, a2_area) = (c.a1(), c.a2());
    let (v1, v2) = chamber_volumes(p, c, variant);
    match variant {
        Variant::Paper => 4.0 * p.k() * p.p10() * a1_area / c.stroke(),
        Variant::Corrected => {
            p.polytropic_index()
                * (p.p10() * a1_area * a1_area / v1 + p.p20() * a2_area * a2_area / v2)
        }
    }
}

/// The sign of the K3 term in P2/U: + as printed in the paper, − corrected.
fn k3_sign(variant: Variant) -> f64 {
    match variant {
        Variant::Paper => 1.0,
        Variant::Corrected => -1.0,
    }
}

/// The accepted ranges of the parameters and of the cylinder keep every coefficient
/// finite and non-zero; this guards `build`'s composition against a range that was
/// widened without re-checking that bound.
///
/// (b0 = 0 exactly is a valve that does not move the piston, refused by `build` by name.)
fn check_coefficients(air_spring: f64, b0: f64, a3: f64, a1: f64) -> Result<()> {
    for (name, x, may_vanish) in [
        ("K_p", air_spring, false),
        ("b0", b0, true),
        ("a3 = M·V1·V2", a3, false),
        ("a1 = K_p·V1·V2", a1, false),
    ] {
        if !(x.is_finite() && (may_vanish || x != 0.0)) {
            return Err(Error::invalid(
                Param::CylinderAndSet,
                format!("{name} = {}", crate::error::number(x)),
                "the plant's coefficients must be finite and non-zero: bring the parameters back into their accepted ranges",
            ));
        }
    }
    Ok(())
}

/// `raw` with its common roots cancelled by `minreal`.
pub(super) fn reduce(raw: Tf) -> Result<Reduced> {
    let m = raw.minreal(MINREAL_REL_TOL)?;
    Ok(Reduced {
        raw,
        tf: m.tf,
        cancelled: m.cancelled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The typed deviations print the sentences the JSON contract (`deviations`) held as
    /// literals before they were typed.
    #[test]
    fn deviations_print_as_the_contract_says() {
        let common = [
            "erratum 1: Eq. 10 second line uses q_m2 (printed q_m1)",
            "erratum 2: Φ of Eq. 12 with the square root over the whole bracket (continuous at the critical ratio), critical ratio computed from k",
            "erratum 3: K1, K3 use Eq. 12's √(k/(k−1)), not the √(k/RT) printed under Eq. 18",
            "erratum 4: valve area gradient ω = π·d_v uses the spool diameter, not the bore",
            "erratum 8: K2 = K4 = 0 (flow proportional to u); all damping is f",
        ];
        let text = |v: Variant| -> Vec<String> {
            v.deviations().iter().map(ToString::to_string).collect()
        };
        let mut paper: Vec<String> = common.iter().map(|s| s.to_string()).collect();
        paper.push("not applied (variant paper): errata 6 (sign of the K3 term in b0) and 7 (asymmetric air spring)".into());
        assert_eq!(text(Variant::Paper), paper);
        let mut corrected: Vec<String> = common.iter().map(|s| s.to_string()).collect();
        corrected.push(
            "erratum 6: P2/U = −R·T0·k·K3/(V2·s), so b0 = R·T0·k·(K1·A1·V2 + K3·A2·V1)".into(),
        );
        corrected.push("erratum 7: K_p = n·(P10·A1²/V1 + P20·A2²/V2) (asymmetric air spring; n = k unless polytropic_index is set)".into());
        corrected.push("dead volume: V1 = A1·(L/2 + l0), V2 = A2·(L/2 + l0) (dead_length_mm), as in the nonlinear model this variant linearises".into());
        assert_eq!(text(Variant::Corrected), corrected);
        let numbers: Vec<u8> = Variant::Corrected
            .deviations()
            .iter()
            .filter_map(|d| match d {
                Deviation::Applied(e) => Some(e.number()),
                Deviation::NotApplied { .. } | Deviation::DeadVolume => None,
            })
            .collect();
        assert_eq!(numbers, [1, 2, 3, 4, 8, 6, 7]);
        assert_eq!(
            serde_json::to_string(&Variant::Paper.deviations()[0]).unwrap(),
            format!("{:?}", common[0])
        );
    }

    /// The readings print the sentences the report listed as literals before they were
    /// typed; with the deviations they number every erratum of docs/paper.md once.
    #[test]
    fn readings_print_as_the_report_listed_them() {
        let text: Vec<String> = Erratum::READINGS.iter().map(ToString::to_string).collect();
        assert_eq!(
            text,
            [
                "erratum 5: P_p = P_s, P_k = P_a, T = T0; the air-spring K_p and the proportional gain Kp are kept apart",
                "erratum 9: Eq. 27 cancels exactly, F/U = b0/(V1·V2·s); the paper's force transients need a contact model the paper does not give",
                "erratum 10: the final-value theorem is applied with its factor s (Eq. 37, 40)",
                "erratum 11: Fig. 9(b)'s caption names D = 50, d = 25 for the 80/25 cylinder",
                "erratum 12: with Ki = 1e-9 and Kd = 1e-6 the paper's controllers are proportional in effect",
            ]
        );
        let mut numbers: Vec<u8> = Variant::Corrected
            .deviations()
            .iter()
            .filter_map(|d| match d {
                Deviation::Applied(e) => Some(e.number()),
                Deviation::NotApplied { .. } | Deviation::DeadVolume => None,
            })
            .chain(Erratum::READINGS.iter().map(|e| e.number()))
            .collect();
        numbers.sort_unstable();
        assert_eq!(numbers, (1..=12).collect::<Vec<u8>>());
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn reference(variant: Variant) -> Plant {
        let p = Params::defaults().unwrap();
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        Plant::build(&p, c, variant).unwrap()
    }

    #[test]
    fn notes_reference_point_paper() {
        let pl = reference(Variant::Paper);
        assert!(rel(pl.b0, 2.1341e-3) < 5e-5, "b0 {}", pl.b0);
        assert!(rel(pl.a3, 2.8498e-7) < 5e-5, "a3 {}", pl.a3);
        assert!(rel(pl.a2, 1.1399e-6) < 5e-5, "a2 {}", pl.a2);
        assert!(rel(pl.a1, 1.0910e-2) < 5e-5, "a1 {}", pl.a1);
        assert!(rel(pl.air_spring, 1.9141e5) < 5e-5, "Kp {}", pl.air_spring);
    }

    #[test]
    fn notes_reference_point_corrected() {
        // With the default dead length l0 = 3 mm: V1 = A1·(0.05 + 0.003) = 2.6641e-4 m³,
        // V2 = A2·0.053 = 2.4039e-4 m³ (docs/paper.md, Table 2).
        let pl = reference(Variant::Corrected);
        assert!(rel(pl.v1, 2.6641e-4) < 5e-5, "V1 {}", pl.v1);
        assert!(rel(pl.v2, 2.4039e-4) < 5e-5, "V2 {}", pl.v2);
        assert!(rel(pl.b0, 5.0486e-3) < 5e-5, "b0 {}", pl.b0);
        assert!(rel(pl.air_spring, 1.0467e5) < 5e-5, "Kp {}", pl.air_spring);
        assert!(rel(pl.a1, 6.7030e-3) < 5e-5, "a1 {}", pl.a1);
        // Without the dead volume it is the corrected variant of docs/paper.md before the
        // dead volume entered: b0 = 4.7628e-3, K_p = 1.1095e5 N/m, a1 = 6.3235e-3.
        let mut set = crate::ParamSet::defaults();
        set.set(
            "dead_length_mm",
            Some(1e-3),
            crate::pneumatic::params::Origin::Default,
        )
        .unwrap();
        let p = set.resolve().unwrap();
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let pl = Plant::build(&p, c, Variant::Corrected).unwrap();
        // l0 = 1 µm changes the volumes by 2e-5 relative.
        assert!(rel(pl.b0, 4.7628e-3) < 1e-4, "b0 {}", pl.b0);
        assert!(rel(pl.air_spring, 1.1095e5) < 1e-4, "Kp {}", pl.air_spring);
        assert!(rel(pl.a1, 6.3235e-3) < 1e-4, "a1 {}", pl.a1);
        // The paper variant ignores the dead volume.
        assert_eq!(reference(Variant::Paper).v1, c.v1());
    }

    #[test]
    fn composition_equals_eq24() {
        for v in [Variant::Paper, Variant::Corrected] {
            let pl = reference(v);
            let eq = pl.eq24().unwrap();
            // Compare as monic-denominator forms: the composition may carry another scale.
            let g = pl.position.tf.clone();
            let s = C64::new(0.3, 7.0);
            let rel_err = (g.eval(s) - eq.eval(s)).norm() / eq.eval(s).norm();
            assert!(rel_err < 1e-12, "{rel_err}");
            assert_eq!(g.den().degree(), Some(3));
            assert_eq!(g.num().degree(), Some(0));
        }
    }

    #[test]
    fn force_cancels_to_an_integrator() {
        let pl = reference(Variant::Paper);
        // Erratum 9: F/U = b0/(V1·V2·s), two complex roots cancelled.
        assert_eq!(pl.force.cancelled.len(), 2);
        assert_eq!(pl.force.tf.den().degree(), Some(1));
        assert_eq!(pl.force.tf.num().degree(), Some(0));
        let expect = pl.b0 / (pl.v1 * pl.v2);
        let got = pl.force.tf.num().coeff(0) / pl.force.tf.den().coeff(1);
        assert!(rel(got, expect) < 1e-10, "{got} vs {expect}");
        assert_eq!(pl.force.tf.den().coeff(0), 0.0);
        // The cancelled pair is the mass–damper–air-spring: s² + (f/M)s + K_p/M = 0.
        let wn2 = pl.air_spring / 5.0;
        for r in &pl.force.cancelled {
            assert!(rel(r.norm_sqr(), wn2) < 1e-9);
            assert!(rel(r.re, -2.0) < 1e-9); // −f/(2M) = −2
        }
    }
}
