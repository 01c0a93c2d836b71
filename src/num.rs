//! Numbers in serialised results: one rule for every typed result of the library.
//!
//! A finite f64 is written as itself (−0 as 0: the sign of a zero carries no information
//! here); +∞ and −∞ as the strings `"inf"` and `"-inf"` (JSON has no infinity); NaN is an
//! error, so a result that holds one cannot be serialised and nothing half-valid is printed.
//! Use with `#[serde(serialize_with = "crate::num::f64")]` (or `opt_f64`, `vec_f64`).

use serde::ser::{Error as _, SerializeSeq};
use serde::{Serialize as _, Serializer};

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

/// An optional number: `None` as `null`, `Some(x)` as [`f64()`] writes `x`.
pub fn opt_f64<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) => f64(v, s),
        None => s.serialize_none(),
    }
}

/// A list of numbers, each as [`f64()`] writes it.
pub fn vec_f64<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(xs.len()))?;
    for x in xs {
        seq.serialize_element(&Num(*x))?;
    }
    seq.end()
}

/// A value whose `Display` text is its serialised form (a typed reason, a stop reason):
/// `#[serde(serialize_with = "crate::num::display")]`.
pub fn display<T: std::fmt::Display, S: Serializer>(x: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// A number that serialises by the rule above (for use inside other containers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl serde::Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        f64(&self.0, s)
    }
}

/// A complex number as `{"re", "im"}`, each part by the rule above.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Complex {
    /// Real part.
    #[serde(serialize_with = "f64")]
    pub re: f64,
    /// Imaginary part.
    #[serde(serialize_with = "f64")]
    pub im: f64,
}

/// A list of complex numbers, each as [`Complex`] writes it.
pub fn complexes<S: Serializer>(zs: &[crate::C64], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(zs.iter().map(|z| Complex { re: z.re, im: z.im }))
}

/// A polynomial as its coefficients in descending powers, each by the rule above.
pub fn poly<S: Serializer>(p: &crate::Poly, s: S) -> Result<S::Ok, S::Error> {
    vec_f64(&p.descending(), s)
}

/// The DC gain of a transfer function (docs/json.md): `{"kind": "finite", "value"}`,
/// `{"kind": "integrating", "order", "gain"}` (gain = lim s^order·G(s)), or
/// `{"kind": "differentiating", "order", "value": 0}`.
pub fn dc_gain<S: Serializer>(g: &crate::tf::DcGain, s: S) -> Result<S::Ok, S::Error> {
    use crate::tf::DcGain;
    #[derive(serde::Serialize)]
    #[serde(tag = "kind", rename_all = "lowercase")]
    enum Shown {
        Finite { value: Num },
        Integrating { order: usize, gain: Num },
        Differentiating { order: usize, value: Num },
    }
    match *g {
        DcGain::Finite(v) => Shown::Finite { value: Num(v) },
        DcGain::Integrating { order, gain } => Shown::Integrating {
            order,
            gain: Num(gain),
        },
        DcGain::Differentiating { order } => Shown::Differentiating {
            order,
            value: Num(0.0),
        },
    }
    .serialize(s)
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
