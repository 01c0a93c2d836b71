//! JSON helpers: numbers that are never NaN (infinities become the strings "inf"/"-inf"),
//! complex roots as {"re","im"}, polynomials in descending powers.

use pumpgrind::tf::DcGain;
use pumpgrind::{C64, Poly};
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

/// A complex number as {"re","im"}.
pub fn complex(z: C64) -> Value {
    json!({"re": num(z.re), "im": num(z.im)})
}

/// A list of complex numbers.
pub fn complexes(zs: &[C64]) -> Value {
    Value::Array(zs.iter().map(|&z| complex(z)).collect())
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

fn contains_nan(v: &Value) -> bool {
    match v {
        Value::String(s) => s == "nan",
        Value::Array(a) => a.iter().any(contains_nan),
        Value::Object(o) => o.values().any(contains_nan),
        _ => false,
    }
}

/// The DC gain: `{"kind": "finite", "value"}`, `{"kind": "integrating", "order", "gain"}`
/// (gain = lim s^order·G(s)), or `{"kind": "differentiating", "order", "value": 0}`.
pub fn dc_gain(g: DcGain) -> Value {
    match g {
        DcGain::Finite(v) => json!({"kind": "finite", "value": num(v)}),
        DcGain::Integrating { order, gain } => {
            json!({"kind": "integrating", "order": order, "gain": num(gain)})
        }
        DcGain::Differentiating { order } => {
            json!({"kind": "differentiating", "order": order, "value": 0.0})
        }
    }
}
