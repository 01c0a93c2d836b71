//! The domain's typed errors: the core's ([`ctrlkit::Error`], wrapped) and the domain's own
//! refusals, each naming a refused parameter by a typed key ([`Param`]: a params-file key,
//! a cylinder dimension, a field of the disturbance scenario or of the grinding conditions).
//! No variant is about I/O: the domain does none (the app adds it). The causes are the
//! core's two ([`Cause`]): bad input (exit code 2) or a computation that could not be
//! completed (exit code 1).

use thiserror::Error;

pub use crate::pneumatic::params::ParamKey;

pub use ctrlkit::error::{
    Cause, InputError as CoreInputError, Matrix, NumericalError, Param as CoreParam, SignalField,
    SignalName, bound, number, rounded, significant,
};

/// Everything the domain library can refuse or fail at.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An error of the control core, with its own cause.
    #[error(transparent)]
    Core(#[from] ctrlkit::Error),
    /// An input the domain refuses (always bad input).
    #[error(transparent)]
    Input(#[from] InputError),
}

/// An input the domain refuses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    /// A parameter outside its accepted range (or not finite, or breaking a relation).
    #[error("parameter `{param}` = {value}: {accepted}")]
    Invalid {
        /// The parameter, by the domain's key.
        param: Param,
        /// The offending value, formatted for the user.
        value: String,
        /// The accepted range, or the relation that was violated.
        accepted: String,
    },
    /// A piston-rod diameter outside [[`ROD_MIN_MM`](crate::pneumatic::ROD_MIN_MM),
    /// [`max_rod_mm`](crate::pneumatic::max_rod_mm)] for its bore: a relation between two
    /// parameters, so both are named by key.
    #[error(
        "parameter `{rod}` = {}: {}",
        number(*rod_mm),
        rod_accepted(&bore.to_string(), *bore_mm)
    )]
    RodOutOfRange {
        /// The rod's key.
        rod: Param,
        /// The bore's key.
        bore: Param,
        /// The refused rod diameter, mm.
        rod_mm: f64,
        /// The bore it belongs to, mm.
        bore_mm: f64,
    },
    /// A parameter key that the tool does not know.
    #[error("unknown parameter `{key}`{}", suggestion_text(.suggestion))]
    UnknownParameter {
        /// The unknown key.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
    },
}

/// A parameter of the domain, by its own key (`Display` prints the key as the params file
/// and the messages name it). A program shows it in its user's words by mapping these keys
/// (the CLI maps `Cylinder(Bore)` to `--bore`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Param {
    /// A scalar of the parameter set (Table 1) by its params-file key, e.g.
    /// `supply_pressure_mpa` (one of the keys of [`ParamSet`](crate::ParamSet)).
    Scalar(ParamKey),
    /// A scalar derived from others because the parameter set leaves it null, e.g.
    /// `rodless_pressure_mpa (derived as supply_pressure_mpa − balance_pressure_drop_mpa)`.
    Derived {
        /// Its params-file key.
        key: ParamKey,
        /// The formula it was derived by, in keys.
        from: &'static str,
    },
    /// A dimension of one cylinder: `bore_mm`, `rod_mm`, `stroke_mm`.
    Cylinder(Dimension),
    /// The list of bores of the cylinder table, `bores`.
    Bores,
    /// The list of strokes of the cylinder table, `strokes_mm`.
    Strokes,
    /// The bore of entry `i` of the cylinder table, `cylinders.bores[i].bore_mm`.
    TableBore(usize),
    /// The rod of entry `i` of the cylinder table, `cylinders.bores[i].rod_mm`.
    TableRod(usize),
    /// Stroke `i` of the cylinder table, `cylinders.strokes_mm[i]`.
    TableStroke(usize),
    /// The valve's linearised coefficients together, `valve`.
    Valve,
    /// A cylinder together with its parameter set, `cylinder and parameter set`.
    CylinderAndSet,
    /// A field of the disturbance scenario (Fig. 19).
    Scenario(ScenarioField),
    /// A grinding condition or quantity of Eq. 1.
    Grinding(GrindingField),
    /// A state or input of the nonlinear plant's right-hand side.
    PlantState(PlantVar),
    /// The static load the operating point is set from, `load (N)`.
    Load,
    /// A valve catalogue as a whole (its JSON), `valve catalogue`.
    Catalogue,
    /// A field of entry `i` of a valve catalogue, e.g. `valves[2].nominal_flow_l_min`.
    CatalogueEntry(usize, CatalogueField),
    /// A datasheet's nominal flow, `nominal_flow_l_min` (l/min ANR, 6 → 5 bar gauge).
    NominalFlow,
    /// An input of the cylinder sizing (`study::sizing`).
    Sizing(SizingField),
}

