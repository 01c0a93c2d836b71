//! The parameter set of Table 1 and the cylinders of Table 2.
//!
//! Two layers, as in ripgrep's flags → config split:
//! - [`ParamSet`]: the user-facing keyed set (units in the key names, mm/MPa at the edge), with
//!   unit and provenance per value. Its defaults come from `data/default_params.json`, compiled
//!   in by `build.rs`, so that file is the one source of truth.
//! - [`Params`]: the validated, SI-unit values the model computes with. The only way to get one
//!   is [`ParamSet::resolve`], so every `Params` in the program has passed validation once.

use super::valve::ValveModel;
use crate::error::{Dimension, Error, InputError, Param, Result};

/// One default entry, as compiled from `data/default_params.json`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DefaultEntry {
    pub key: &'static str,
    pub value: Option<f64>,
    pub unit: &'static str,
    pub symbol: &'static str,
    pub source: &'static str,
}

include!(concat!(env!("OUT_DIR"), "/default_params.rs"));

/// How a scalar parameter is checked when it enters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Accepted {
    /// x > 0.
    Positive,
    /// x ≥ 0.
    NonNegative,
    /// lo < x ≤ hi.
    LeftOpen(f64, f64),
    /// lo < x < hi.
    Open(f64, f64),
    /// lo ≤ x ≤ hi: a physical range, so that no coefficient computed from the value can
    /// overflow or vanish in f64.
    Closed(f64, f64),
}

impl Accepted {
    /// `true` when `x` is finite and in the range.
    pub fn check(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Accepted::Positive => x > 0.0,
                Accepted::NonNegative => x >= 0.0,
                Accepted::LeftOpen(lo, hi) => x > lo && x <= hi,
                Accepted::Open(lo, hi) => x > lo && x < hi,
                Accepted::Closed(lo, hi) => x >= lo && x <= hi,
            }
    }

    /// Human-readable statement of the accepted range.
    pub fn describe(self) -> String {
        let n = crate::error::number;
        match self {
            Accepted::Positive => "must be a finite number > 0".into(),
            Accepted::NonNegative => "must be a finite number >= 0".into(),
            Accepted::LeftOpen(lo, hi) => format!("must be in ({}, {}]", n(lo), n(hi)),
            Accepted::Open(lo, hi) => format!("must be in ({}, {})", n(lo), n(hi)),
            Accepted::Closed(lo, hi) => format!("must be in [{}, {}]", n(lo), n(hi)),
        }
    }

    /// [`Accepted::describe`] with the unit, as printed in errors ("must be in [0.001,
    /// 10000] kg"); dimensionless units are left out.
    pub fn describe_in(self, unit: &str) -> String {
        let d = self.describe();
        if unit == "1"
            || unit.is_empty()
            || matches!(self, Accepted::Positive | Accepted::NonNegative)
        {
            d
        } else {
            format!("{d} {unit}")
        }
    }
}

/// Defines [`ParamKey`] from one list of variants and key texts.
macro_rules! param_keys {
    ($($(#[$doc:meta])* $v:ident = $k:literal,)*) => {
        /// A scalar of the parameter set (Table 1), by its params-file key: `Display` and
        /// [`ParamKey::as_str`] give the key as params files, JSON and messages spell it.
        /// [`SPECS`] is written in these keys, in the same order (a test checks it).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ParamKey {
            $($(#[$doc])* $v,)*
        }

        impl ParamKey {
            /// Every key, in the order of [`SPECS`].
            pub const ALL: &'static [ParamKey] = &[$(ParamKey::$v,)*];

            /// The key as params files spell it, e.g. `supply_pressure_mpa`.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(ParamKey::$v => $k,)*
                }
            }
        }
    };
}

param_keys! {
    /// Gas constant R, J/(kg·K).
    GasConstant = "gas_constant_j_per_kg_k",
    /// Isentropic index k.
    IsentropicIndex = "isentropic_index",
    /// Temperature T0, K.
    Temperature = "temperature_k",
    /// Supply pressure Ps, MPa absolute.
    SupplyPressure = "supply_pressure_mpa",
    /// Atmospheric pressure Pa, MPa absolute.
    AtmosphericPressure = "atmospheric_pressure_mpa",
    /// Pressure drop Δp across each metering edge at balance, MPa.
    BalancePressureDrop = "balance_pressure_drop_mpa",
    /// Rodless-chamber pressure P10 at balance, MPa absolute (derived when null).
    RodlessPressure = "rodless_pressure_mpa",
    /// Rod-chamber pressure P20 at balance, MPa absolute (derived when null).
    RodPressure = "rod_pressure_mpa",
    /// Moving mass M, kg.
    LoadMass = "load_mass_kg",
    /// Flow coefficient μ.
    FlowCoefficient = "flow_coefficient",
    /// Spool diameter d_v, mm.
    SpoolDiameter = "spool_diameter_mm",
    /// Valve gain K_u, m/V.
    ValveGain = "valve_gain_m_per_v",
    /// Viscous damping f, N·s/m.
    ViscousDamping = "viscous_damping_n_s_per_m",
    /// Coulomb friction F_f, N.
    Friction = "friction_n",
    /// Valve voltage limit u_max, V.
    ValveVoltageLimit = "valve_voltage_limit_v",
    /// Dead length l0 of ports and tubing, mm.
    DeadLength = "dead_length_mm",
    /// Polytropic index n of the air spring (k when null).
    PolytropicIndex = "polytropic_index",
    /// Contact stiffness Ke, N/m.
    ContactStiffness = "contact_stiffness_n_per_m",
    /// Contact damping Ce, N·s/m.
    ContactDamping = "contact_damping_n_s_per_m",
    /// Force-sensor gain K_s, V/N.
    ForceSensorGain = "force_sensor_gain_v_per_n",
    /// Approach gap g to the housing, mm.
    ApproachGap = "approach_gap_mm",
    /// ISO 6358 sonic conductance C at full opening, m³/(s·Pa) ANR (derived when null).
    SonicConductance = "sonic_conductance_m3_per_s_pa",
    /// ISO 6358 critical pressure ratio b (k's critical ratio when null).
    CriticalPressureRatio = "critical_pressure_ratio",
    /// ISO 6358 subsonic index m.
    SubsonicIndex = "subsonic_index",
}

impl ParamKey {
    /// The key spelt `key`, if it is one.
    pub fn from_key(key: &str) -> Option<ParamKey> {
        ParamKey::ALL.iter().copied().find(|k| k.as_str() == key)
    }

    /// Its schema in [`SPECS`].
    pub fn spec(self) -> &'static ParamSpec {
        // SPECS lists every key once, in the order of ALL (checked at compile time below).
        &SPECS[self as usize]
    }
}

