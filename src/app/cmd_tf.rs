//! `pumpgrind tf`: geometry, valve gains, the coefficients of Eq. 24 with their formulas, and
//! the transfer functions Y/U, Y/F_L and F/U, for one cylinder or the whole of Table 2.

use std::fmt::Write as _;

use pumpgrind::pneumatic::operating::{OperatingPoint, held_force};
use pumpgrind::pneumatic::plant::{COEFFICIENT_FORMULAS, Coefficients, Reduced};
use pumpgrind::pneumatic::valve::{Linearization, ValveModel};
use pumpgrind::tf::DcGain;
use pumpgrind::{C64, Cylinder, Params, Plant, Poly, Tf, Variant, pneumatic};
use serde::Serialize;

use super::cli::TfArgs;
use super::fmt::{dc_gain, mm, num, roots, sci};
use super::{InputError, contact, cylinder, in_table, operating, plant_params, render, variant};
use pumpgrind::pneumatic::contact::{Contact, ContactForce};

pub fn run(a: &TfArgs) -> anyhow::Result<String> {
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let k = contact(a.model.contact);
    if a.all {
        let plants = pneumatic::table2(&set)?
            .into_iter()
            .map(|c| {
                let p = plant_params(&set, &params, &c, op)?;
                Ok((Plant::build(&p, c, v)?, p))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        return if a.common.json {
            #[derive(Serialize)]
            struct All<'a> {
                cylinders: Vec<Shown<'a>>,
            }
            let cylinders = plants
                .iter()
                .map(|(pl, p)| shown(pl, p, op, k))
                .collect::<anyhow::Result<_>>()?;
            render::json(&All { cylinders })
        } else {
            table(&plants, v, k, &super::fmt::cylinder_table(&set))
        };
    }
    let Some(c) = cylinder(&a.cyl, &set)? else {
        return Err(InputError(
            "give one cylinder with --bore MM --stroke MM [--rod MM], or --all for Table 2".into(),
        )
        .into());
    };
    let params = plant_params(&set, &params, &c, op)?;
    let plant = Plant::build(&params, c, v)?;
    if a.common.json {
        render::json(&shown(&plant, &params, op, k)?)
    } else {
        // A cylinder of a params file's table is not "a Table 2 cylinder".
        let table = in_table(&c, &set).then(|| match &set.cylinders_origin {
            pumpgrind::pneumatic::params::Origin::Default => "a Table 2 cylinder".to_string(),
            pumpgrind::pneumatic::params::Origin::Override(f) => {
                format!("a cylinder of the table of {f}")
            }
        });
        detail(&plant, &params, op, table.as_deref(), k)
    }
}

/// The balance point the plant is linearised at and the static load its pressures hold
/// (issue 11, item 2): P10·A1 − P20·A2 − Pa·(A1 − A2).
#[derive(Serialize)]
struct OperatingShown {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    held_force_n: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    p10_mpa: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    p20_mpa: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    dp_mpa: f64,
    /// The `--load` that set it (N); `null` at the parameter set's own balance.
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    load_n: Option<f64>,
}

impl OperatingShown {
    fn of(c: &Cylinder, p: &Params, op: OperatingPoint) -> OperatingShown {
        OperatingShown {
            held_force_n: held_force(p, c),
            p10_mpa: p.p10() / 1e6,
            p20_mpa: p.p20() / 1e6,
            dp_mpa: p.dp() / 1e6,
            load_n: match op {
                OperatingPoint::Balance => None,
                OperatingPoint::Load(f) => Some(f),
            },
        }
    }
}

/// `tf --json` for one plant (docs/json.md): the domain results (cylinder, valve gains,
/// coefficients) with the three transfer functions analysed.
#[derive(Serialize)]
struct Shown<'a> {
    variant: Variant,
    deviations: Vec<pumpgrind::pneumatic::plant::Deviation>,
    cylinder: &'a Cylinder,
    valve: &'a Linearization,
    operating_point: OperatingShown,
    coefficients: Coefficients,
    position: TfShown<'a>,
    load: TfShown<'a>,
    force: TfShown<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    contact: Option<ContactShown<'a>>,
}