/// A field of a valve catalogue entry ([`Param::CatalogueEntry`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CatalogueField {
    /// Its name, `name`.
    Name,
    /// Nominal flow, `nominal_flow_l_min`.
    NominalFlow,
    /// Critical pressure ratio, `critical_pressure_ratio`.
    CriticalRatio,
    /// Subsonic index, `subsonic_index`.
    SubsonicIndex,
}

/// An input of the cylinder sizing ([`Param::Sizing`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SizingField {
    /// The force the cylinder must give, `required force (N)`.
    Force,
    /// The largest load factor F/F_theoretical accepted, `load factor limit`.
    LoadFactor,
    /// Double strokes per minute of the air-use figure, `cycles per minute`.
    CycleRate,
    /// The piston speed the valve must give, `required piston speed (mm/s)`.
    Speed,
}

/// A cylinder dimension ([`Param::Cylinder`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// Bore D, `bore_mm`.
    Bore,
    /// Piston-rod diameter d, `rod_mm`.
    Rod,
    /// Stroke L, `stroke_mm`.
    Stroke,
}

/// A field of the disturbance scenario ([`Param::Scenario`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScenarioField {
    /// The force reference, `reference`.
    Reference,
    /// The simulated duration, `t_final`.
    TFinal,
    /// The sample step, `step`.
    Step,
    /// The settling band, `band`.
    Band,
    /// The start of the first pulse, `delay`.
    Delay,
}

/// A grinding condition or quantity of Eq. 1 ([`Param::Grinding`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GrindingField {
    /// Grinding depth f_r, `depth_mm`.
    Depth,
    /// Axial feed speed f_av, `feed_m_min`.
    Feed,
    /// Workpiece speed v_w, `speed_m_min`.
    Speed,
    /// The tangential force of Eq. 1, `tangential force F_t`.
    TangentialForce,
    /// The grinding ratio F_n/F_t, `ratio`.
    Ratio,
}

impl Param {
    /// The key as the domain prints it (the same text as `Display`).
    pub fn key(&self) -> String {
        self.to_string()
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Param::Scalar(k) => f.write_str(k.as_str()),
            Param::Derived { key, from } => write!(f, "{key} (derived as {from})"),
            Param::Cylinder(Dimension::Bore) => f.write_str("bore_mm"),
            Param::Cylinder(Dimension::Rod) => f.write_str("rod_mm"),
            Param::Cylinder(Dimension::Stroke) => f.write_str("stroke_mm"),
            Param::Bores => f.write_str("bores"),
            Param::Strokes => f.write_str("strokes_mm"),
            Param::TableBore(i) => write!(f, "cylinders.bores[{i}].bore_mm"),
            Param::TableRod(i) => write!(f, "cylinders.bores[{i}].rod_mm"),
            Param::TableStroke(i) => write!(f, "cylinders.strokes_mm[{i}]"),
            Param::Valve => f.write_str("valve"),
            Param::CylinderAndSet => f.write_str("cylinder and parameter set"),
            Param::Scenario(s) => f.write_str(match s {
                ScenarioField::Reference => "reference",
                ScenarioField::TFinal => "t_final",
                ScenarioField::Step => "step",
                ScenarioField::Band => "band",
                ScenarioField::Delay => "delay",
            }),
            Param::Grinding(g) => f.write_str(match g {
                GrindingField::Depth => "depth_mm",
                GrindingField::Feed => "feed_m_min",
                GrindingField::Speed => "speed_m_min",
                GrindingField::TangentialForce => "tangential force F_t",
                GrindingField::Ratio => "ratio",
            }),
            Param::PlantState(v) => f.write_str(match v {
                PlantVar::Position => "y",
                PlantVar::Velocity => "v",
                PlantVar::P1 => "P1",
                PlantVar::P2 => "P2",
                PlantVar::Voltage => "u",
                PlantVar::Load => "F_L",
                PlantVar::State => "nonlinear state",
            }),
            Param::Load => f.write_str("load (N)"),
            Param::Catalogue => f.write_str("valve catalogue"),
            Param::CatalogueEntry(i, c) => write!(
                f,
                "valves[{i}].{}",
                match c {
                    CatalogueField::Name => "name",
                    CatalogueField::NominalFlow => "nominal_flow_l_min",
                    CatalogueField::CriticalRatio => "critical_pressure_ratio",
                    CatalogueField::SubsonicIndex => "subsonic_index",
                }
            ),
            Param::NominalFlow => f.write_str("nominal_flow_l_min"),
            Param::Sizing(z) => f.write_str(match z {
                SizingField::Force => "required force (N)",
                SizingField::LoadFactor => "load factor limit",
                SizingField::CycleRate => "cycles per minute",
                SizingField::Speed => "required piston speed (mm/s)",
            }),
        }
    }
}