// SPECS lists every key once, in the order of ParamKey::ALL, each spelt as its key: checked
// when the crate compiles, so the two lists cannot drift.
const _: () = {
    assert!(SPECS.len() == ParamKey::ALL.len());
    let mut i = 0;
    while i < SPECS.len() {
        assert!(SPECS[i].param as usize == i);
        assert!(same_str(SPECS[i].key, SPECS[i].param.as_str()));
        i += 1;
    }
};

/// `a == b`, usable in a constant.
const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl std::fmt::Display for ParamKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The schema of one scalar parameter: key, unit at the edge, factor to SI, accepted range.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The parameter.
    pub param: ParamKey,
    /// Key in params files and JSON, carrying its unit in the name (`param.as_str()`).
    pub key: &'static str,
    /// The unit of the key's value (must match the data file's `unit`).
    pub unit: &'static str,
    /// Multiply the key's value by this to get SI.
    pub to_si: f64,
    /// The accepted range of the key's value.
    pub accepted: Accepted,
    /// `true` if the value may be `null` (derived from other parameters).
    pub optional: bool,
}

/// The scalar parameters, in the order they are printed.
pub const SPECS: &[ParamSpec] = &[
    // The ranges are physical (a gas, a workshop, a valve), wide enough for any real rig,
    // and narrow enough that every derived coefficient stays finite and non-zero in f64
    // (docs/paper.md, "Accepted ranges").
    spec(
        ParamKey::GasConstant,
        "J/(kg·K)",
        1.0,
        Accepted::Closed(10.0, 1e5),
    ),
    spec(
        ParamKey::IsentropicIndex,
        "1",
        1.0,
        Accepted::LeftOpen(1.0, 5.0 / 3.0),
    ),
    spec(
        ParamKey::Temperature,
        "K",
        1.0,
        Accepted::Closed(10.0, 2000.0),
    ),
    spec(
        ParamKey::SupplyPressure,
        "MPa (absolute)",
        1e6,
        Accepted::Closed(1e-3, 100.0),
    ),
    spec(
        ParamKey::AtmosphericPressure,
        "MPa (absolute)",
        1e6,
        Accepted::Closed(1e-3, 100.0),
    ),
    spec(
        ParamKey::BalancePressureDrop,
        "MPa",
        1e6,
        Accepted::Closed(1e-6, 100.0),
    ),
    ParamSpec {
        optional: true,
        ..spec(
            ParamKey::RodlessPressure,
            "MPa (absolute)",
            1e6,
            Accepted::Closed(1e-3, 100.0),
        )
    },
    ParamSpec {
        optional: true,
        ..spec(
            ParamKey::RodPressure,
            "MPa (absolute)",
            1e6,
            Accepted::Closed(1e-3, 100.0),
        )
    },
    spec(ParamKey::LoadMass, "kg", 1.0, Accepted::Closed(1e-3, 1e4)),
    spec(
        ParamKey::FlowCoefficient,
        "1",
        1.0,
        Accepted::Closed(1e-3, 1.0),
    ),
    spec(
        ParamKey::SpoolDiameter,
        "mm",
        1e-3,
        Accepted::Closed(0.1, 100.0),
    ),
    spec(ParamKey::ValveGain, "m/V", 1.0, Accepted::Closed(1e-9, 1.0)),
    spec(
        ParamKey::ViscousDamping,
        "N·s/m",
        1.0,
        Accepted::Closed(0.0, 1e7),
    ),
    spec(ParamKey::Friction, "N", 1.0, Accepted::Closed(0.0, 1e6)),
    spec(
        ParamKey::ValveVoltageLimit,
        "V",
        1.0,
        Accepted::Closed(1e-3, 1e3),
    ),
    // A dead volume of zero would let a chamber vanish at the end of the stroke (the
    // nonlinear model divides by the volume), so the range starts at 1 µm.
    spec(
        ParamKey::DeadLength,
        "mm",
        1e-3,
        Accepted::Closed(1e-3, 1e4),
    ),
    ParamSpec {
        optional: true,
        // From isothermal (1) to the largest isentropic index accepted for k.
        ..spec(
            ParamKey::PolytropicIndex,
            "1",
            1.0,
            Accepted::Closed(1.0, 5.0 / 3.0),
        )
    },
    // Contact with the housing (docs/model.md, "Contact"): F_c = Ke·δ + Ce·δ̇ for δ > 0.
    // A stiffness of zero would leave no contact to measure, so its range starts at 1 N/m.
    spec(
        ParamKey::ContactStiffness,
        "N/m",
        1.0,
        Accepted::Closed(1.0, 1e12),
    ),
    spec(
        ParamKey::ContactDamping,
        "N·s/m",
        1.0,
        Accepted::Closed(0.0, 1e8),
    ),
    spec(
        ParamKey::ForceSensorGain,
        "V/N",
        1.0,
        Accepted::Closed(1e-9, 1e3),
    ),
    spec(
        ParamKey::ApproachGap,
        "mm",
        1e-3,
        Accepted::Closed(0.0, 1e4),
    ),
    // The ISO 6358 valve (docs/model.md, "ISO 6358 valve"): C from a pinhole (1e-13
    // m³/(s·Pa) = 0.01 l/(s·bar)·1e-3) to a large process valve (1e-4 = 10⁴ l/(s·bar)).
    ParamSpec {
        optional: true,
        ..spec(
            ParamKey::SonicConductance,
            "m³/(s·Pa) ANR",
            1.0,
            Accepted::Closed(1e-13, 1e-4),
        )
    },
    ParamSpec {
        optional: true,
        ..spec(
            ParamKey::CriticalPressureRatio,
            "1",
            1.0,
            Accepted::Open(0.0, 1.0),
        )
    },
    // m > 0; above 10 the subsonic branch is a step, no valve is measured so.
    spec(
        ParamKey::SubsonicIndex,
        "1",
        1.0,
        Accepted::LeftOpen(0.0, 10.0),
    ),
];