/// The force through the contact (`tf --json`, `contact`; absent with `--contact none`).
#[derive(Serialize)]
struct ContactShown<'a> {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    stiffness_n_per_m: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    damping_n_s_per_m: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    sensor_gain_v_per_n: f64,
    force: TfShown<'a>,
    sensed: TfShown<'a>,
}

impl<'a> ContactShown<'a> {
    fn of(c: &'a ContactForce) -> anyhow::Result<ContactShown<'a>> {
        Ok(ContactShown {
            stiffness_n_per_m: c.stiffness,
            damping_n_s_per_m: c.damping,
            sensor_gain_v_per_n: c.sensor_gain,
            force: TfShown::reduced(&c.force)?,
            sensed: TfShown::of(&c.sensed, None)?,
        })
    }
}

/// A transfer function with its poles, what minreal cancelled (for the composed ones) and its
/// DC gain.
#[derive(Serialize)]
struct TfShown<'a> {
    #[serde(serialize_with = "pumpgrind::num::poly")]
    num: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::poly")]
    den: &'a Poly,
    #[serde(serialize_with = "pumpgrind::num::complexes")]
    poles: Vec<C64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cancelled: Option<Cancelled<'a>>,
    #[serde(serialize_with = "pumpgrind::num::dc_gain")]
    dc_gain: DcGain,
}

#[derive(Serialize)]
#[serde(transparent)]
struct Cancelled<'a>(#[serde(serialize_with = "pumpgrind::num::complexes")] &'a [C64]);

impl<'a> TfShown<'a> {
    fn of(tf: &'a Tf, cancelled: Option<&'a [C64]>) -> anyhow::Result<TfShown<'a>> {
        Ok(TfShown {
            num: tf.num(),
            den: tf.den(),
            poles: tf.poles()?,
            cancelled: cancelled.map(Cancelled),
            dc_gain: tf.dc_gain(),
        })
    }

    fn reduced(r: &'a Reduced) -> anyhow::Result<TfShown<'a>> {
        Self::of(&r.tf, Some(&r.cancelled))
    }
}

fn shown<'a>(
    p: &'a Plant,
    params: &Params,
    op: OperatingPoint,
    k: Contact,
) -> anyhow::Result<Shown<'a>> {
    Ok(Shown {
        variant: p.variant,
        deviations: p.variant.deviations(),
        cylinder: &p.cylinder,
        valve: &p.valve,
        operating_point: OperatingShown::of(&p.cylinder, params, op),
        coefficients: p.coefficients(),
        position: TfShown::reduced(&p.position)?,
        load: TfShown::of(&p.load, None)?,
        force: TfShown::reduced(&p.force)?,
        contact: match k {
            Contact::None => None,
            Contact::SpringDamper => Some(ContactShown::of(&p.contact)?),
        },
    })
}

/// The text report of one cylinder's plant: geometry, valve balance, coefficients,
/// transfer functions and the deviations from the printed paper.
fn detail(
    p: &Plant,
    params: &Params,
    op: OperatingPoint,
    in_table: Option<&str>,
    k: Contact,
) -> anyhow::Result<String> {
    let c = &p.cylinder;
    let v = p.variant;
    let mut o = String::new();
    writeln!(
        o,
        "Cylinder D = {} mm, d = {} mm, L = {} mm   (variant: {})",
        num(mm(c.bore())),
        num(mm(c.rod())),
        num(mm(c.stroke())),
        v.name()
    )?;
    writeln!(o)?;
    geometry_text(&mut o, p, params, in_table)?;
    operating_text(&mut o, &p.cylinder, params, op)?;
    valve_text(&mut o, &p.valve)?;
    coefficients_text(&mut o, p, params)?;
    transfer_text(&mut o, p)?;
    if k == Contact::SpringDamper {
        contact_text(&mut o, p)?;
    }
    writeln!(o, "Deviations from the printed paper in force:")?;
    for d in v.deviations() {
        writeln!(o, "  - {d}")?;
    }
    Ok(o)
}