/// A state or input of the nonlinear plant ([`Param::PlantState`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlantVar {
    /// Piston position `y`.
    Position,
    /// Piston velocity `v`.
    Velocity,
    /// Rodless-chamber pressure `P1`.
    P1,
    /// Rod-chamber pressure `P2`.
    P2,
    /// Valve voltage `u`.
    Voltage,
    /// External load `F_L`.
    Load,
    /// The whole state, `nonlinear state`.
    State,
}

/// What a rod must satisfy for a bore named `bore` of `bore_mm` (Eq. 19's A2 ≥ 1 % of A1).
fn rod_accepted(bore: &str, bore_mm: f64) -> String {
    let max_rod = crate::pneumatic::max_rod_mm(bore_mm);
    format!(
        "out of range: must be in [{}, {}] mm, smaller than the bore {bore} = {} mm (the rod chamber keeps at least 1 % of the piston area)",
        number(crate::pneumatic::ROD_MIN_MM),
        number((max_rod * 1e4).floor() / 1e4),
        number(bore_mm)
    )
}

fn suggestion_text(s: &Option<String>) -> String {
    match s {
        Some(k) => format!(" (did you mean `{k}`?)"),
        None => String::new(),
    }
}

impl Error {
    /// [`InputError::Invalid`]: parameter `param` = `value` (formatted with `Display`) is
    /// refused, `accepted` saying what is accepted. The one way the domain builds it.
    pub fn invalid(
        param: Param,
        value: impl std::fmt::Display,
        accepted: impl Into<String>,
    ) -> Error {
        Error::Input(InputError::Invalid {
            param,
            value: value.to_string(),
            accepted: accepted.into(),
        })
    }

    /// What caused the error: the core's cause for a core error, bad input for the domain's.
    pub fn cause(&self) -> Cause {
        match self {
            Error::Core(e) => e.cause(),
            Error::Input(_) => Cause::Input,
        }
    }

    /// `true` when the error is caused by the input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        self.cause() == Cause::Input
    }

    /// The message with every refused parameter named by `names` when it gives a name
    /// (e.g. the flag a user typed: `--bore = 0.5: out of range: …`), else as `Display`
    /// prints it (`` parameter `bore_mm` = 0.5: … ``).
    pub fn message_with(&self, names: &Names<'_>) -> String {
        match self {
            Error::Core(e) => e.message_with(names.core),
            Error::Input(InputError::Invalid {
                param,
                value,
                accepted,
            }) => match (names.domain)(*param) {
                Some(n) => format!("{n} = {value}: {accepted}"),
                None => self.to_string(),
            },
            Error::Input(InputError::RodOutOfRange {
                rod,
                bore,
                rod_mm,
                bore_mm,
            }) => {
                let rod_name = (names.domain)(*rod);
                let bore_name = (names.domain)(*bore).unwrap_or_else(|| bore.key());
                let accepted = rod_accepted(&bore_name, *bore_mm);
                match rod_name {
                    Some(n) => format!("{n} = {}: {accepted}", number(*rod_mm)),
                    None => format!("parameter `{rod}` = {}: {accepted}", number(*rod_mm)),
                }
            }
            other => other.to_string(),
        }
    }
}

