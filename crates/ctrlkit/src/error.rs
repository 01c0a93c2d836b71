//! The core's typed errors, by cause: [`InputError`] (the input is refused) and
//! [`NumericalError`] (valid input, but a computation could not be completed). A refused
//! parameter is named by a typed [`Param`], the core's own key; whoever shows the error to
//! a user (the binary maps keys to its flags) may name it in the user's words with
//! [`Error::message_with`]. The binary maps the causes to exit codes 2 and 1, see `app`.

use thiserror::Error;

/// Everything the numerical core can refuse or fail at, by cause.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The input is refused: out of range, not finite, of the wrong shape, ill-posed.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The input is valid but a computation could not be completed to its stated accuracy.
    #[error(transparent)]
    Numerical(#[from] NumericalError),
}

/// A refused input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    /// A parameter is outside its accepted range (or not finite).
    #[error("parameter `{param}` = {value}: {accepted}")]
    Invalid {
        /// The parameter, by the core's key.
        param: Param,
        /// The offending value, formatted for the user.
        value: String,
        /// The accepted range, or the relation that was violated.
        accepted: String,
    },
    /// A transfer function whose denominator is the zero polynomial.
    #[error("transfer function with a zero denominator")]
    ZeroDenominator,
    /// A polynomial coefficient that is NaN or infinite.
    #[error("polynomial coefficient {index} is {value}: coefficients must be finite")]
    NonFiniteCoefficient {
        /// Index of the coefficient in descending powers (0 = highest power).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An operation that needs a non-zero polynomial got the zero polynomial.
    #[error("{what}: the polynomial is zero")]
    ZeroPolynomial {
        /// What was being attempted.
        what: &'static str,
    },
    /// A negative feedback loop with 1 + G·H(∞) = 0: the closed-loop denominator (times the
    /// denominators) is identically zero or loses its leading term, so the loop has no
    /// transfer function or an improper one (L = s/(1 − s): T = s).
    #[error(
        "ill-posed feedback loop: 1 + L(s) vanishes as s → ∞ (the leading coefficients of numerator and denominator cancel), so the closed loop is improper or undefined; a loop with 1 + L(∞) ≠ 0"
    )]
    IllPosedFeedback,
    /// A transfer function with more zeros than poles cannot be simulated.
    #[error(
        "improper transfer function (numerator degree {num_degree} > denominator degree {den_degree}): it cannot be simulated"
    )]
    Improper {
        /// Degree of the numerator.
        num_degree: usize,
        /// Degree of the denominator.
        den_degree: usize,
    },
    /// A value whose computation would leave the f64 range (overflow or underflow) whatever
    /// the method: refused rather than answered with inf, NaN or a rounded-away zero (a
    /// polynomial whose root ratios lie beyond about 1e±600 cannot be analysed in f64).
    #[error("{what}: {reason}")]
    OutOfRange {
        /// The quantity, as the user gave it.
        what: String,
        /// Why it cannot be represented, and the accepted range.
        reason: String,
    },
}

/// A computation on valid input that could not be completed: said instead of answering with
/// a number that may be wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NumericalError {
    /// The eigenvalue iteration behind the root finder did not converge.
    #[error("root finder did not converge for a degree-{degree} polynomial")]
    RootsDidNotConverge {
        /// Degree of the polynomial.
        degree: usize,
    },
    /// A transfer function's state-space realisation (companion form, scaled) whose entries
    /// leave the f64 range although every coefficient is finite.
    #[error(
        "parameter `transfer function` = {tf}: coefficients whose scaled realisation stays within the f64 range"
    )]
    RealisationOverflow {
        /// The transfer function, as printed.
        tf: String,
    },
    /// A closed loop whose interconnected realisation leaves the f64 range although every
    /// part is finite.
    #[error("closed loop: the interconnected realisation leaves the f64 range")]
    LoopRealisationOverflow,
    /// An initial-value problem the solver could not continue (step budget spent, step size
    /// collapsed, Newton failed, a non-finite derivative), with the time and state it
    /// stopped at.
    #[error("ODE integration failed at t = {t:e} in state x = {}: {why}", fmt_state(.state))]
    SolverFailed {
        /// The time reached, s.
        t: f64,
        /// The state there.
        state: Vec<f64>,
        /// Why the solver stopped.
        why: String,
    },
    /// A result that could not be resolved to its stated accuracy (e.g. a margin whose
    /// crossing the certified search cannot isolate).
    #[error("{what}")]
    Unresolved {
        /// What could not be resolved, and why.
        what: String,
    },
}