const fn spec(param: ParamKey, unit: &'static str, to_si: f64, accepted: Accepted) -> ParamSpec {
    ParamSpec {
        param,
        key: param.as_str(),
        unit,
        to_si,
        accepted,
        optional: false,
    }
}

/// The smallest pressure drop across a metering edge at balance, relative to its upstream
/// pressure (1 ppm).
pub const MIN_EDGE_DROP: f64 = 1e-6;

/// The keys of the cylinder table, accepted beside the scalar keys.
pub const CYLINDER_KEYS: &[&str] = &["cylinders", "bores", "strokes_mm", "bore_mm", "rod_mm"];

/// Where a value came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// The built-in default (`data/default_params.json`).
    Default,
    /// Overridden by the user; the string says where (e.g. the params file's path).
    Override(String),
}

/// One scalar entry of a [`ParamSet`].
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Key, with its unit in the name.
    pub key: &'static str,
    /// Value in the key's unit; `None` for a derived value.
    pub value: Option<f64>,
    /// Unit of `value`.
    pub unit: &'static str,
    /// Symbol in the paper.
    pub symbol: &'static str,
    /// Provenance of the default value.
    pub source: &'static str,
    /// Default or overridden.
    pub origin: Origin,
}

/// Serialised as in `params --json`: `"default"` or `"override: <where>"`.
impl serde::Serialize for Origin {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Origin::Default => s.serialize_str("default"),
            Origin::Override(f) => s.collect_str(&format_args!("override: {f}")),
        }
    }
}

/// A bore with its piston rod, in mm (one row of Table 2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BoreRod {
    /// Cylinder bore D, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub bore_mm: f64,
    /// Piston-rod diameter d, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub rod_mm: f64,
}

/// The user-facing, keyed parameter set: defaults plus overrides, not yet validated as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    entries: Vec<Entry>,
    /// Table 2: bores with their rods.
    pub bores: Vec<BoreRod>,
    /// Table 2: strokes, mm.
    pub strokes_mm: Vec<f64>,
    /// Where the cylinder table came from.
    pub cylinders_origin: Origin,
    /// The valve's flow law (`--valve-model`), carried into [`Params`] by
    /// [`ParamSet::resolve`].
    pub valve_model: ValveModel,
}

impl Default for ParamSet {
    fn default() -> Self {
        Self::defaults()
    }
}

impl ParamSet {
    /// The built-in default set (the reconstruction of Tables 1–2 in docs/paper.md).
    pub fn defaults() -> ParamSet {
        let entries = SPECS
            .iter()
            .map(|s| {
                // build.rs compiled the data file; a key missing there is caught by a unit test.
                let d = DEFAULT_PARAMETERS.iter().find(|d| d.key == s.key);
                Entry {
                    key: s.key,
                    value: d.and_then(|d| d.value),
                    unit: d.map_or(s.unit, |d| d.unit),
                    symbol: d.map_or("", |d| d.symbol),
                    source: d.map_or("", |d| d.source),
                    origin: Origin::Default,
                }
            })
            .collect();
        ParamSet {
            entries,
            bores: DEFAULT_BORES
                .iter()
                .map(|&(bore_mm, rod_mm)| BoreRod { bore_mm, rod_mm })
                .collect(),
            strokes_mm: DEFAULT_STROKES_MM.to_vec(),
            cylinders_origin: Origin::Default,
            valve_model: ValveModel::Sanville,
        }
    }

