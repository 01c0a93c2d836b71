//! Choosing the cylinder (issue 12, item 1): for a required grinding force, every cylinder of
//! the set with its theoretical force, load factor, operating pressures, the force loop tuned
//! at that operating point through the contact, its air use, and a verdict; the
//! recommendation is the cylinder that passes with the least air (docs/model.md, "Sizing").
//!
//! - Theoretical force F_th = (Ps − Pa)·A1: the rodless chamber at supply, the rod chamber
//!   open to the atmosphere.
//! - Load factor η = F/F_th, accepted up to a limit ([`DYNAMIC_LOAD_FACTOR`] by default).
//! - Operating pressures: the balance that holds F with the paper's equal drops
//!   ([`params_for_load`]), P1 = Ps − Δp, P2 = Pa + Δp, Δp = ((Ps − Pa)·A1 − F)/(A1 + A2).
//! - The force loop K_s·F_c/U of the plant linearised there, with a PI from the tuner
//!   ([`tuned_rows`], the one `tune --loop force --load F` runs).
//! - Air per double stroke ([`air_nl_per_cycle`]), in normal litres (ANR: 20 °C, 100 kPa).
//! - The valve: the smallest of a catalogue whose steady piston speed at the operating
//!   pressures reaches the required speed ([`smallest_for_speed`]); by default the stroke in
//!   the settling target, L/t_s. The loop itself is tuned with the parameter set's valve.

use rayon::prelude::*;
use serde::Serialize;

use super::tuning::{TuningRow, tuned_rows};
use super::{CylinderPlant, Dimensions};
use crate::control::Form;
use crate::error::{Error, Param, Result, SizingField, number};
use crate::pneumatic::Cylinder;
use crate::pneumatic::catalogue::{CatalogueValve, smallest_for_speed, steady_speed};
use crate::pneumatic::loops::{Contact, Loop};
use crate::pneumatic::operating::{load_range, params_for_load};
use crate::tune::Target;
use crate::{ParamSet, Params, Variant};

/// The load factor limit for a dynamic load (the cylinder moves and must keep force in reserve
/// to accelerate and to regulate): 50 %, the usual rule of pneumatic vendors' sizing guides.
pub const DYNAMIC_LOAD_FACTOR: f64 = 0.5;
/// The same rule for a static (clamping) load, 70 %: for reference, not a default.
pub const STATIC_LOAD_FACTOR: f64 = 0.7;
/// Double strokes per minute of the air-use figure when none is given.
pub const DEFAULT_CYCLES_PER_MIN: f64 = 10.0;
/// The accepted cycle rate, double strokes per minute: (0, this].
pub const MAX_CYCLES_PER_MIN: f64 = 1e4;
/// The largest piston speed accepted as a requirement, m/s (pneumatic cylinders run below
/// ≈ 3 m/s; 10 m/s leaves room and refuses nonsense).
pub const MAX_SPEED_M_S: f64 = 10.0;
/// Normal (ANR) reference pressure of the air figures, Pa (ISO 8778: 100 kPa).
pub const ANR_PRESSURE: f64 = 100e3;
/// Normal (ANR) reference temperature of the air figures, K (ISO 8778: 20 °C).
pub const ANR_TEMPERATURE: f64 = 293.15;
/// The loop the cylinders are sized with: force, through the contact.
pub const SIZED_LOOP: Loop = Loop::Force(Contact::SpringDamper);

/// A sizing figure as the text and the reasons print it, readable at any magnitude:
/// `decimals` decimals from `plain_from` up to 1e9 (and 0 as 0), else five significant
/// digits in scientific notation (`1.0000e-3`: a force of 1 mN printed as 0.00 N in two
/// decimals, a speed of 0.02 mm/s as 0.0 mm/s); ∞ as `inf`. `newtons` is
/// `figure(x, 2, 10.0)`.
pub fn figure(x: f64, decimals: usize, plain_from: f64) -> String {
    if !x.is_finite() {
        return number(x);
    }
    if x == 0.0 || (plain_from..1e9).contains(&x.abs()) {
        format!("{:.decimals$}", x + 0.0)
    } else {
        format!("{:.4e}", x + 0.0)
    }
}

/// A force, N: two decimals from 10 N up (186.73), five significant digits below (1.1166e-3)
/// and from 1e9 N on ([`figure`]).
pub fn newtons(x: f64) -> String {
    figure(x, 2, 10.0)
}

/// A load factor: three decimals from 0.1 up (0.774), five significant digits below.
pub fn load_factor(x: f64) -> String {
    figure(x, 3, 0.1)
}

/// A piston speed, mm/s: one decimal from 10 mm/s up (12.5), five significant digits below.
pub fn mm_per_s(x: f64) -> String {
    figure(x, 1, 10.0)
}

/// What the cylinders are sized for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// The required force F, N (finite, > 0).
    pub force_n: f64,
    /// The largest load factor accepted, in (0, 1].
    pub load_factor: f64,
    /// Double strokes per minute, in (0, [`MAX_CYCLES_PER_MIN`]].
    pub cycles_per_min: f64,
    /// The model variant of the plants.
    pub variant: Variant,
    /// The tuning target of the force loop (its settling time is the settling target).
    pub target: Target,
    /// The piston speed the valve must give, m/s; `None`: the stroke in the settling
    /// target, L/t_s ([`Spec::speed_for`]).
    pub speed_m_s: Option<f64>,
}