fn fmt_state(x: &[f64]) -> String {
    let parts: Vec<String> = x.iter().map(|v| format!("{v:e}")).collect();
    format!("[{}]", parts.join(", "))
}

/// A parameter of the core, by its own key (printed by `Display` as the core names it, e.g.
/// `settle_band`, `disturbance.amplitude`, `A`): the core does not know how a program names
/// it to its user (a flag, a file key); the program maps these keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Param {
    /// PID proportional gain `kp`.
    Kp,
    /// PID integral gain `ki`.
    Ki,
    /// PID derivative gain `kd`.
    Kd,
    /// PID derivative filter time constant `tf`.
    Tf,
    /// Tuning target: settling time `target_settle`.
    TargetSettle,
    /// Tuning target: overshoot limit `overshoot`.
    Overshoot,
    /// Tuning target: phase margin `phase_margin`.
    PhaseMargin,
    /// Tuning target: gain margin `gain_margin`.
    GainMargin,
    /// Settling band `settle_band` (step metrics and tuning targets).
    SettleBand,
    /// The plant of a loop or of the tuner, `plant`.
    Plant,
    /// The controller of a loop, `controller`.
    Controller,
    /// The feedback path of a loop, `feedback`.
    Feedback,
    /// Number of frequency-response points `points`.
    Points,
    /// A field of a named input signal, `<signal>.<field>` (e.g. `u.delay`).
    Signal {
        /// The signal's name, as the caller of
        /// [`Signal::validate`](crate::sim::signal::Signal::validate) gave it.
        signal: SignalName,
        /// The field.
        field: SignalField,
    },
    /// Period of a pulse train `period` (its count and resolution in a window).
    Period,
    /// Width of a pulse `width`, s.
    Width,
    /// A matrix of a state-space model.
    Matrix(Matrix),
    /// A (input, output) channel of a state-space model `channel`.
    Channel,
    /// A transfer function to realise `transfer function`.
    TransferFunction,
    /// An input index `input`.
    Input,
    /// The list of input signals `inputs`.
    Inputs,
    /// An output index `output`.
    Output,
    /// Step amplitude `amplitude`.
    Amplitude,
    /// Simulated duration `t_final`.
    TFinal,
    /// Number of samples `samples`.
    Samples,
    /// Relative tolerance `rel_tol` (pole–zero cancellation).
    RelTol,
    /// A polynomial degree `degree`.
    Degree,
    /// The output range [u_min, u_max] of a controller, `output_range`.
    OutputRange,
    /// Back-calculation tracking time constant `tracking_time`, s.
    TrackingTime,
    /// Sample period of a sampled controller `sample_period`, s.
    SamplePeriod,
    /// An initial state `initial_state`.
    InitialState,
    /// A state vector `state`.
    State,
    /// An output slot of a recorded trajectory `recorded output`.
    RecordedOutput,
    /// An argument of an initial-value problem ([`crate`]'s `ode` module).
    Ode(OdeParam),
}

/// An argument of an initial-value problem ([`Param::Ode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OdeParam {
    /// The number of states `dim`.
    Dim,
    /// The initial state `x0`, or its entry `x0[i]`.
    X0(Option<usize>),
    /// The initial time `t0`.
    T0,
    /// The final time `t_final`.
    TFinal,
    /// The relative tolerance `rtol`.
    Rtol,
    /// The absolute tolerance `atol`, or its entry `atol[i]`.
    Atol(Option<usize>),
    /// The step budget `max_steps`.
    MaxSteps,
    /// The largest step `max_step`.
    MaxStep,
    /// Output time `output time i`.
    OutputTime(usize),
}

/// The name of an input signal ([`Param::Signal`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalName {
    /// A name the caller chose (e.g. `u`, `disturbance`).
    Named(&'static str),
    /// Input `i` of a simulated system, `input i`.
    Input(usize),
}