    /// Provenance of the default cylinder table.
    pub fn cylinders_source() -> &'static str {
        CYLINDERS_SOURCE
    }

    /// The scalar entries in print order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The value of a key (in the key's unit), `None` when derived.
    pub fn get(&self, key: &str) -> Result<Option<f64>> {
        self.entries
            .iter()
            .find(|e| e.key == key)
            .map(|e| e.value)
            .ok_or_else(|| unknown_key(key))
    }

    /// Override one scalar parameter. `None` is accepted only for derived parameters.
    /// The value is range-checked here; relations between parameters are checked by
    /// [`ParamSet::resolve`].
    pub fn set(&mut self, key: &str, value: Option<f64>, origin: Origin) -> Result<()> {
        let spec = SPECS
            .iter()
            .find(|s| s.key == key)
            .ok_or_else(|| unknown_key(key))?;
        match value {
            None if !spec.optional => {
                return Err(Error::invalid(
                    Param::Scalar(spec.param),
                    "null",
                    format!(
                        "a value is required: {}",
                        spec.accepted.describe_in(spec.unit)
                    ),
                ));
            }
            Some(x) if !spec.accepted.check(x) => {
                return Err(Error::invalid(
                    Param::Scalar(spec.param),
                    crate::error::number(x),
                    format!("out of range: {}", spec.accepted.describe_in(spec.unit)),
                ));
            }
            _ => {}
        }
        if let Some(e) = self.entries.iter_mut().find(|e| e.key == key) {
            e.value = value;
            e.origin = origin;
        }
        Ok(())
    }

    /// Replace the cylinder table (Table 2). Each bore/rod pair and stroke is validated, and
    /// the table is de-duplicated: a bore or stroke listed twice is kept once (first
    /// occurrence, order preserved), so nothing downstream computes or plots a cylinder twice.
    /// A bore listed twice with two different rods is refused, since the rod it means is
    /// ambiguous.
    pub fn set_cylinders(
        &mut self,
        bores: Option<Vec<BoreRod>>,
        strokes_mm: Option<Vec<f64>>,
        origin: Origin,
    ) -> Result<()> {
        if let Some(b) = bores {
            if b.is_empty() {
                return Err(invalid(Param::Bores, "[]", "must list at least one bore"));
            }
            let mut unique: Vec<BoreRod> = Vec::with_capacity(b.len());
            for (i, br) in b.iter().enumerate() {
                crate::pneumatic::Cylinder::from_mm_named(
                    br.bore_mm,
                    br.rod_mm,
                    crate::pneumatic::STROKE_RANGE_MM.0,
                    [
                        Param::TableBore(i),
                        Param::TableRod(i),
                        Param::Cylinder(Dimension::Stroke),
                    ],
                )?;
                match unique.iter().find(|u| same_mm(u.bore_mm, br.bore_mm)) {
                    Some(u) if same_mm(u.rod_mm, br.rod_mm) => {}
                    Some(u) => {
                        return Err(invalid(
                            Param::TableRod(i),
                            crate::error::number(br.rod_mm),
                            &format!(
                                "bore_mm = {} is listed twice, with rods {} and {} mm: list each bore once",
                                crate::error::number(br.bore_mm),
                                crate::error::number(u.rod_mm),
                                crate::error::number(br.rod_mm)
                            ),
                        ));
                    }
                    None => unique.push(*br),
                }
            }
            self.bores = unique;
        }
        if let Some(s) = strokes_mm {
            if s.is_empty() {
                return Err(invalid(
                    Param::Strokes,
                    "[]",
                    "must list at least one stroke",
                ));
            }
            let mut unique: Vec<f64> = Vec::with_capacity(s.len());
            for (i, &l) in s.iter().enumerate() {
                crate::pneumatic::check_dimension(
                    Param::TableStroke(i),
                    l,
                    crate::pneumatic::STROKE_RANGE_MM,
                )?;
                if !unique.iter().any(|&u| same_mm(u, l)) {
                    unique.push(l);
                }
            }
            self.strokes_mm = unique;
        }
        self.cylinders_origin = origin;
        Ok(())
    }

    /// The rod that Table 2 pairs with a bore, if the bore is in the table.
    pub fn rod_for_bore(&self, bore_mm: f64) -> Option<f64> {
        self.bores
            .iter()
            .find(|b| (b.bore_mm - bore_mm).abs() <= 1e-9 * bore_mm.abs())
            .map(|b| b.rod_mm)
    }

    /// Validate the whole set once and convert it to SI.
    pub fn resolve(&self) -> Result<Params> {
        self.check_ranges()?;
        let b = self.balance()?;
        b.check_order()?;
        b.check_edges()?;
        Ok(Params {
            gas_constant: self.req(ParamKey::GasConstant)?,
            k: self.req(ParamKey::IsentropicIndex)?,
            t0: self.req(ParamKey::Temperature)?,
            balance: b,
            mass: self.req(ParamKey::LoadMass)?,
            flow_coefficient: self.req(ParamKey::FlowCoefficient)?,
            spool_diameter: self.req(ParamKey::SpoolDiameter)?,
            valve_gain: self.req(ParamKey::ValveGain)?,
            damping: self.req(ParamKey::ViscousDamping)?,
            friction: self.req(ParamKey::Friction)?,
            voltage_limit: self.req(ParamKey::ValveVoltageLimit)?,
            dead_length: self.req(ParamKey::DeadLength)?,
            polytropic_index: self.si(ParamKey::PolytropicIndex)?,
            contact_stiffness: self.req(ParamKey::ContactStiffness)?,
            contact_damping: self.req(ParamKey::ContactDamping)?,
            force_sensor_gain: self.req(ParamKey::ForceSensorGain)?,
            approach_gap: self.req(ParamKey::ApproachGap)?,
            valve_model: self.valve_model,
            sonic_conductance: self.si(ParamKey::SonicConductance)?,
            critical_pressure_ratio: self.si(ParamKey::CriticalPressureRatio)?,
            subsonic_index: self.req(ParamKey::SubsonicIndex)?,
        })
    }

    /// A parameter's value in SI (`None` when it is null).
    fn si(&self, key: ParamKey) -> Result<Option<f64>> {
        Ok(self.get(key.as_str())?.map(|v| v * key.spec().to_si))
    }

    /// A parameter's value in SI, an error when it is null.
    fn req(&self, key: ParamKey) -> Result<f64> {
        self.si(key)?
            .ok_or_else(|| invalid(Param::Scalar(key), "null", "a value is required"))
    }

    /// Every scalar against its accepted range.
    ///
    /// Every scalar was range-checked on entry, but a default could have been edited in the
    /// data file: check again here so that resolve() alone guarantees validity.
    fn check_ranges(&self) -> Result<()> {
        for e in &self.entries {
            if let (Some(spec), Some(v)) = (SPECS.iter().find(|s| s.key == e.key), e.value)
                && !spec.accepted.check(v)
            {
                return Err(invalid(
                    Param::Scalar(spec.param),
                    crate::error::number(v),
                    &format!("out of range: {}", spec.accepted.describe_in(spec.unit)),
                ));
            }
        }
        Ok(())
    }

    /// The balance pressures in Pa, P10 and P20 derived from Ps, Pa and Δp when not given;
    /// an error when the supply does not exceed the atmosphere.
    fn balance(&self) -> Result<Balance> {
        let ps = self.req(ParamKey::SupplyPressure)?;
        let pa = self.req(ParamKey::AtmosphericPressure)?;
        let dp = self.req(ParamKey::BalancePressureDrop)?;
        if ps <= pa {
            return Err(invalid(
                Param::Scalar(ParamKey::SupplyPressure),
                mpa(ps),
                &format!("must exceed atmospheric_pressure_mpa = {} MPa", mpa(pa)),
            ));
        }
        let (p10, p10_derived) = match self.si(ParamKey::RodlessPressure)? {
            Some(p) => (p, false),
            None => (ps - dp, true),
        };
        let (p20, p20_derived) = match self.si(ParamKey::RodPressure)? {
            Some(p) => (p, false),
            None => (pa + dp, true),
        };
        Ok(Balance {
            ps,
            pa,
            dp,
            p10,
            p20,
            p10_derived,
            p20_derived,
        })
    }

    /// The error for a key that is not a parameter, with the nearest valid key.
    pub fn unknown_key(key: &str) -> Error {
        unknown_key(key)
    }

    /// The nearest valid key to `key`, if one is reasonably close.
    pub fn suggest(key: &str) -> Option<String> {
        SPECS
            .iter()
            .map(|s| s.key)
            .chain(CYLINDER_KEYS.iter().copied())
            .map(|k| {
                (
                    strsim::damerau_levenshtein(key.rsplit('.').next().unwrap_or(key), k),
                    k,
                )
            })
            .filter(|&(d, k)| d <= (k.len() / 3).max(2) || k.contains(key) && key.len() >= 3)
            .min_by_key(|&(d, _)| d)
            .map(|(_, k)| k.to_string())
    }
}