impl Spec {
    /// The required piston speed for cylinder `c`, m/s.
    pub fn speed_for(&self, c: &Cylinder) -> f64 {
        self.speed_m_s
            .unwrap_or(c.stroke() / self.target.settling_time)
    }

    /// Refuse a force, load factor, cycle rate or speed outside its accepted range.
    pub fn validate(&self) -> Result<()> {
        let bad = |f, x: f64, accepted: &str| Error::invalid(Param::Sizing(f), number(x), accepted);
        if !(self.force_n.is_finite() && self.force_n > 0.0) {
            return Err(bad(
                SizingField::Force,
                self.force_n,
                "must be a finite force > 0 N",
            ));
        }
        if !(self.load_factor > 0.0 && self.load_factor <= 1.0) {
            return Err(bad(
                SizingField::LoadFactor,
                self.load_factor,
                "must be in (0, 1] (0.5 for a dynamic load, 0.7 for a static one)",
            ));
        }
        if !(self.cycles_per_min > 0.0 && self.cycles_per_min <= MAX_CYCLES_PER_MIN) {
            return Err(bad(
                SizingField::CycleRate,
                self.cycles_per_min,
                &format!(
                    "must be in (0, {}] double strokes per minute",
                    number(MAX_CYCLES_PER_MIN)
                ),
            ));
        }
        if let Some(v) = self.speed_m_s
            && !(v > 0.0 && v <= MAX_SPEED_M_S)
        {
            return Err(bad(
                SizingField::Speed,
                v * 1e3,
                &format!("must be in (0, {}] mm/s", number(MAX_SPEED_M_S * 1e3)),
            ));
        }
        self.target.validate()?;
        Ok(())
    }
}

/// Why a cylinder passes or fails (serialised, joined by "; ", as its `reason`).
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// Too small: F is above the largest force its balance holds (just below F_th).
    TooSmall {
        /// F_th = (Ps − Pa)·A1, N.
        theoretical_n: f64,
    },
    /// Too large for the equal-drop balance: it holds only forces above
    /// (Ps − Pa)·(A1 − A2)/2 (where P1 = P2).
    BelowBalance {
        /// The smallest force its balance holds, N (not itself held).
        smallest_n: f64,
    },
    /// The load factor is above the limit.
    LoadFactor {
        /// η = F/F_th.
        load_factor: f64,
        /// The limit.
        limit: f64,
    },
    /// The tuned force loop misses its target (the tuner's reason).
    Target(String),
    /// No controller could be computed (a numerical failure, in words).
    Untunable(String),
    /// The recommendation: passes with the least air.
    Recommended,
    /// No valve of the catalogue gives the required piston speed.
    NoValve {
        /// The required speed, mm/s.
        required_mm_s: f64,
        /// The catalogue's largest valve (by nominal flow) and the speed it gives, mm/s.
        largest: Option<(String, f64)>,
    },
    /// Passes, but uses more air than the recommended cylinder.
    MoreAir {
        /// Air per double stroke beyond the recommended one's, NL.
        extra_nl: f64,
        /// The recommended cylinder.
        than: Dimensions,
    },
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::TooSmall { theoretical_n } => write!(
                f,
                "too small: the force is above its theoretical force (Ps − Pa)·A1 = {} N",
                newtons(*theoretical_n)
            ),
            Reason::BelowBalance { smallest_n } => write!(
                f,
                "too large: its equal-drop balance holds only forces above {} N (P1 = P2)",
                newtons(*smallest_n)
            ),
            Reason::LoadFactor { load_factor, limit } => write!(
                f,
                "load factor {} above the limit {}",
                self::load_factor(*load_factor),
                number(*limit)
            ),
            Reason::Target(t) => write!(f, "settling target missed: {t}"),
            Reason::Untunable(t) => write!(f, "force loop not tunable: {t}"),
            Reason::NoValve {
                required_mm_s,
                largest,
            } => match largest {
                Some((name, v)) => write!(
                    f,
                    "no valve of the catalogue gives {} mm/s: the largest, {name}, gives {} mm/s",
                    mm_per_s(*required_mm_s),
                    mm_per_s(*v)
                ),
                None => f.write_str("no valve: the catalogue is empty"),
            },
            Reason::Recommended => f.write_str(
                "recommended: meets the load factor and the settling target with the least air",
            ),
            Reason::MoreAir { extra_nl, than } => write!(
                f,
                "passes, but uses {} NL more air per double stroke than D = {} mm, L = {} mm",
                figure(*extra_nl, 4, 0.01),
                than.bore_mm,
                than.stroke_mm
            ),
        }
    }
}

/// The reasons as one string, joined by "; ".
fn joined<S: serde::Serializer>(r: &[Reason], s: S) -> std::result::Result<S::Ok, S::Error> {
    let text: Vec<String> = r.iter().map(Reason::to_string).collect();
    s.serialize_str(&text.join("; "))
}