impl From<&'static str> for SignalName {
    fn from(name: &'static str) -> SignalName {
        SignalName::Named(name)
    }
}

impl std::fmt::Display for SignalName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SignalName::Named(n) => f.write_str(n),
            SignalName::Input(i) => write!(f, "input {i}"),
        }
    }
}

/// A field of an input signal ([`Param::Signal`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalField {
    /// `amplitude`.
    Amplitude,
    /// `delay`.
    Delay,
    /// `slope`.
    Slope,
    /// `period`.
    Period,
    /// `width`.
    Width,
    /// `sample[i]`, a held sample.
    Sample(usize),
}

/// A matrix of a state-space model x' = A·x + B·u, y = C·x + D·u.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Matrix {
    /// `A`.
    A,
    /// `B`.
    B,
    /// `C`.
    C,
    /// `D`.
    D,
}

impl std::fmt::Display for SignalField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SignalField::Amplitude => f.write_str("amplitude"),
            SignalField::Delay => f.write_str("delay"),
            SignalField::Slope => f.write_str("slope"),
            SignalField::Period => f.write_str("period"),
            SignalField::Width => f.write_str("width"),
            SignalField::Sample(i) => write!(f, "sample[{i}]"),
        }
    }
}

impl std::fmt::Display for Matrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Matrix::A => "A",
            Matrix::B => "B",
            Matrix::C => "C",
            Matrix::D => "D",
        })
    }
}

impl Param {
    /// The key as the core prints it (the same text as `Display`).
    pub fn key(&self) -> String {
        self.to_string()
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let key = match self {
            Param::Signal { signal, field } => return write!(f, "{signal}.{field}"),
            Param::Matrix(m) => return write!(f, "{m}"),
            Param::Kp => "kp",
            Param::Ki => "ki",
            Param::Kd => "kd",
            Param::Tf => "tf",
            Param::TargetSettle => "target_settle",
            Param::Overshoot => "overshoot",
            Param::PhaseMargin => "phase_margin",
            Param::GainMargin => "gain_margin",
            Param::SettleBand => "settle_band",
            Param::Plant => "plant",
            Param::Controller => "controller",
            Param::Feedback => "feedback",
            Param::Points => "points",
            Param::Period => "period",
            Param::Width => "width",
            Param::Channel => "channel",
            Param::TransferFunction => "transfer function",
            Param::Input => "input",
            Param::Inputs => "inputs",
            Param::Output => "output",
            Param::Amplitude => "amplitude",
            Param::TFinal => "t_final",
            Param::Samples => "samples",
            Param::RelTol => "rel_tol",
            Param::Degree => "degree",
            Param::OutputRange => "output_range",
            Param::TrackingTime => "tracking_time",
            Param::SamplePeriod => "sample_period",
            Param::InitialState => "initial_state",
            Param::State => "state",
            Param::RecordedOutput => "recorded output",
            Param::Ode(o) => {
                return match o {
                    OdeParam::Dim => f.write_str("dim"),
                    OdeParam::X0(None) => f.write_str("x0"),
                    OdeParam::X0(Some(i)) => write!(f, "x0[{i}]"),
                    OdeParam::T0 => f.write_str("t0"),
                    OdeParam::TFinal => f.write_str("t_final"),
                    OdeParam::Rtol => f.write_str("rtol"),
                    OdeParam::Atol(None) => f.write_str("atol"),
                    OdeParam::Atol(Some(i)) => write!(f, "atol[{i}]"),
                    OdeParam::MaxSteps => f.write_str("max_steps"),
                    OdeParam::MaxStep => f.write_str("max_step"),
                    OdeParam::OutputTime(i) => write!(f, "output time {i}"),
                };
            }
        };
        f.write_str(key)
    }
}

impl Error {
    /// [`InputError::Invalid`]: parameter `param` = `value` (formatted with `Display`, as
    /// `format!("{value}")` would) is refused, `accepted` saying what is accepted. The one
    /// way the core and its users build this error.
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

    /// What caused the error.
    pub fn cause(&self) -> Cause {
        match self {
            Error::Input(_) => Cause::Input,
            Error::Numerical(_) => Cause::Numerical,
        }
    }

