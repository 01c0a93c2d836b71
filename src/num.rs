//! Numbers in serialised results: one rule for every typed result of the library.
//!
//! A finite f64 is written as itself (−0 as 0: the sign of a zero carries no information
//! here); +∞ and −∞ as the strings `"inf"` and `"-inf"` (JSON has no infinity); NaN is an
//! error, so a result that holds one cannot be serialised and nothing half-valid is printed.
//! Use with `#[serde(serialize_with = "crate::num::f64")]` (or `opt_f64`, `vec_f64`).

use serde::Serializer;
use serde::ser::{Error as _, SerializeSeq};

/// Serialise one number by the rule above.
pub fn f64<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_nan() {
        Err(S::Error::custom(
            "internal error: a computed value is NaN; nothing was printed",
        ))
    } else if x.is_finite() {
        s.serialize_f64(*x + 0.0)
    } else if *x > 0.0 {
        s.serialize_str("inf")
    } else {
        s.serialize_str("-inf")
    }
}

/// An optional number: `None` as `null`, `Some(x)` as [`f64`] writes `x`.
pub fn opt_f64<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) => f64(v, s),
        None => s.serialize_none(),
    }
}

/// A list of numbers, each as [`f64`] writes it.
pub fn vec_f64<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(xs.len()))?;
    for x in xs {
        seq.serialize_element(&Num(*x))?;
    }
    seq.end()
}

/// A number that serialises by the rule above (for use inside other containers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl serde::Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        f64(&self.0, s)
    }
}

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn infinities_are_strings_nan_is_an_error_negative_zero_is_zero() {
        assert_eq!(serde_json::to_string(&Num(1.5)).unwrap(), "1.5");
        assert_eq!(serde_json::to_string(&Num(-0.0)).unwrap(), "0.0");
        assert_eq!(
            serde_json::to_string(&Num(f64::INFINITY)).unwrap(),
            "\"inf\""
        );
        assert_eq!(
            serde_json::to_string(&Num(f64::NEG_INFINITY)).unwrap(),
            "\"-inf\""
        );
        let err = serde_json::to_string(&Num(f64::NAN)).unwrap_err();
        assert!(err.to_string().contains("NaN"), "{err}");
        assert_eq!(
            serde_json::to_string(&vec![Num(1.0), Num(f64::INFINITY)]).unwrap(),
            "[1.0,\"inf\"]"
        );
    }
}