/// One cylinder sized (docs/json.md, `size`). The operating pressures, loop figures and air
/// are `None` for a cylinder that cannot hold the force; the loop figures also when it
/// cannot be tuned.
#[derive(Debug, Clone, Serialize)]
pub struct CylinderSizing {
    /// The cylinder's dimensions, mm.
    #[serde(flatten)]
    pub dims: Dimensions,
    /// F_th = (Ps − Pa)·A1, N.
    #[serde(serialize_with = "crate::num::f64")]
    pub theoretical_force_n: f64,
    /// η = F/F_th.
    #[serde(serialize_with = "crate::num::f64")]
    pub load_factor: f64,
    /// Rodless-chamber pressure that holds F, MPa absolute.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub p1_mpa: Option<f64>,
    /// Rod-chamber pressure that holds F, MPa absolute.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub p2_mpa: Option<f64>,
    /// Settling time of the tuned force loop, s (`None`: does not settle, or not tuned).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub settling_time_s: Option<f64>,
    /// Its overshoot, %.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub overshoot_pct: Option<f64>,
    /// Gain margin of its open loop, dB.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub gain_margin_db: Option<f64>,
    /// Phase margin of its open loop, degrees.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub phase_margin_deg: Option<f64>,
    /// Air per double stroke, NL (ANR).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub air_nl_per_cycle: Option<f64>,
    /// Air per minute at the cycle rate, NL/min (ANR).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub air_nl_per_min: Option<f64>,
    /// The smallest catalogue valve that gives the required speed (`None`: none does, or the
    /// cylinder cannot hold the force).
    pub valve: Option<ValveChoice>,
    /// `true` when it meets the load factor and the settling target.
    pub ok: bool,
    /// Why it fails, or why it passes.
    #[serde(rename = "reason", serialize_with = "joined")]
    pub reasons: Vec<Reason>,
    /// The tuned force loop (`None` when not tuned).
    #[serde(skip)]
    pub tuning: Option<TuningRow>,
}

/// The valve chosen for a cylinder: the smallest of the catalogue whose steady piston speed,
/// fully open at the operating pressures, reaches the required speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValveChoice {
    /// Its name in the catalogue.
    pub name: String,
    /// Its nominal flow, l/min ANR (6 → 5 bar gauge).
    #[serde(serialize_with = "crate::num::f64")]
    pub nominal_flow_l_min: f64,
    /// The speed required, mm/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub required_speed_mm_s: f64,
    /// The steady speed it gives, mm/s ([`steady_speed`]).
    #[serde(serialize_with = "crate::num::f64")]
    pub speed_mm_s: f64,
}

/// The sizing of a set of cylinders (docs/json.md, `size`).
#[derive(Debug, Clone, Serialize)]
pub struct Sizing {
    /// The required force F, N.
    #[serde(serialize_with = "crate::num::f64")]
    pub required_force_n: f64,
    /// The load factor limit.
    #[serde(serialize_with = "crate::num::f64")]
    pub load_factor_limit: f64,
    /// The settling target of the force loop, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub settling_target_s: f64,
    /// Double strokes per minute of `air_nl_per_min`.
    #[serde(serialize_with = "crate::num::f64")]
    pub cycles_per_min: f64,
    /// Supply pressure Ps, MPa absolute.
    #[serde(serialize_with = "crate::num::f64")]
    pub supply_pressure_mpa: f64,
    /// The model variant.
    pub variant: &'static str,
    /// Every cylinder, in the set's order.
    pub cylinders: Vec<CylinderSizing>,
    /// The recommended cylinder (a copy of its row), `None` when none passes.
    pub recommended: Option<CylinderSizing>,
}

/// How many cylinders a limit excludes, and the one that comes nearest to it (its figure).
#[derive(Default)]
struct Tally {
    count: usize,
    nearest: Option<(f64, Dimensions)>,
}

impl Tally {
    /// Count a cylinder; keep it as the nearest when `closer(x, nearest so far)`.
    fn add(&mut self, x: f64, d: Dimensions, closer: fn(f64, f64) -> bool) {
        self.count += 1;
        if self.nearest.is_none_or(|(b, _)| closer(x, b)) {
            self.nearest = Some((x, d));
        }
    }
}

/// "D = 25 mm, d = 10 mm, L = 100 mm".
fn dims_text(d: &Dimensions) -> String {
    format!(
        "D = {} mm, d = {} mm, L = {} mm",
        number(d.bore_mm),
        number(d.rod_mm),
        number(d.stroke_mm)
    )
}

/// What excludes the cylinders of a sizing: a [`Tally`] per limit, from the rows' reasons.
#[derive(Default)]
struct Excluded {
    /// F above (Ps − Pa)·A1; nearest: the largest F_th.
    small: Tally,
    /// F not above the equal-drop balance's smallest force; nearest: the lowest of those.
    large: Tally,
    /// η above the limit; nearest: the lowest η.
    eta: Tally,
    /// The settling target missed.
    target: Tally,
    /// No controller computed.
    untunable: Tally,
    /// No valve fast enough.
    valve: usize,
    /// The largest valve's speed as a share of the required one, at its best: (share,
    /// valve, its speed, the required speed, mm/s, the cylinder).
    valve_nearest: Option<(f64, String, f64, f64, Dimensions)>,
}