    /// `true` when the error is caused by the input (exit code 2), `false` when a computation
    /// could not be completed on valid input (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        self.cause() == Cause::Input
    }

    /// The refused parameter, for an [`InputError::Invalid`].
    pub fn param(&self) -> Option<Param> {
        match self {
            Error::Input(InputError::Invalid { param, .. }) => Some(*param),
            _ => None,
        }
    }

    /// The message with a refused parameter named by `name` (e.g. the flag a user typed:
    /// `--settle-band = 3: must be in (0, 0.5)`) when it gives a name, else as `Display`
    /// prints it (`` parameter `settle_band` = 3: … ``).
    pub fn message_with(&self, name: &dyn Fn(Param) -> Option<String>) -> String {
        match self {
            Error::Input(InputError::Invalid {
                param,
                value,
                accepted,
            }) => match name(*param) {
                Some(n) => format!("{n} = {value}: {accepted}"),
                None => self.to_string(),
            },
            other => other.to_string(),
        }
    }
}

/// The two causes of a core error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// The input is refused: out of range, not finite, of the wrong shape, ill-posed.
    Input,
    /// The input is valid but a computation could not be completed to its stated accuracy
    /// (the root finder did not converge, a response could not be resolved).
    Numerical,
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// A computed limit of an accepted range, readable: six significant digits, rounded to the
/// accepted side (`up`: the printed value is ≥ `x`, for a "≥" bound; else ≤ `x`), so the
/// value printed is itself accepted (`period >= 0.000100001 s`, not 0.0001000001000001).
pub fn bound(x: f64, up: bool) -> String {
    if !x.is_finite() || x == 0.0 {
        return number(x);
    }
    let six = |v: f64| -> f64 { format!("{v:.5e}").parse().unwrap_or(v) };
    let mut v = six(x);
    if (up && v < x) || (!up && v > x) {
        let unit = 10f64.powi(x.abs().log10().floor() as i32 - 5);
        v = six(if up { v + unit } else { v - unit });
    }
    number(v)
}