/// A pressure in Pa as the number of MPa the user wrote, for error messages.
fn mpa(x: f64) -> String {
    crate::error::number(x / 1e6)
}

/// The balance pressures of a parameter set, SI (in [`Params`] once their order and edges are
/// checked).
#[derive(Debug, Clone, PartialEq)]
struct Balance {
    /// Supply pressure Ps (the paper's P_p), Pa absolute.
    ps: f64,
    /// Atmospheric pressure Pa (the paper's P_k), Pa absolute.
    pa: f64,
    /// Pressure drop across the valve port at balance, Pa.
    dp: f64,
    /// Rodless-chamber pressure at balance P10, Pa absolute.
    p10: f64,
    /// Rod-chamber pressure at balance P20, Pa absolute.
    p20: f64,
    /// `true` when P10 was derived as Ps − Δp.
    p10_derived: bool,
    /// `true` when P20 was derived as Pa + Δp.
    p20_derived: bool,
}

impl Balance {
    /// The name an error about P10 gives: the key, and how it was derived if it was.
    fn name10(&self) -> Param {
        if self.p10_derived {
            Param::Derived {
                key: ParamKey::RodlessPressure,
                from: "supply_pressure_mpa − balance_pressure_drop_mpa",
            }
        } else {
            Param::Scalar(ParamKey::RodlessPressure)
        }
    }

    /// The name an error about P20 gives: the key, and how it was derived if it was.
    fn name20(&self) -> Param {
        if self.p20_derived {
            Param::Derived {
                key: ParamKey::RodPressure,
                from: "atmospheric_pressure_mpa + balance_pressure_drop_mpa",
            }
        } else {
            Param::Scalar(ParamKey::RodPressure)
        }
    }

    /// Pa < P20 < P10 < Ps, the error naming the key that breaks it.
    fn check_order(&self) -> Result<()> {
        let (ps, pa, dp, p10, p20) = (self.ps, self.pa, self.dp, self.p10, self.p20);
        let (name10, name20) = (self.name10(), self.name20());
        let order = format!(
            "the balance pressures must satisfy Pa < P20 < P10 < Ps (Pa = {} MPa, Ps = {} MPa)",
            mpa(pa),
            mpa(ps)
        );
        if p20 <= pa {
            return Err(invalid(name20, mpa(p20), &order));
        }
        if p10 >= ps {
            return Err(invalid(name10, mpa(p10), &order));
        }
        if p10 <= p20 {
            let (culprit, value) = if self.p10_derived && self.p20_derived {
                (Param::Scalar(ParamKey::BalancePressureDrop), mpa(dp))
            } else {
                (name10, mpa(p10))
            };
            return Err(invalid(
                culprit,
                value,
                &format!(
                    "{order}; here P10 = {} MPa is not above P20 = {} MPa",
                    mpa(p10),
                    mpa(p20)
                ),
            ));
        }
        Ok(())
    }

    /// Each metering edge needs a pressure drop that f64 resolves: as P_d/P_u → 1, Φ → 0
    /// and dΦ/dr → −∞, and a ratio that rounds to 1 would give K1 = 0 and a NaN K2.
    fn check_edges(&self) -> Result<()> {
        let (ps, pa, dp, p10, p20) = (self.ps, self.pa, self.dp, self.p10, self.p20);
        let edge = |drop: f64, up: f64| drop >= MIN_EDGE_DROP * up;
        if !edge(ps - p10, ps) {
            let (name, value) = if self.p10_derived {
                (Param::Scalar(ParamKey::BalancePressureDrop), mpa(dp))
            } else {
                (self.name10(), mpa(p10))
            };
            return Err(invalid(
                name,
                value,
                &format!(
                    "the supply edge needs P10 below Ps = {} MPa by at least 1 ppm of Ps",
                    mpa(ps)
                ),
            ));
        }
        if !edge(p20 - pa, p20) {
            let (name, value) = if self.p20_derived {
                (Param::Scalar(ParamKey::BalancePressureDrop), mpa(dp))
            } else {
                (self.name20(), mpa(p20))
            };
            return Err(invalid(
                name,
                value,
                &format!(
                    "the exhaust edge needs P20 above Pa = {} MPa by at least 1 ppm of P20",
                    mpa(pa)
                ),
            ));
        }
        Ok(())
    }
}

fn unknown_key(key: &str) -> Error {
    InputError::UnknownParameter {
        key: key.into(),
        suggestion: ParamSet::suggest(key),
    }
    .into()
}