impl Excluded {
    fn of(rows: &[CylinderSizing]) -> Excluded {
        let mut x = Excluded::default();
        for r in rows {
            for why in &r.reasons {
                match why {
                    Reason::TooSmall { theoretical_n } => {
                        x.small.add(*theoretical_n, r.dims, |x, b| x > b)
                    }
                    Reason::BelowBalance { smallest_n } => {
                        x.large.add(*smallest_n, r.dims, |x, b| x < b)
                    }
                    Reason::LoadFactor { load_factor, .. } => {
                        x.eta.add(*load_factor, r.dims, |x, b| x < b)
                    }
                    Reason::Target(_) => x.target.add(0.0, r.dims, |_, _| false),
                    Reason::Untunable(_) => x.untunable.add(0.0, r.dims, |_, _| false),
                    Reason::NoValve {
                        required_mm_s,
                        largest,
                    } => {
                        x.valve += 1;
                        if let Some((name, v)) = largest {
                            let share = v / required_mm_s;
                            if x.valve_nearest.as_ref().is_none_or(|b| share > b.0) {
                                x.valve_nearest =
                                    Some((share, name.clone(), *v, *required_mm_s, r.dims));
                            }
                        }
                    }
                    Reason::Recommended | Reason::MoreAir { .. } => {}
                }
            }
        }
        x
    }
}

impl Sizing {
    /// Why no cylinder passes, `None` when one does: each limit that excludes cylinders, as
    /// the rows' reasons give it, with how many it excludes and the cylinder nearest to it (a
    /// force below every equal-drop balance names the lowest force any of them holds, not the
    /// load factor or the settling target, which it never reached).
    pub fn unmet(&self) -> Option<String> {
        if self.recommended.is_some() {
            return None;
        }
        let head = match &self.cylinders[..] {
            [one] => format!("no cylinder passes ({})", dims_text(&one.dims)),
            all => format!("no cylinder of the {} passes", all.len()),
        };
        let parts = Excluded::of(&self.cylinders).parts(self);
        Some(if parts.is_empty() {
            head
        } else {
            format!("{head}: {}", parts.join("; "))
        })
    }
}

impl Excluded {
    /// One phrase per limit that excludes any cylinder of `s`: who, the limit, the nearest.
    fn parts(self, s: &Sizing) -> Vec<String> {
        let n = s.cylinders.len();
        // "it is" for the only cylinder, "all 16 are", "1 is", "4 are".
        let who = |k: usize, one: &str, many: &str| match (n, k) {
            (1, _) => format!("it {one}"),
            _ if k == n => format!("all {n} {many}"),
            (_, 1) => format!("1 {one}"),
            _ => format!("{k} {many}"),
        };
        // Which cylinder a figure is of: implied when there is only one.
        let of = |which: &str, d: &Dimensions| match n {
            1 => String::new(),
            _ => format!(" ({which}, {})", dims_text(d)),
        };
        let f = newtons(s.required_force_n);
        let mut parts = Vec::new();
        let mut each =
            |t: &Tally, one: &str, many: &str, what: &dyn Fn(f64, &Dimensions) -> String| {
                if let (k @ 1.., Some((x, d))) = (t.count, &t.nearest) {
                    parts.push(format!("{} {}", who(k, one, many), what(*x, d)));
                }
            };
        each(&self.small, "is", "are", &|th, d| {
            format!(
                "too small: F = {f} N is above the theoretical force (Ps − Pa)·A1 = {} N{}",
                newtons(th),
                of("the largest", d)
            )
        });
        each(&self.large, "is", "are", &|lo, d| {
            format!(
                "too large: F = {f} N is not above the smallest force the equal-drop balance holds, (Ps − Pa)·(A1 − A2)/2 = {} N (P1 = P2){}",
                newtons(lo),
                of("the lowest", d)
            )
        });
        each(&self.eta, "is", "are", &|x, d| {
            format!(
                "above the load factor limit {}: η = {}{}",
                number(s.load_factor_limit),
                load_factor(x),
                of("the lowest", d)
            )
        });
        each(&self.target, "misses", "miss", &|_, _| {
            format!("the settling target {} s", number(s.settling_target_s))
        });
        each(&self.untunable, "has", "have", &|_, _| {
            "no tunable force loop".into()
        });
        if self.valve > 0 {
            let nearest = self
                .valve_nearest
                .map_or(String::new(), |(_, name, v, req, d)| {
                    format!(
                        ": the largest, {name}, gives {} of {} mm/s{}",
                        mm_per_s(v),
                        mm_per_s(req),
                        of("the nearest", &d)
                    )
                });
            parts.push(format!(
                "{} no valve of the catalogue fast enough{nearest}",
                who(self.valve, "has", "have")
            ));
        }
        parts
    }
}

/// F_th = (Ps − Pa)·A1, N: the force of the rodless chamber at supply against the atmosphere.
pub fn theoretical_force(params: &Params, c: &Cylinder) -> f64 {
    (params.ps() - params.pa()) * c.a1()
}

/// Air per double stroke, NL (ANR), with the chamber pressures `p1`, `p2` (Pa absolute): each
/// stroke fills its chamber, swept and dead volume Ai·(L + l0), from the atmosphere to its
/// pressure (chamber 1 on the extend stroke to P1, chamber 2 on the return to P2) and
/// exhausts the other; the air added, isothermal at T0, as a volume at ANR:
/// V_N = [(P1 − Pa)·A1 + (P2 − Pa)·A2]·(L + l0)/p_N · T_N/T0.
pub fn air_nl_per_cycle(params: &Params, c: &Cylinder, p1: f64, p2: f64) -> f64 {
    let pa = params.pa();
    let pv = ((p1 - pa) * c.a1() + (p2 - pa) * c.a2()) * (c.stroke() + params.dead_length());
    pv / ANR_PRESSURE * (ANR_TEMPERATURE / params.t0()) * 1e3
}