/// A number as it is echoed to the user, readable at any magnitude: shortest round-trip
/// digits, positional between 1e-4 and 1e6 (`0.02`, `80`, `186.73`), scientific outside
/// (`1e308`, `1.5e-10`), `NaN`, `inf`, `-inf`. Never hundreds of digits, never a `-0`.
/// The app's text output uses the same function, so a value reads the same everywhere.
pub fn number(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let x = x + 0.0;
    let a = x.abs();
    if a == 0.0 || (1e-4..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A derived value (a unit conversion, such as a fraction × 100 %) as echoed: rounded to 12
/// significant digits, then as [`number`]. An overshoot limit of 1e-300 as a fraction reads
/// 1e-298 %, not 1.0000000000000001e-298 %; 3e-7 reads 3e-5 %, not 0.000029999999999999997.
pub fn rounded(x: f64) -> String {
    number(significant(x, 12))
}

/// `x` rounded to `digits` significant digits (at least 1), for a message; non-finite values
/// and 0 as they are.
pub fn significant(x: f64, digits: usize) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    format!("{x:.*e}", digits.max(1) - 1).parse().unwrap_or(x)
}

#[cfg(test)]
mod tests {
    use super::{bound, number, rounded};

    #[test]
    fn derived_values_read_in_twelve_digits() {
        assert_eq!(rounded(1e-300 * 100.0), "1e-298");
        assert_eq!(rounded(3e-7 * 100.0), "3e-5");
        assert_eq!(rounded(0.02 * 100.0), "2");
        assert_eq!(rounded(0.07 * 100.0), "7");
        assert_eq!(number(0.07 * 100.0), "7.000000000000001");
        assert_eq!(rounded(1.0 / 3.0), "0.333333333333");
        assert_eq!(rounded(f64::INFINITY), "inf");
        assert_eq!(rounded(-0.0), "0");
        assert_eq!(rounded(f64::MAX), "1.79769313486e308");
    }

    #[test]
    fn bounds_read_in_six_digits_on_the_accepted_side() {
        assert_eq!(bound(0.0001000001000001, true), "0.000100001");
        assert_eq!(bound(304.47866249966194, true), "304.479");
        assert_eq!(bound(304.47866249966194, false), "304.478");
        assert_eq!(bound(2.0, true), "2");
        assert_eq!(bound(1.2345678e-9, true), "1.23457e-9");
        assert_eq!(bound(-1.2345678e-9, false), "-1.23457e-9");
        for x in [0.1 + 0.2, 1.0 / 3.0, 7.0e12 / 3.0, 2.5e-300 / 3.0] {
            assert!(bound(x, true).parse::<f64>().unwrap() >= x);
            assert!(bound(x, false).parse::<f64>().unwrap() <= x);
        }
    }

    #[test]
    fn input_errors_are_bad_input() {
        use super::{Cause, Error, InputError, Param};
        let all = [
            Error::invalid(Param::Kp, 1.0, "x"),
            InputError::ZeroDenominator.into(),
            InputError::NonFiniteCoefficient {
                index: 0,
                value: f64::NAN,
            }
            .into(),
            InputError::ZeroPolynomial { what: "roots" }.into(),
            InputError::IllPosedFeedback.into(),
            InputError::Improper {
                num_degree: 2,
                den_degree: 1,
            }
            .into(),
            InputError::OutOfRange {
                what: "x".into(),
                reason: "y".into(),
            }
            .into(),
        ];
        for e in all {
            assert_eq!(e.cause(), Cause::Input, "{e}");
            assert!(e.is_bad_input(), "{e}");
            assert!(matches!(e, Error::Input(_)), "{e}");
        }
    }

    #[test]
    fn numerical_errors_are_not_bad_input() {
        use super::{Cause, Error, NumericalError};
        let all: [Error; 4] = [
            NumericalError::RootsDidNotConverge { degree: 3 }.into(),
            NumericalError::RealisationOverflow { tf: "1/s".into() }.into(),
            NumericalError::LoopRealisationOverflow.into(),
            NumericalError::Unresolved { what: "x".into() }.into(),
        ];
        for e in all {
            assert_eq!(e.cause(), Cause::Numerical, "{e}");
            assert!(!e.is_bad_input(), "{e}");
            assert_eq!(e.param(), None);
        }
    }

    #[test]
    fn a_refused_parameter_reads_as_before_and_can_be_renamed() {
        use super::{Error, Matrix, Param, SignalField, SignalName};
        let e = Error::invalid(Param::SettleBand, 3, "must be in (0, 0.5)");
        assert_eq!(
            e.to_string(),
            "parameter `settle_band` = 3: must be in (0, 0.5)"
        );
        assert_eq!(e.param(), Some(Param::SettleBand));
        let flag = |p: Param| (p == Param::SettleBand).then(|| "--settle-band".to_string());
        assert_eq!(
            e.message_with(&flag),
            "--settle-band = 3: must be in (0, 0.5)"
        );
        assert_eq!(e.message_with(&|_| None), e.to_string());
        // Keys as the core printed them before they were typed.
        for (p, key) in [
            (Param::Kp, "kp"),
            (Param::Tf, "tf"),
            (Param::TFinal, "t_final"),
            (Param::TransferFunction, "transfer function"),
            (Param::Matrix(Matrix::D), "D"),
            (
                Param::Signal {
                    signal: "disturbance".into(),
                    field: SignalField::Amplitude,
                },
                "disturbance.amplitude",
            ),
            (
                Param::Signal {
                    signal: SignalName::Input(3),
                    field: SignalField::Sample(7),
                },
                "input 3.sample[7]",
            ),
        ] {
            assert_eq!(p.key(), key);
        }
    }

    #[test]
    fn numbers_are_readable_at_any_magnitude() {
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(-1e308), "-1e308");
        assert_eq!(number(1e-10), "1e-10");
        assert_eq!(number(f64::MIN_POSITIVE / 4.0), "5.562684646268003e-309");
        assert_eq!(number(80.0), "80");
        assert_eq!(number(0.02), "0.02");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(999_999.5), "999999.5");
        assert_eq!(number(1e6), "1e6");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
        // Round trip: the printed text parses back to the same value.
        for x in [1.2345678901234567e-300, 0.1 + 0.2, 123456.789, 7e21] {
            assert_eq!(number(x).parse::<f64>().unwrap(), x);
            assert!(number(x).len() <= 24, "{}", number(x));
        }
    }
}