/// The cylinder's areas and mid-stroke volumes.
fn geometry_text(
    o: &mut String,
    p: &Plant,
    params: &Params,
    in_table: Option<&str>,
) -> anyhow::Result<()> {
    let c = &p.cylinder;
    if let Some(table) = in_table {
        writeln!(o, "Geometry ({table}; mid-stroke volumes)")?;
    } else {
        writeln!(
            o,
            "Geometry (a cylinder outside the cylinder table; mid-stroke volumes)"
        )?;
    }
    writeln!(o, "  A1 = π·D²/4       = {} m²", sci(c.a1()))?;
    writeln!(o, "  A2 = π·(D²−d²)/4  = {} m²", sci(c.a2()))?;
    writeln!(o, "  V1 = A1·L/2       = {} m³", sci(c.v1()))?;
    writeln!(o, "  V2 = A2·L/2       = {} m³", sci(c.v2()))?;
    if p.variant == Variant::Corrected {
        // The corrected variant linearises the nonlinear model, whose chambers keep a dead
        // volume: its coefficients use these volumes.
        writeln!(
            o,
            "  with the dead length l0 = {} mm (variant corrected):",
            num(mm(params.dead_length()))
        )?;
        writeln!(o, "  V1 = A1·(L/2 + l0) = {} m³", sci(p.v1))?;
        writeln!(o, "  V2 = A2·(L/2 + l0) = {} m³", sci(p.v2))?;
    }
    writeln!(o)?;
    Ok(())
}

/// The balance point and the static load it holds (issue 11, item 2).
fn operating_text(
    o: &mut String,
    c: &Cylinder,
    p: &Params,
    op: OperatingPoint,
) -> anyhow::Result<()> {
    match op {
        OperatingPoint::Balance => {
            writeln!(o, "Operating point (the parameter set's balance, §4.5)")?
        }
        OperatingPoint::Load(f) => writeln!(
            o,
            "Operating point (set by --load {} N: equal drops, Δp = ((Ps − Pa)·A1 − F)/(A1 + A2))",
            num(f)
        )?,
    }
    writeln!(
        o,
        "  P10 = {:.6} MPa, P20 = {:.6} MPa, Δp = {:.6} MPa",
        p.p10() / 1e6,
        p.p20() / 1e6,
        p.dp() / 1e6
    )?;
    writeln!(
        o,
        "  held static load F_L = P10·A1 − P20·A2 − Pa·(A1 − A2) = {:.3} N",
        held_force(p, c)
    )?;
    writeln!(o)?;
    Ok(())
}

/// The valve's flow functions and gains at balance (Eq. 12–18).
fn valve_text(o: &mut String, l: &Linearization) -> anyhow::Result<()> {
    writeln!(o, "Valve at balance (Eq. 12–18; see `pumpgrind linearize`)")?;
    writeln!(
        o,
        "  {s}(P10/Ps) = {s}({:.4}) = {:.6} ({}),  {s}(Pa/P20) = {s}({:.4}) = {:.6} ({}),  critical ratio {:.6}{}",
        l.ratio_supply,
        l.phi_supply,
        l.regime_supply.name(),
        l.ratio_exhaust,
        l.phi_exhaust,
        l.regime_exhaust.name(),
        l.critical_ratio,
        match l.model {
            ValveModel::Sanville => "",
            ValveModel::Iso6358 => "  (ISO 6358 valve)",
        },
        s = match l.model {
            ValveModel::Sanville => "Φ",
            ValveModel::Iso6358 => "ψ",
        }
    )?;
    writeln!(
        o,
        "  K1 = {} kg/(s·V),  K3 = {} kg/(s·V),  K2 = K4 = 0",
        sci(l.k1),
        sci(l.k3)
    )?;
    writeln!(o)?;
    Ok(())
}

/// The plant's coefficients (Eq. 24) with their formulas and the constants used.
fn coefficients_text(o: &mut String, p: &Plant, params: &Params) -> anyhow::Result<()> {
    let v = p.variant;
    writeln!(
        o,
        "Coefficients (Eq. 24; R = {} J/(kg·K), T0 = {} K, k = {}, M = {} kg, f = {} N·s/m)",
        num(params.gas_constant()),
        num(params.t0()),
        num(params.k()),
        num(params.mass()),
        num(params.damping())
    )?;
    writeln!(
        o,
        "  {:<40} = {} N/m",
        v.air_spring_formula(),
        sci(p.air_spring)
    )?;
    writeln!(o, "  {:<40} = {}", v.b0_formula(), sci(p.b0))?;
    for (name, formula) in COEFFICIENT_FORMULAS {
        let value = match name {
            "a3" => p.a3,
            "a2" => p.a2,
            _ => p.a1,
        };
        writeln!(o, "  {formula:<40} = {}", sci(value))?;
    }
    writeln!(o)?;
    Ok(())
}