/// Size every cylinder of `cylinders` for `spec` (`params` is `set` resolved), in parallel,
/// each with the smallest valve of `catalogue` that gives the required speed. Refuses a bad
/// spec, and a force above what any of the cylinders can hold (naming the largest and its
/// force).
pub fn size(
    set: &ParamSet,
    params: &Params,
    cylinders: &[Cylinder],
    spec: &Spec,
    catalogue: &[CatalogueValve],
) -> Result<Sizing> {
    check(params, cylinders, spec)?;
    let mut rows = cylinders
        .par_iter()
        .map(|c| size_one(set, params, c, spec, catalogue))
        .collect::<Result<Vec<_>>>()?;
    let recommended = recommend(&mut rows);
    Ok(Sizing {
        required_force_n: spec.force_n,
        load_factor_limit: spec.load_factor,
        settling_target_s: spec.target.settling_time,
        cycles_per_min: spec.cycles_per_min,
        supply_pressure_mpa: params.ps() / 1e6,
        variant: spec.variant.name(),
        cylinders: rows,
        recommended,
    })
}

/// What [`size`] refuses before any tuning: a bad spec ([`Spec::validate`]) and a force
/// above the largest any of `cylinders` holds.
pub fn check(params: &Params, cylinders: &[Cylinder], spec: &Spec) -> Result<()> {
    spec.validate()?;
    reachable(params, cylinders, spec.force_n)
}

/// Refuse a force above the largest any cylinder holds.
fn reachable(params: &Params, cylinders: &[Cylinder], f: f64) -> Result<()> {
    let largest = cylinders.iter().map(|c| (c, load_range(params, c).1)).fold(
        None::<(&Cylinder, f64)>,
        |best, (c, hi)| match best {
            Some((_, b)) if b >= hi => best,
            _ => Some((c, hi)),
        },
    );
    match largest {
        Some((c, hi)) if f > hi => {
            // Two decimals, rounded down (3015.91), as far as they go; six digits below 10 N.
            let top = if hi >= 10.0 {
                number((hi * 100.0).floor() / 100.0)
            } else {
                crate::error::bound(hi, false)
            };
            Err(Error::invalid(
                Param::Sizing(SizingField::Force),
                // 7 significant digits: a force the user wrote prints as written; the Eq. 1
                // force derived from the grinding conditions printed "9.225883353152608e6".
                number(format!("{f:.6e}").parse().unwrap_or(f)),
                format!(
                    "above what any cylinder of the set can give: the largest, D = {} mm, d = {} mm, gives (Ps − Pa)·A1 = {} N at Ps = {} MPa and holds at most {top} N; accepted: (0, {top}] N",
                    super::mm(c.bore()),
                    super::mm(c.rod()),
                    newtons(theoretical_force(params, c)),
                    number(params.ps() / 1e6),
                ),
            ))
        }
        _ => Ok(()),
    }
}

/// One cylinder: its force figures, and where it can hold F its operating point, air use and
/// tuned force loop.
fn size_one(
    set: &ParamSet,
    params: &Params,
    c: &Cylinder,
    spec: &Spec,
    catalogue: &[CatalogueValve],
) -> Result<CylinderSizing> {
    let f = spec.force_n;
    let th = theoretical_force(params, c);
    let mut row = CylinderSizing {
        dims: Dimensions::of(c),
        theoretical_force_n: th,
        load_factor: f / th,
        p1_mpa: None,
        p2_mpa: None,
        settling_time_s: None,
        overshoot_pct: None,
        gain_margin_db: None,
        phase_margin_deg: None,
        air_nl_per_cycle: None,
        air_nl_per_min: None,
        valve: None,
        ok: false,
        reasons: Vec::new(),
        tuning: None,
    };
    let (lo, hi) = load_range(params, c);
    if f > hi {
        row.reasons.push(Reason::TooSmall { theoretical_n: th });
        return Ok(row);
    }
    if f <= lo {
        row.reasons.push(Reason::BelowBalance { smallest_n: lo });
        return Ok(row);
    }
    if row.load_factor > spec.load_factor {
        row.reasons.push(Reason::LoadFactor {
            load_factor: row.load_factor,
            limit: spec.load_factor,
        });
    }
    let p = params_for_load(set, c, f, "--force")?;
    row.p1_mpa = Some(p.p10() / 1e6);
    row.p2_mpa = Some(p.p20() / 1e6);
    let air = air_nl_per_cycle(&p, c, p.p10(), p.p20());
    row.air_nl_per_cycle = Some(air);
    row.air_nl_per_min = Some(air * spec.cycles_per_min);
    match tune_at(&p, c, spec) {
        Ok(t) => {
            row.settling_time_s = t.step_info.settling_time;
            row.overshoot_pct = t.step_info.overshoot;
            row.gain_margin_db = Some(t.margins.gain_margin_db);
            row.phase_margin_deg = Some(t.margins.phase_margin);
            if !t.met {
                row.reasons.push(Reason::Target(t.reason()));
            }
            row.tuning = Some(t);
        }
        Err(e) if e.is_bad_input() => return Err(e),
        Err(e) => row.reasons.push(Reason::Untunable(e.to_string())),
    }
    match choose_valve(catalogue, &p, c, spec.speed_for(c)) {
        Ok(v) => row.valve = Some(v),
        Err(why) => row.reasons.push(why),
    }
    row.ok = row.reasons.is_empty();
    Ok(row)
}