/// Two lengths in mm that name the same size (as [`ParamSet::rod_for_bore`] compares).
fn same_mm(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn invalid(param: Param, value: impl std::fmt::Display, accepted: &str) -> Error {
    Error::invalid(param, value.to_string(), accepted)
}

/// The validated parameter set in SI units (Table 1). Obtained only from [`ParamSet::resolve`]
/// (and [`Params::with_damping`]); its fields are private and read through the accessors of the
/// same names, so every `Params` in the program has passed validation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Params {
    /// Gas constant R, J/(kg·K) (Eq. 3).
    gas_constant: f64,
    /// Isentropic index k (Eq. 6).
    k: f64,
    /// Temperature T0, K (Eq. 9).
    t0: f64,
    /// The supply, atmospheric and balance pressures, their order and edges checked.
    balance: Balance,
    /// Moving mass M, kg (Eq. 19).
    mass: f64,
    /// Flow coefficient μ (Eq. 12).
    flow_coefficient: f64,
    /// Valve spool diameter d_v, m (ω = π·d_v, Eq. 13; erratum 4).
    spool_diameter: f64,
    /// Valve gain K_u, m/V (x_v = K_u·u, Eq. 16).
    valve_gain: f64,
    /// Viscous damping f, N·s/m (Eq. 19).
    damping: f64,
    /// Coulomb friction F_f, N (Eq. 19; dropped in the transfer functions).
    friction: f64,
    /// Valve voltage range ±u_max, V.
    voltage_limit: f64,
    /// Dead length l0, m: each chamber's dead volume is V0i = Ai·l0.
    dead_length: f64,
    /// Polytropic index n of the volume term; `None` means n = k.
    polytropic_index: Option<f64>,
    /// Contact stiffness Ke, N/m (workpiece, wheel and mount in series).
    contact_stiffness: f64,
    /// Contact damping Ce, N·s/m.
    contact_damping: f64,
    /// Force-sensor gain K_s, V/N (the force loop's feedback).
    force_sensor_gain: f64,
    /// Approach gap before contact, m.
    approach_gap: f64,
    /// The valve's flow law.
    valve_model: ValveModel,
    /// ISO 6358 sonic conductance C, m³/(s·Pa) ANR; `None`: the Sanville valve's equivalent.
    sonic_conductance: Option<f64>,
    /// ISO 6358 critical ratio b; `None`: k's critical ratio.
    critical_pressure_ratio: Option<f64>,
    /// ISO 6358 subsonic index m.
    subsonic_index: f64,
}

impl Params {
    /// Gas constant R, J/(kg·K) (Eq. 3).
    pub fn gas_constant(&self) -> f64 {
        self.gas_constant
    }