/// The three transfer functions Y/U, Y/F_L and F/U (Eq. 24–27) with their notes.
fn transfer_text(o: &mut String, p: &Plant) -> anyhow::Result<()> {
    writeln!(
        o,
        "Transfer functions (coefficients SI, descending powers of s)"
    )?;
    reduced(o, "Y/U   (Eq. 24), m/V", "m/V", &p.position)?;
    if !p.position.cancelled.is_empty() {
        writeln!(
            o,
            "    note: A1·P1/U − A2·P2/U puts both chamber integrators over V1·V2·s²; they share the pole at s = 0, which minreal removes once."
        )?;
    }
    writeln!(o, "  Y/F_L (Eq. 25), m/N, with U = 0")?;
    writeln!(o, "    {}", p.load)?;
    writeln!(o, "    normalised: {}", p.load.normalized()?)?;
    writeln!(o, "    poles: {}", roots(&p.load.poles()?))?;
    writeln!(o, "    DC gain: {}", dc_gain(p.load.dc_gain(), "m/N"))?;
    writeln!(
        o,
        "    (Eq. 26 is the same with the opposite sign: displacement per unit grinding force F_n = −F_L)"
    )?;
    reduced(o, "F/U   (Eq. 27), N/V", "N/V", &p.force)?;
    if p.force.cancelled.len() == 2 {
        writeln!(
            o,
            "    note: the numerator M·s² + f·s + K_p cancels exactly against a3·s² + a2·s + a1 = V1·V2·(M·s² + f·s + K_p):"
        )?;
        writeln!(
            o,
            "          F/U = b0/(V1·V2·s), a pure integrator (erratum 9, docs/paper.md). The paper's force transients"
        )?;
        writeln!(
            o,
            "          with impact and oscillation (Fig. 9–10) cannot come from this transfer function."
        )?;
    }
    writeln!(o)?;
    Ok(())
}

/// F_c/U and K_s·F_c/U through the contact spring-damper (docs/model.md, "Contact").
fn contact_text(o: &mut String, p: &Plant) -> anyhow::Result<()> {
    let c = &p.contact;
    writeln!(
        o,
        "Force through the contact (Ke = {} N/m, Ce = {} N·s/m, K_s = {} V/N; --contact none: Eq. 27 alone)",
        sci(c.stiffness),
        sci(c.damping),
        sci(c.sensor_gain)
    )?;
    writeln!(
        o,
        "  F_c/U = b0·(Ce·s + Ke)/(V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke)): the load on the piston is F_c = (Ke + Ce·s)·Y"
    )?;
    reduced(o, "F_c/U, N/V", "N/V", &c.force)?;
    writeln!(o, "  K_s·F_c/U, V/V (the force loop's open loop)")?;
    writeln!(o, "    {}", c.sensed)?;
    writeln!(o, "    poles:       {}", roots(&c.sensed.poles()?))?;
    writeln!(o, "    DC gain:     {}", dc_gain(c.sensed.dc_gain(), "V/V"))?;
    writeln!(o)?;
    Ok(())
}

fn reduced(o: &mut String, title: &str, unit: &str, r: &Reduced) -> anyhow::Result<()> {
    writeln!(o, "  {title}")?;
    if r.cancelled.is_empty() {
        writeln!(o, "    {}", r.tf)?;
    } else {
        writeln!(o, "    as composed: {}", r.raw)?;
        writeln!(o, "    minreal:     {}", r.tf)?;
        writeln!(o, "    cancelled:   {}", roots(&r.cancelled))?;
    }
    writeln!(o, "    normalised:  {}", r.tf.normalized()?)?;
    writeln!(o, "    poles:       {}", roots(&r.tf.poles()?))?;
    writeln!(o, "    zeros:       {}", roots(&r.tf.zeros()?))?;
    writeln!(o, "    DC gain:     {}", dc_gain(r.tf.dc_gain(), unit))?;
    Ok(())
}