/// The smallest valve of `catalogue` for `speed` (m/s) at the operating point of `p`, or why
/// there is none (with the largest valve's speed).
fn choose_valve(
    catalogue: &[CatalogueValve],
    p: &Params,
    c: &Cylinder,
    speed: f64,
) -> std::result::Result<ValveChoice, Reason> {
    let (p1, p2) = (p.p10(), p.p20());
    match smallest_for_speed(catalogue, p, c, p1, p2, speed) {
        Some((v, reached)) => Ok(ValveChoice {
            name: v.name.clone(),
            nominal_flow_l_min: v.nominal_flow_l_min,
            required_speed_mm_s: speed * 1e3,
            speed_mm_s: reached * 1e3,
        }),
        None => Err(Reason::NoValve {
            required_mm_s: speed * 1e3,
            largest: catalogue
                .iter()
                .max_by(|a, b| a.nominal_flow_l_min.total_cmp(&b.nominal_flow_l_min))
                .map(|v| (v.name.clone(), steady_speed(v, p, c, p1, p2) * 1e3)),
        }),
    }
}

/// The force loop of cylinder `c` at the operating point of `p`, PI-tuned to the target.
fn tune_at(p: &Params, c: &Cylinder, spec: &Spec) -> Result<TuningRow> {
    let plant = CylinderPlant::build(p, *c, spec.variant)?;
    let mut rows = tuned_rows(
        std::slice::from_ref(&plant),
        SIZED_LOOP,
        Form::Pi,
        spec.target,
        None,
        &|| {},
    )?;
    Ok(rows.remove(0))
}