    /// Isentropic index k (Eq. 6).
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Temperature T0, K (Eq. 9).
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Supply pressure Ps (the paper's P_p), Pa absolute.
    pub fn ps(&self) -> f64 {
        self.balance.ps
    }

    /// Atmospheric pressure Pa (the paper's P_k), Pa absolute.
    pub fn pa(&self) -> f64 {
        self.balance.pa
    }

    /// Pressure drop across the valve port at balance, Pa.
    pub fn dp(&self) -> f64 {
        self.balance.dp
    }

    /// Rodless-chamber pressure at balance P10, Pa absolute.
    pub fn p10(&self) -> f64 {
        self.balance.p10
    }

    /// Rod-chamber pressure at balance P20, Pa absolute.
    pub fn p20(&self) -> f64 {
        self.balance.p20
    }

    /// `true` when P10 was derived as Ps − Δp.
    pub fn p10_derived(&self) -> bool {
        self.balance.p10_derived
    }

    /// `true` when P20 was derived as Pa + Δp.
    pub fn p20_derived(&self) -> bool {
        self.balance.p20_derived
    }

    /// Moving mass M, kg (Eq. 19).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Flow coefficient μ (Eq. 12).
    pub fn flow_coefficient(&self) -> f64 {
        self.flow_coefficient
    }

    /// Valve spool diameter d_v, m (ω = π·d_v, Eq. 13; erratum 4).
    pub fn spool_diameter(&self) -> f64 {
        self.spool_diameter
    }

    /// Valve gain K_u, m/V (x_v = K_u·u, Eq. 16).
    pub fn valve_gain(&self) -> f64 {
        self.valve_gain
    }

    /// Viscous damping f, N·s/m (Eq. 19).
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Coulomb friction F_f, N (Eq. 19; dropped in the transfer functions).
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// Valve voltage range ±u_max, V.
    pub fn voltage_limit(&self) -> f64 {
        self.voltage_limit
    }

    /// Dead length l0, m: the dead volume of each chamber (ports, fittings, end-cap pocket) as
    /// a length of stroke, V01 = A1·l0 and V02 = A2·l0 (docs/model.md, "Dead volume").
    pub fn dead_length(&self) -> f64 {
        self.dead_length
    }

    /// Polytropic index n of the volume term dPi/dt ∓ (n·Pi/Vi)·dVi/dt (docs/model.md,
    /// "The nonlinear plant"): the parameter if given, else k (adiabatic, Eq. 6–10).
    pub fn polytropic_index(&self) -> f64 {
        self.polytropic_index.unwrap_or(self.k)
    }

    /// `true` when the polytropic index was derived as n = k.
    pub fn polytropic_derived(&self) -> bool {
        self.polytropic_index.is_none()
    }

    /// Contact stiffness Ke, N/m: the contact force is F_c = Ke·δ + Ce·δ̇ for a penetration
    /// δ > 0 (docs/model.md, "Contact").
    pub fn contact_stiffness(&self) -> f64 {
        self.contact_stiffness
    }

    /// Contact damping Ce, N·s/m (docs/model.md, "Contact").
    pub fn contact_damping(&self) -> f64 {
        self.contact_damping
    }

    /// Force-sensor gain K_s, V/N: the force loop feeds back K_s·F_c.
    pub fn force_sensor_gain(&self) -> f64 {
        self.force_sensor_gain
    }

    /// Approach gap between the grinding head and the housing before contact, m.
    pub fn approach_gap(&self) -> f64 {
        self.approach_gap
    }

    /// The valve's flow law (Sanville by default; `--valve-model`).
    pub fn valve_model(&self) -> ValveModel {
        self.valve_model
    }

    /// A copy under another flow law (C, b and m were validated with the set, whatever the
    /// law).
    pub fn with_valve_model(&self, valve_model: ValveModel) -> Params {
        Params {
            valve_model,
            ..self.clone()
        }
    }

    /// The Sanville valve's effective area at full opening, μ·π·d_v·K_u·u_max, m².
    pub fn sanville_area(&self) -> f64 {
        self.flow_coefficient
            * std::f64::consts::PI
            * self.spool_diameter
            * self.valve_gain
            * self.voltage_limit
    }

    /// ISO 6358 sonic conductance C at full opening, m³/(s·Pa) ANR: the parameter if given,
    /// else the conductance whose choked flow equals the Sanville valve's
    /// ([`super::iso6358::conductance_from_area`] of [`Params::sanville_area`]).
    pub fn sonic_conductance(&self) -> f64 {
        self.sonic_conductance.unwrap_or_else(|| {
            super::iso6358::conductance_from_area(self.sanville_area(), self.k, self.gas_constant)
        })
    }

    /// `true` when C was derived from the Sanville valve.
    pub fn conductance_derived(&self) -> bool {
        self.sonic_conductance.is_none()
    }

    /// The value a parameter left `null` takes, in the unit its key names (MPa for the
    /// balance pressures): `None` for a key that is never derived. What `params` and the
    /// report print beside "derived".
    pub fn derived(&self, key: ParamKey) -> Option<f64> {
        match key {
            ParamKey::RodlessPressure => Some(self.p10() / 1e6),
            ParamKey::RodPressure => Some(self.p20() / 1e6),
            ParamKey::PolytropicIndex => Some(self.polytropic_index()),
            ParamKey::SonicConductance => Some(self.sonic_conductance()),
            ParamKey::CriticalPressureRatio => Some(self.iso_critical_ratio()),
            _ => None,
        }
    }

    /// ISO 6358 critical ratio b: the parameter if given, else k's critical ratio.
    pub fn iso_critical_ratio(&self) -> f64 {
        self.critical_pressure_ratio
            .unwrap_or_else(|| super::valve::critical_ratio(self.k))
    }

    /// `true` when b was derived from k.
    pub fn critical_ratio_derived(&self) -> bool {
        self.critical_pressure_ratio.is_none()
    }

    /// ISO 6358 subsonic index m.
    pub fn subsonic_index(&self) -> f64 {
        self.subsonic_index
    }

    /// The ISO 6358 shape (b, m).
    pub fn iso_shape(&self) -> super::iso6358::IsoShape {
        super::iso6358::IsoShape {
            b: self.iso_critical_ratio(),
            m: self.subsonic_index,
        }
    }

    /// The default set, validated.
    pub fn defaults() -> Result<Params> {
        ParamSet::defaults().resolve()
    }

    /// A copy with the viscous damping replaced (used by stability margins), validated.
    pub fn with_damping(&self, damping: f64) -> Result<Params> {
        if !Accepted::NonNegative.check(damping) {
            return Err(invalid(
                Param::Scalar(ParamKey::ViscousDamping),
                crate::error::number(damping),
                &Accepted::NonNegative.describe(),
            ));
        }
        Ok(Params {
            damping,
            ..self.clone()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_file_matches_schema() {
        for s in SPECS {
            let d = DEFAULT_PARAMETERS
                .iter()
                .find(|d| d.key == s.key)
                .unwrap_or_else(|| panic!("{} missing from data/default_params.json", s.key));
            assert_eq!(d.unit, s.unit, "unit of {}", s.key);
            assert!(!d.source.is_empty() && !d.symbol.is_empty(), "{}", s.key);
        }
        for d in DEFAULT_PARAMETERS {
            assert!(
                SPECS.iter().any(|s| s.key == d.key),
                "{} not in schema",
                d.key
            );
        }
    }

    /// Every key of the schema is exactly one `ParamKey` and back, spelt as the data file
    /// spells it; a refusal names it as the text it always was.
    #[test]
    fn keys_match_specs() {
        assert_eq!(SPECS.len(), ParamKey::ALL.len());
        for (s, &k) in SPECS.iter().zip(ParamKey::ALL) {
            assert_eq!(s.param, k);
            assert_eq!(ParamKey::from_key(s.key), Some(k));
            assert_eq!(k.to_string(), s.key);
            assert_eq!(k.spec().key, s.key);
            let same: Vec<_> = ParamKey::ALL
                .iter()
                .filter(|j| j.as_str() == s.key)
                .collect();
            assert_eq!(same, [&k], "{} spelt once", s.key);
        }
        for d in DEFAULT_PARAMETERS {
            assert!(ParamKey::from_key(d.key).is_some(), "{}", d.key);
        }
        assert_eq!(ParamKey::from_key("bore_mm"), None);
        let e = ParamSet::defaults()
            .set("flow_coefficient", Some(1.2), Origin::Default)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter `flow_coefficient` = 1.2: out of range: must be in [0.001, 1]"
        );
    }

    #[test]
    fn defaults_resolve_to_notes_values() {
        let p = Params::defaults().unwrap();
        assert_eq!(p.ps(), 0.7e6);
        assert!((p.p10() - 0.68e6).abs() < 1e-6);
        assert!((p.p20() - 0.12e6).abs() < 1e-6);
        assert!((p.spool_diameter - 6e-3).abs() < 1e-15);
        assert_eq!(ParamSet::defaults().bores.len(), 4);
        assert_eq!(
            ParamSet::defaults().strokes_mm,
            vec![100.0, 80.0, 50.0, 25.0]
        );
    }

    #[test]
    fn unknown_key_suggests_nearest() {
        let mut s = ParamSet::defaults();
        let e = s
            .set("suply_pressure_mpa", Some(0.8), Origin::Default)
            .unwrap_err();
        assert_eq!(
            e,
            Error::Input(InputError::UnknownParameter {
                key: "suply_pressure_mpa".into(),
                suggestion: Some("supply_pressure_mpa".into())
            })
        );
        assert_eq!(ParamSet::suggest("zzzz"), None);
    }

    #[test]
    fn relations_are_checked() {
        let mut s = ParamSet::defaults();
        s.set("supply_pressure_mpa", Some(0.09), Origin::Default)
            .unwrap();
        let e = s.resolve().unwrap_err().to_string();
        assert!(
            e.contains("supply_pressure_mpa") && e.contains("0.09"),
            "{e}"
        );

        let mut s = ParamSet::defaults();
        s.set("rodless_pressure_mpa", Some(0.75), Origin::Default)
            .unwrap();
        let e = s.resolve().unwrap_err().to_string();
        assert!(
            e.contains("rodless_pressure_mpa") && e.contains("0.75"),
            "{e}"
        );

        let mut s = ParamSet::defaults();
        s.set("rod_pressure_mpa", Some(0.69), Origin::Default)
            .unwrap();
        let e = s.resolve().unwrap_err().to_string();
        assert!(
            e.contains("rodless_pressure_mpa") && e.contains("P20 = 0.69"),
            "{e}"
        );

        let mut s = ParamSet::defaults();
        s.set("balance_pressure_drop_mpa", Some(0.3), Origin::Default)
            .unwrap();
        let e = s.resolve().unwrap_err().to_string();
        assert!(e.contains("balance_pressure_drop_mpa"), "{e}");

        let mut s = ParamSet::defaults();
        assert!(
            s.set("flow_coefficient", Some(1.2), Origin::Default)
                .is_err()
        );
        assert!(
            s.set("flow_coefficient", Some(f64::NAN), Origin::Default)
                .is_err()
        );
        assert!(s.set("load_mass_kg", None, Origin::Default).is_err());
        assert!(s.set("rod_pressure_mpa", None, Origin::Default).is_ok());
    }

    /// Every parameter set inside the accepted ranges, with any cylinder inside its ranges,
    /// builds a plant whose coefficients and valve gains are finite: the ranges are what
    /// keeps Eq. 12–27 from overflowing (docs/paper.md, "Accepted ranges").
    mod ranges {
        use super::*;
        use crate::pneumatic::plant::{Plant, Variant};
        use crate::pneumatic::valve::linearize;
        use crate::pneumatic::{BORE_RANGE_MM, Cylinder, STROKE_RANGE_MM, max_rod_mm};
        use proptest::prelude::*;

        /// A value in [lo, hi], log-uniform when lo > 0, often exactly at a bound.
        fn within(a: Accepted, t: f64, corner: u8) -> f64 {
            let (lo, hi) = match a {
                Accepted::Closed(lo, hi) => (lo, hi),
                Accepted::LeftOpen(lo, hi) => (lo + (hi - lo) * 1e-9, hi),
                Accepted::Open(lo, hi) => (lo + (hi - lo) * 1e-9, hi - (hi - lo) * 1e-9),
                _ => unreachable!("every parameter has a bounded range"),
            };
            match corner % 4 {
                0 => lo,
                1 => hi,
                _ if lo > 0.0 => (lo.ln() + t * (hi.ln() - lo.ln())).exp().clamp(lo, hi),
                _ => lo + t * (hi - lo),
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(3000))]
            #[test]
            fn coefficients_stay_finite_inside_the_ranges(
                t in prop::collection::vec(0.0..=1.0f64, 24),
                corners in prop::collection::vec(0..8u8, 24),
                explicit in any::<bool>(),
            ) {
                let mut set = ParamSet::defaults();
                for (i, s) in SPECS.iter().enumerate() {
                    if s.optional && !explicit {
                        continue;
                    }
                    set.set(s.key, Some(within(s.accepted, t[i], corners[i])), Origin::Default)
                        .unwrap();
                }
                // Relations may refuse the set (Pa < P20 < P10 < Ps): that is a clear error.
                // Pressures drawn in their order Pa < P20 < P10 < Ps, so that most sets pass the
                // relations and reach the plant (at the corners, the edges are 1 ppm apart).
                let pa = within(Accepted::Closed(1e-3, 50.0), t[19], corners[19]);
                let ps = within(Accepted::Closed(pa * (1.0 + 1e-5), 100.0), t[20], corners[20]);
                let p20 = within(Accepted::Closed(pa * (1.0 + 2e-6), ps * (1.0 - 4e-6)), t[21], corners[21]);
                let p10 = within(Accepted::Closed(p20 * (1.0 + 1e-9), ps * (1.0 - 2e-6)), t[22], corners[22]);
                set.set("atmospheric_pressure_mpa", Some(pa), Origin::Default).unwrap();
                set.set("supply_pressure_mpa", Some(ps), Origin::Default).unwrap();
                if explicit {
                    set.set("rod_pressure_mpa", Some(p20), Origin::Default).unwrap();
                    set.set("rodless_pressure_mpa", Some(p10), Origin::Default).unwrap();
                } else {
                    let dp = within(
                        Accepted::Closed(1e-6, ((ps - pa) * 0.49).clamp(1e-6, 100.0)),
                        t[23],
                        corners[23],
                    );
                    set.set("balance_pressure_drop_mpa", Some(dp), Origin::Default).unwrap();
                }
                // Relations may still refuse the set (a drop below 1 ppm): a clear error.
                let p = match set.resolve() {
                    Ok(p) => p,
                    Err(e) => {
                        prop_assert!(e.to_string().contains("_mpa"), "{e}");
                        return Ok(());
                    }
                };
                let l = linearize(&p);
                for x in [l.k1, l.k2, l.k3, l.k4, l.phi_supply, l.phi_exhaust, l.q1_at_limit] {
                    prop_assert!(x.is_finite(), "{l:?}");
                }
                prop_assert!(l.k1 > 0.0 && l.k3 > 0.0, "{l:?}");
                // The ISO 6358 law over its ranges (C, b, m drawn above) too.
                let li = linearize(&p.with_valve_model(ValveModel::Iso6358));
                for x in [li.k1, li.k2, li.k3, li.k4, li.phi_supply, li.phi_exhaust, li.q1_at_limit] {
                    prop_assert!(x.is_finite(), "{li:?}");
                }
                prop_assert!(li.k1 > 0.0 && li.k3 > 0.0, "{li:?}");
                let bore = within(Accepted::Closed(BORE_RANGE_MM.0, BORE_RANGE_MM.1), t[16], corners[16]);
                let stroke = within(Accepted::Closed(STROKE_RANGE_MM.0, STROKE_RANGE_MM.1), t[17], corners[17]);
                let rod = within(Accepted::Closed(0.1, max_rod_mm(bore)), t[18], corners[18]);
                let c = Cylinder::from_mm(bore, rod, stroke).unwrap();
                for v in [Variant::Paper, Variant::Corrected] {
                    match Plant::build(&p, c, v) {
                        Ok(pl) => {
                            for x in [pl.b0, pl.a3, pl.a2, pl.a1, pl.air_spring] {
                                prop_assert!(x.is_finite(), "{pl:?}");
                            }
                            prop_assert!(pl.a3 > 0.0 && pl.a1 > 0.0);
                        }
                        // Only the exact balance b0 = 0 may be refused, by name.
                        Err(e) => prop_assert!(e.to_string().contains("b0 = 0"), "{e}"),
                    }
                }
            }
        }
    }
}