/// How a program names the parameters of the core and of the domain to its user
/// (`None`: the key as the library prints it), for [`Error::message_with`].
pub struct Names<'a> {
    /// Names of the core's parameters.
    pub core: &'a dyn Fn(CoreParam) -> Option<String>,
    /// Names of the domain's parameters.
    pub domain: &'a dyn Fn(Param) -> Option<String>,
}

impl From<CoreInputError> for Error {
    fn from(e: CoreInputError) -> Error {
        Error::Core(e.into())
    }
}

impl From<NumericalError> for Error {
    fn from(e: NumericalError) -> Error {
        Error::Core(e.into())
    }
}

/// Result alias of the domain.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_input_errors_are_bad_input() {
        let all = [
            Error::invalid(Param::Valve, "b0 = 0", "x"),
            InputError::UnknownParameter {
                key: "k".into(),
                suggestion: None,
            }
            .into(),
            InputError::RodOutOfRange {
                rod: Param::Cylinder(Dimension::Rod),
                bore: Param::Cylinder(Dimension::Bore),
                rod_mm: 90.0,
                bore_mm: 80.0,
            }
            .into(),
        ];
        for e in all {
            assert_eq!(e.cause(), Cause::Input, "{e}");
            assert!(e.is_bad_input(), "{e}");
        }
    }

    #[test]
    fn core_errors_keep_their_cause_through_the_domain() {
        let bad: Error = CoreInputError::ZeroDenominator.into();
        assert!(bad.is_bad_input());
        assert_eq!(bad.to_string(), "transfer function with a zero denominator");
        let failed: Error = NumericalError::RootsDidNotConverge { degree: 5 }.into();
        assert_eq!(failed.cause(), Cause::Numerical);
        assert!(!failed.is_bad_input());
        assert!(matches!(failed, Error::Core(ctrlkit::Error::Numerical(_))));
    }

    #[test]
    fn keys_print_as_before_they_were_typed() {
        for (p, key) in [
            (
                Param::Scalar(ParamKey::SupplyPressure),
                "supply_pressure_mpa",
            ),
            (
                Param::Derived {
                    key: ParamKey::RodPressure,
                    from: "atmospheric_pressure_mpa + balance_pressure_drop_mpa",
                },
                "rod_pressure_mpa (derived as atmospheric_pressure_mpa + balance_pressure_drop_mpa)",
            ),
            (Param::Cylinder(Dimension::Bore), "bore_mm"),
            (Param::TableRod(2), "cylinders.bores[2].rod_mm"),
            (Param::TableStroke(1), "cylinders.strokes_mm[1]"),
            (Param::Strokes, "strokes_mm"),
            (Param::CylinderAndSet, "cylinder and parameter set"),
            (Param::Scenario(ScenarioField::TFinal), "t_final"),
            (
                Param::Grinding(GrindingField::TangentialForce),
                "tangential force F_t",
            ),
        ] {
            assert_eq!(p.key(), key);
        }
    }

    #[test]
    fn the_rod_names_its_bore_by_the_callers_names() {
        // 80·√0.99 = 79.59899 mm, cut to 4 decimals.
        let e: Error = InputError::RodOutOfRange {
            rod: Param::TableRod(0),
            bore: Param::TableBore(0),
            rod_mm: 90.0,
            bore_mm: 80.0,
        }
        .into();
        let tail = "out of range: must be in [0.1, 79.5989] mm, smaller than the bore";
        assert_eq!(
            e.to_string(),
            format!(
                "parameter `cylinders.bores[0].rod_mm` = 90: {tail} cylinders.bores[0].bore_mm = 80 mm (the rod chamber keeps at least 1 % of the piston area)"
            )
        );
        let names = Names {
            core: &|_| None,
            domain: &|p| Some(format!("<{p}>")),
        };
        assert!(
            e.message_with(&names).starts_with(&format!(
                "<cylinders.bores[0].rod_mm> = 90: {tail} <cylinders.bores[0].bore_mm> = 80 mm"
            )),
            "{}",
            e.message_with(&names)
        );
    }
}
