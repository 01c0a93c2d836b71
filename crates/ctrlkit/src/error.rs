//! The core's typed errors. The binary maps every variant to exit code 2 (bad input)
//! or 1 (a computation that could not be completed), see `app`.

use thiserror::Error;

/// Everything the numerical core can refuse or fail at.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A parameter is outside its accepted range (or not finite).
    #[error("parameter `{name}` = {value}: {accepted}")]
    InvalidParameter {
        /// The parameter's key, as written in the params file or on the command line.
        name: String,
        /// The offending value, formatted for the user.
        value: String,
        /// The accepted range, or the relation that was violated.
        accepted: String,
    },
    /// A parameter key that the tool does not know.
    #[error("unknown parameter `{key}`{}", suggestion_text(.suggestion))]
    UnknownParameter {
        /// The unknown key.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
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
    /// The eigenvalue iteration behind the root finder did not converge.
    #[error("root finder did not converge for a degree-{degree} polynomial")]
    RootsDidNotConverge {
        /// Degree of the polynomial.
        degree: usize,
    },
    /// A negative feedback loop whose closed-loop denominator `1 + G·H` (times the
    /// denominators) is identically zero, so the loop has no transfer function.
    #[error("ill-posed feedback loop: the closed-loop denominator is identically zero")]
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
    /// A value whose computation would leave the f64 range (overflow or underflow): refused
    /// rather than answered with inf, NaN or a rounded-away zero.
    #[error("{what}: {reason}")]
    OutOfRange {
        /// The quantity, as the user gave it.
        what: String,
        /// Why it cannot be represented, and the accepted range.
        reason: String,
    },
    /// A computation on valid input that could not be completed to its stated accuracy
    /// (said instead of answering with a number that may be wrong).
    #[error("{what}")]
    Unresolved {
        /// What could not be resolved, and why.
        what: String,
    },
}

impl Error {
    /// [`Error::InvalidParameter`]: parameter `name` = `value` (formatted with `Display`, as
    /// `format!("{value}")` would) is refused, `accepted` saying what is accepted. The one
    /// way the core and its users build this error.
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        accepted: impl Into<String>,
    ) -> Error {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            accepted: accepted.into(),
        }
    }

    /// What caused the error. The match lists every variant (no wildcard), so a new variant
    /// cannot be added without deciding whether it is bad input or a numerical failure.
    pub fn cause(&self) -> Cause {
        match self {
            Error::InvalidParameter { .. }
            | Error::UnknownParameter { .. }
            | Error::ZeroDenominator
            | Error::NonFiniteCoefficient { .. }
            | Error::ZeroPolynomial { .. }
            | Error::IllPosedFeedback
            | Error::Improper { .. }
            | Error::OutOfRange { .. } => Cause::Input,
            Error::RootsDidNotConverge { .. } | Error::Unresolved { .. } => Cause::Numerical,
        }
    }

    /// `true` when the error is caused by the input (exit code 2), `false` when a computation
    /// could not be completed on valid input (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        self.cause() == Cause::Input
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

fn suggestion_text(s: &Option<String>) -> String {
    match s {
        Some(k) => format!(" (did you mean `{k}`?)"),
        None => String::new(),
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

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

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn causes_split_input_from_numerical_failures() {
        use super::{Cause, Error};
        assert_eq!(Error::invalid("k", 1.0, "x").cause(), Cause::Input);
        assert!(Error::ZeroDenominator.is_bad_input());
        let e = Error::RootsDidNotConverge { degree: 3 };
        assert_eq!(e.cause(), Cause::Numerical);
        assert!(!e.is_bad_input());
        assert!(!Error::Unresolved { what: "x".into() }.is_bad_input());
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
