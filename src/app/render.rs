//! Rendering shared by the commands: the JSON of a typed study result.

use serde::Serialize;

/// Pretty-printed JSON of `x` with a trailing newline, keys in the order of its fields. A NaN
/// anywhere is an error ([`pumpgrind::num`]), so nothing half-valid is printed.
pub fn json<T: Serialize>(x: &T) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(x)?;
    s.push('\n');
    Ok(s)
}