/// Mark the passing row with the least air as recommended (the first of equals), the other
/// passing rows with how much more air they use; a copy of the recommended row.
fn recommend(rows: &mut [CylinderSizing]) -> Option<CylinderSizing> {
    let best = rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.air_nl_per_cycle.filter(|_| r.ok).map(|a| (i, a)))
        .fold(None::<(usize, f64)>, |b, (i, a)| match b {
            Some((_, ba)) if ba <= a => b,
            _ => Some((i, a)),
        })?;
    let than = rows[best.0].dims;
    for (i, r) in rows.iter_mut().enumerate() {
        if i == best.0 {
            r.reasons.push(Reason::Recommended);
        } else if let (true, Some(a)) = (r.ok, r.air_nl_per_cycle) {
            r.reasons.push(Reason::MoreAir {
                extra_nl: a - best.1,
                than,
            });
        }
    }
    Some(rows[best.0].clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grinding::{Conditions, setpoint};
    use std::f64::consts::PI;

    fn spec(force_n: f64) -> Spec {
        Spec {
            force_n,
            load_factor: DYNAMIC_LOAD_FACTOR,
            cycles_per_min: DEFAULT_CYCLES_PER_MIN,
            variant: Variant::Paper,
            target: Target::default(),
            speed_m_s: None,
        }
    }

    /// Every chosen valve gives the speed asked at its cylinder's operating pressures, and
    /// every smaller valve of the catalogue does not (recomputed from the steady speed, for
    /// several required speeds over the whole set).
    #[test]
    fn each_valve_is_the_smallest_that_gives_the_speed() {
        let set = ParamSet::defaults();
        let params = set.resolve().unwrap();
        let cyl = crate::pneumatic::table2(&set).unwrap();
        let cat = generic();
        for speed in [None, Some(0.2), Some(0.8), Some(2.0)] {
            let s = Spec {
                speed_m_s: speed,
                ..spec(373.0)
            };
            let out = size(&set, &params, &cyl, &s, &cat).unwrap();
            for (r, c) in out.cylinders.iter().zip(&cyl) {
                let Some(p1) = r.p1_mpa else { continue };
                let (p1, p2) = (p1 * 1e6, r.p2_mpa.unwrap() * 1e6);
                let p = crate::pneumatic::operating::params_for_load(&set, c, 373.0, "t").unwrap();
                let need = s.speed_for(c);
                let gives = |v: &CatalogueValve| steady_speed(v, &p, c, p1, p2);
                match &r.valve {
                    Some(v) => {
                        let chosen = cat.iter().find(|x| x.name == v.name).unwrap();
                        assert!(
                            gives(chosen) >= need
                                && (v.speed_mm_s - gives(chosen) * 1e3).abs() < 1e-9
                        );
                        for smaller in cat
                            .iter()
                            .filter(|x| x.nominal_flow_l_min < chosen.nominal_flow_l_min)
                        {
                            assert!(gives(smaller) < need, "{} for {:?}", smaller.name, r.dims);
                        }
                    }
                    None => {
                        assert!(cat.iter().all(|x| gives(x) < need));
                        assert!(
                            r.reasons
                                .iter()
                                .any(|w| matches!(w, Reason::NoValve { .. }))
                        );
                        assert!(!r.ok);
                    }
                }
            }
        }
    }

    fn generic() -> Vec<CatalogueValve> {
        crate::pneumatic::catalogue::default().unwrap()
    }

    fn table(force_n: f64) -> Sizing {
        let set = ParamSet::defaults();
        let params = set.resolve().unwrap();
        let cyl = crate::pneumatic::table2(&set).unwrap();
        size(&set, &params, &cyl, &spec(force_n), &generic()).unwrap()
    }

    fn row(s: &Sizing, d: f64, l: f64) -> &CylinderSizing {
        s.cylinders
            .iter()
            .find(|r| r.dims.bore_mm == d && r.dims.stroke_mm == l)
            .unwrap()
    }

    /// The example (Eq. 1): f_r = 0.02 mm, f_av = 1.5 m/min, v_w = 30 m/min give
    /// F_t = 169·0.02^0.62·1.5^0.44·30^0.69 = 169·0.08819·1.1954·10.452 = 186.73 N, and at
    /// ratio 2 F_n = 373.46 N. The default supply is 0.7 MPa absolute, so Ps − Pa = 0.6 MPa:
    /// - D = 25: A1 = π·0.025²/4 = 4.9087e-4 m², F_th = 294.52 N < F: too small;
    /// - D = 32: A1 = 8.0425e-4 m², F_th = 482.55 N, η = 373.46/482.55 = 0.774 > 0.5;
    /// - D = 50: A1 = 1.9635e-3 m², F_th = 1178.10 N, η = 0.317 ≤ 0.5: passes;
    /// - D = 80: A1 = 5.0265e-3 m², F_th = 3015.93 N, η = 0.124: passes, with more air.
    #[test]
    fn the_eq1_example_recommends_d50() {
        let c = Conditions {
            depth_mm: 0.02,
            feed_m_min: 1.5,
            speed_m_min: 30.0,
        };
        let f = setpoint(&c, Some(2.0)).unwrap().normal_n.0;
        assert!((f - 373.46).abs() < 0.01, "{f}");
        let s = table(f);
        let th = |d: f64| 0.6e6 * PI * (d * 1e-3).powi(2) / 4.0;
        for (d, by_hand, eta) in [
            (25.0, 294.52, 1.268),
            (32.0, 482.55, 0.774),
            (50.0, 1178.10, 0.317),
            (80.0, 3015.93, 0.124),
        ] {
            let r = row(&s, d, 100.0);
            assert!((r.theoretical_force_n - th(d)).abs() < 1e-9);
            assert!((r.theoretical_force_n - by_hand).abs() < 0.01, "{d}");
            assert!((r.load_factor - eta).abs() < 1e-3, "{d}: {}", r.load_factor);
        }
        for l in [100.0, 80.0, 50.0, 25.0] {
            let small = row(&s, 25.0, l);
            assert!(!small.ok && matches!(small.reasons[0], Reason::TooSmall { .. }));
            assert_eq!((small.p1_mpa, small.air_nl_per_cycle), (None, None));
            let mid = row(&s, 32.0, l);
            assert!(!mid.ok && matches!(mid.reasons[0], Reason::LoadFactor { .. }));
            // The loop is tuned all the same, and meets the target.
            assert_eq!(mid.reasons.len(), 1, "{:?}", mid.reasons);
            assert!(row(&s, 50.0, l).ok && row(&s, 80.0, l).ok);
        }
        let rec = s.recommended.as_ref().unwrap();
        // The least air among the passing D = 50 and D = 80: the shortest D = 50.
        assert_eq!((rec.dims.bore_mm, rec.dims.stroke_mm), (50.0, 25.0));
        assert_eq!(rec.reasons, [Reason::Recommended]);
        let ts = rec.settling_time_s.unwrap();
        assert!((1.8..=2.0).contains(&ts), "{ts}");
        assert!(matches!(
            row(&s, 80.0, 25.0).reasons[0],
            Reason::MoreAir { .. }
        ));
    }

    /// Air of D = 50/d = 20/L = 25 at F = 373.46 N, by hand:
    /// A1 = 1.963495e-3 m², A2 = π·(0.05² − 0.02²)/4 = 1.649336e-3 m²;
    /// Δp = (0.6e6·A1 − F)/(A1 + A2) = (1178.097 − 373.464)/3.612832e-3 = 222 716 Pa;
    /// P1 − Pa = 0.6e6 − Δp = 377 284 Pa, P2 − Pa = Δp = 222 716 Pa;
    /// (377 284·A1 + 222 716·A2)·(0.025 + 0.003) = (740.80 + 367.33)·0.028 = 31.028 J;
    /// / 100 kPa = 3.1028e-4 m³ = 0.31028 NL per double stroke (T0 = 293.15 K = T_N), and
    /// 3.1028 NL/min at 10 double strokes per minute.
    #[test]
    fn air_use_by_hand() {
        let f = 373.4643;
        let s = table(f);
        let r = row(&s, 50.0, 25.0);
        let a1 = PI * 0.05 * 0.05 / 4.0;
        let a2 = PI * (0.05 * 0.05 - 0.02 * 0.02) / 4.0;
        let dp = (0.6e6 * a1 - f) / (a1 + a2);
        assert!((dp - 222_716.0).abs() < 1.0, "{dp}");
        assert!((r.p1_mpa.unwrap() - (0.7 - dp / 1e6)).abs() < 1e-12);
        assert!((r.p2_mpa.unwrap() - (0.1 + dp / 1e6)).abs() < 1e-12);
        let by_hand = ((0.6e6 - dp) * a1 + dp * a2) * 0.028 / 1e5 * 1e3;
        let air = r.air_nl_per_cycle.unwrap();
        assert!((air - by_hand).abs() < 1e-12, "{air} vs {by_hand}");
        assert!((air - 0.31028).abs() < 1e-4, "{air}");
        assert!((r.air_nl_per_min.unwrap() - 10.0 * air).abs() < 1e-12);
        // Equivalently F + 2·Δp·A2 over the same length: (P1 − Pa)·A1 − (P2 − Pa)·A2 = F.
        let alt = (f + 2.0 * dp * a2) * 0.028 / 1e2;
        assert!((air - alt).abs() < 1e-9, "{alt}");
    }

    #[test]
    fn a_small_force_is_too_small_for_the_large_bore_balance() {
        // D = 80/d = 25 holds only above (Ps − Pa)·(A1 − A2)/2 = 0.6e6·π·0.025²/8 = 147.26 N.
        let s = table(100.0);
        let r = row(&s, 80.0, 100.0);
        assert!(!r.ok);
        match &r.reasons[0] {
            Reason::BelowBalance { smallest_n } => assert!((smallest_n - 147.262).abs() < 1e-3),
            other => panic!("{other:?}"),
        }
        // 100 N on D = 25: η = 100/294.52 = 0.340, passes; it is the recommendation.
        let rec = s.recommended.unwrap();
        assert_eq!(rec.dims.bore_mm, 25.0);
    }

    /// Fixed decimals lose a small figure (1 mN read 0.00 N): below `plain_from`, five
    /// significant digits; 0 and ∞ as themselves.
    #[test]
    fn figures_keep_small_values() {
        assert_eq!(newtons(186.7312), "186.73");
        assert_eq!(newtons(1e-3), "1.0000e-3");
        assert_eq!(newtons(1e-300), "1.0000e-300");
        assert_eq!(newtons(2e9), "2.0000e9");
        assert_eq!(load_factor(0.7738), "0.774");
        assert_eq!(load_factor(1e-3 / 3015.93), "3.3157e-7");
        assert_eq!(mm_per_s(12.5), "12.5");
        assert_eq!(mm_per_s(0.02), "2.0000e-2");
        assert_eq!(figure(0.0, 4, 0.01), "0.0000");
        assert_eq!(figure(f64::INFINITY, 4, 0.01), "inf");
    }

    #[test]
    fn bad_inputs_name_their_parameter() {
        let set = ParamSet::defaults();
        let params = set.resolve().unwrap();
        let cyl = crate::pneumatic::table2(&set).unwrap();
        let run = |s: Spec| size(&set, &params, &cyl, &s, &generic()).unwrap_err();
        let param = |e: &Error| match e {
            Error::Input(crate::error::InputError::Invalid { param, .. }) => *param,
            other => panic!("{other:?}"),
        };
        for f in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            let e = run(spec(f));
            assert_eq!(param(&e), Param::Sizing(SizingField::Force), "{e}");
        }
        for lf in [0.0, -0.1, 1.5, f64::NAN] {
            let e = run(Spec {
                load_factor: lf,
                ..spec(373.0)
            });
            assert_eq!(param(&e), Param::Sizing(SizingField::LoadFactor), "{e}");
        }
        for cr in [0.0, 2e4, f64::NAN] {
            let e = run(Spec {
                cycles_per_min: cr,
                ..spec(373.0)
            });
            assert_eq!(param(&e), Param::Sizing(SizingField::CycleRate), "{e}");
        }
        // Above what D = 80 can give: named, with its force.
        let e = run(spec(5000.0)).to_string();
        assert!(
            e.contains("D = 80 mm") && e.contains("3015.93 N") && e.contains("(0, 3015.91]"),
            "{e}"
        );
        // Between the largest held force and F_th (a ppm band) is still refused.
        assert!(size(&set, &params, &cyl, &spec(3015.925), &generic()).is_err());
    }

    #[test]
    fn a_missed_settling_target_fails_with_the_tuners_reason() {
        let set = ParamSet::defaults();
        let params = set.resolve().unwrap();
        let c = [Cylinder::from_mm(50.0, 20.0, 100.0).unwrap()];
        let s = Spec {
            target: Target {
                settling_time: 1e-4,
                ..Target::default()
            },
            ..spec(373.0)
        };
        let out = size(&set, &params, &c, &s, &generic()).unwrap();
        let r = &out.cylinders[0];
        assert!(!r.ok && out.recommended.is_none());
        assert!(matches!(r.reasons[0], Reason::Target(_)), "{:?}", r.reasons);
        let json = serde_json::to_value(&out).unwrap();
        assert!(json["recommended"].is_null());
        assert!(
            json["cylinders"][0]["reason"]
                .as_str()
                .unwrap()
                .starts_with("settling target missed: infeasible")
        );
    }
}
