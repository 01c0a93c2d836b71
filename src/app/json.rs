//! JSON helpers: numbers that are never NaN (infinities become the strings "inf"/"-inf"),
//! polynomials in descending powers.

use pumpgrind::Poly;
use serde_json::{Value, json};

/// A number as JSON: finite as is, ±∞ as "inf"/"-inf". NaN should never reach here; if it
/// does, it becomes the marker "nan", which [`to_string`] refuses to print.
pub fn num(x: f64) -> Value {
    if x.is_finite() {
        // −0 prints as 0: the sign of a zero carries no information here.
        json!(x + 0.0)
    } else if x.is_nan() {
        json!("nan")
    } else if x > 0.0 {
        json!("inf")
    } else {
        json!("-inf")
    }
}

/// Polynomial coefficients in descending powers.
pub fn poly(p: &Poly) -> Value {
    Value::Array(p.descending().into_iter().map(num).collect())
}

/// Pretty-printed JSON with a trailing newline; an error if any value is NaN.
pub fn to_string(v: &Value) -> anyhow::Result<String> {
    if contains_nan(v) {
        anyhow::bail!("internal error: a computed value is NaN; nothing was printed");
    }
    let mut s = serde_json::to_string_pretty(v)?;
    s.push('\n');
    Ok(s)
}

/// A typed result as pretty-printed JSON with a trailing newline. Numbers go through
/// `pumpgrind::num`, so a NaN anywhere is a serialisation error and nothing is printed.
pub fn typed<T: serde::Serialize>(v: &T) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(v)?;
    s.push('\n');
    Ok(s)
}

fn contains_nan(v: &Value) -> bool {
    match v {
        Value::String(s) => s == "nan",
        Value::Array(a) => a.iter().any(contains_nan),
        Value::Object(o) => o.values().any(contains_nan),
        _ => false,
    }
}