fn table(
    plants: &[(Plant, Params)],
    v: Variant,
    k: Contact,
    title: &str,
) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(
        o,
        "{title}, variant {} (SI; Y/U = b0/(a3·s³ + a2·s² + a1·s), F/U = K_F/s after minreal)",
        v.name()
    )?;
    writeln!(
        o,
        "{:>5} {:>4} {:>5}  {:>10} {:>10} {:>10} {:>10}  {:>10} {:>10} {:>10} {:>10} {:>10}  {:>10} {:>8}  {:>10}  {:>10}",
        "D mm",
        "d mm",
        "L mm",
        "A1 m²",
        "A2 m²",
        "V1 m³",
        "V2 m³",
        "K_p N/m",
        "b0",
        "a3",
        "a2",
        "a1",
        "ωn rad/s",
        "ζ",
        "K_F N/(V·s)",
        "F_L held N"
    )?;
    for (p, params) in plants {
        let c = &p.cylinder;
        let (wn, zeta) = resonance(p.a3, p.a2, p.a1);
        let kf = integrator_gain(&p.force.tf);
        writeln!(
            o,
            "{:>5} {:>4} {:>5}  {:>10} {:>10} {:>10} {:>10}  {:>10} {:>10} {:>10} {:>10} {:>10}  {:>10} {:>8.5}  {:>10}  {:>10}",
            num(mm(c.bore())),
            num(mm(c.rod())),
            num(mm(c.stroke())),
            sci(c.a1()),
            sci(c.a2()),
            sci(p.v1),
            sci(p.v2),
            sci(p.air_spring),
            sci(p.b0),
            sci(p.a3),
            sci(p.a2),
            sci(p.a1),
            sci(wn),
            zeta,
            kf.map_or("—".to_string(), sci),
            format!("{:.3}", held_force(params, c))
        )?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "ωn = √(a1/a3) = √(K_p/M), ζ = a2/(2·√(a1·a3)): the air-spring resonance. F/U cancels exactly to b0/(V1·V2·s) (erratum 9)."
    )?;
    writeln!(
        o,
        "F_L held = P10·A1 − P20·A2 − Pa·(A1 − A2): the static load the balance pressures hold at rest (set it with --load)."
    )?;
    if k == Contact::SpringDamper {
        contact_note(&mut o, plants)?;
    }
    writeln!(o, "Deviations in force ({}):", v.name())?;
    for d in v.deviations() {
        writeln!(o, "  - {d}")?;
    }
    Ok(o)
}

/// The force through the contact (the force loop's default) below the table: its transfer
/// function from the table's columns and the contact's parameters, and where each cylinder's
/// reduced form is printed.
fn contact_note(o: &mut String, plants: &[(Plant, Params)]) -> anyhow::Result<()> {
    let Some((first, _)) = plants.first() else {
        return Ok(());
    };
    let c = &first.contact;
    let same = plants.iter().all(|(p, _)| {
        (
            p.contact.stiffness,
            p.contact.damping,
            p.contact.sensor_gain,
        ) == (c.stiffness, c.damping, c.sensor_gain)
    });
    let values = if same {
        format!(
            "Ke = {} N/m, Ce = {} N·s/m, K_s = {} V/N",
            sci(c.stiffness),
            sci(c.damping),
            sci(c.sensor_gain)
        )
    } else {
        "Ke, Ce, K_s differ between the cylinders".to_string()
    };
    writeln!(
        o,
        "Force through the contact (the force loop's default; {values}): F_c/U = b0·(Ce·s + Ke)/(V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke)) with this table's b0, V1, V2, K_p; each cylinder's reduced F_c/U, poles and DC gain: tf --bore D --stroke L, or tf --all --json (\"contact\")."
    )?;
    Ok(())
}

fn resonance(a3: f64, a2: f64, a1: f64) -> (f64, f64) {
    let wn = (a1 / a3).sqrt();
    (wn, a2 / (2.0 * (a1 * a3).sqrt()))
}

/// K of K/s when the TF is exactly that, else None.
fn integrator_gain(tf: &Tf) -> Option<f64> {
    let (n, d) = (tf.num(), tf.den());
    (n.degree() == Some(0) && d.degree() == Some(1) && d.coeff(0) == 0.0)
        .then(|| n.coeff(0) / d.coeff(1))
}
