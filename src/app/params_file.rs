//! Reading `--params FILE`: any subset of the parameters, as bare numbers or as the entry
//! objects that `pumpgrind params --json` prints, on top of the built-in defaults.
//!
//! Every error is one line that starts with the file name (`p.json: …`, with `:LINE:COLUMN`
//! for a syntax error), names the key as written in the file and, for a value out of range,
//! the accepted range.

use std::collections::HashSet;
use std::path::Path;

use pumpgrind::pneumatic::params::{BoreRod, Origin, ParamSpec, SPECS};
use pumpgrind::{ParamSet, Params};
use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};

use super::InputError;

/// Defaults with the overrides of `path` (if any) applied, and the validated SI set.
pub fn load(path: Option<&Path>) -> anyhow::Result<(ParamSet, Params)> {
    let Some(path) = path else {
        let set = ParamSet::defaults();
        let params = set.resolve()?;
        return Ok((set, params));
    };
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| InputError(format!("{name}: cannot read: {e}")))?;
    load_bytes(&name, &bytes).map_err(|e| InputError(format!("{name}{e}")).into())
}

/// The parameter set of a params file's contents; `name` is used for the override origin.
/// The error is the message after the file name (it starts with `:` or `: `).
pub fn load_bytes(name: &str, bytes: &[u8]) -> Result<(ParamSet, Params), String> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        format!(
            ": not UTF-8 text (invalid byte at offset {}): save the file as UTF-8",
            e.valid_up_to()
        )
    })?;
    // A UTF-8 byte-order mark, as some editors write, is not part of the JSON.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let doc = parse_json(text)?;
    let mut set = ParamSet::defaults();
    apply(&mut set, &doc, name).map_err(|e| format!(": {e}"))?;
    let params = set
        .resolve()
        .map_err(|e| format!(": {}", core_message(&e)))?;
    Ok((set, params))
}

/// Parse JSON strictly: a key that appears twice in one object is an error (serde_json would
/// keep the last one silently).
fn parse_json(text: &str) -> Result<Value, String> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = Strict::deserialize(&mut de).and_then(|v| de.end().map(|()| v.0));
    value.map_err(|e| {
        let msg = e.to_string();
        // serde_json appends " at line L column C"; it goes in front, compiler style.
        let msg = match msg.rfind(" at line ") {
            Some(i) => msg[..i].to_string(),
            None => msg,
        };
        let hint = if has_non_finite_literal(text) {
            "; JSON has no NaN or Infinity: write a finite number"
        } else if msg.contains("out of range") {
            "; the number does not fit a 64-bit float"
        } else {
            ""
        };
        if e.line() > 0 {
            format!(":{}:{}: invalid JSON: {msg}{hint}", e.line(), e.column())
        } else {
            format!(": invalid JSON: {msg}{hint}")
        }
    })
}

/// `true` when the text has a bare word NaN, Infinity or inf (any case) outside strings.
fn has_non_finite_literal(text: &str) -> bool {
    let mut in_string = false;
    let mut escaped = false;
    let mut word = String::new();
    let mut found = false;
    let mut check = |w: &mut String| {
        let l = w.to_ascii_lowercase();
        if matches!(l.as_str(), "nan" | "infinity" | "inf") {
            found = true;
        }
        w.clear();
    };
    for c in text.chars() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            continue;
        }
        if c.is_ascii_alphabetic() {
            word.push(c);
            continue;
        }
        check(&mut word);
        if c == '"' {
            in_string = true;
        }
    }
    check(&mut word);
    found
}

/// A JSON value built by a visitor that refuses duplicate keys.
struct Strict(Value);

impl<'de> Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom("a number that is not finite"))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "key {} appears twice in the same object: give it once",
                    quoted(&key)
                )));
            }
            let Strict(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

/// A key or string from the file, quoted and cut to a readable length.
fn quoted(s: &str) -> String {
    const MAX: usize = 40;
    if s.chars().count() > MAX {
        let head: String = s.chars().take(MAX).collect();
        format!("{head:?}…")
    } else {
        format!("{s:?}")
    }
}

/// A core error in the file's words: `key = value: accepted`.
fn core_message(e: &pumpgrind::Error) -> String {
    match e {
        pumpgrind::Error::InvalidParameter {
            name,
            value,
            accepted,
        } => format!("{name} = {value}: {accepted}"),
        other => other.to_string(),
    }
}

/// Apply the overrides of one JSON document.
fn apply(set: &mut ParamSet, doc: &Value, origin: &str) -> Result<(), String> {
    let obj = doc.as_object().ok_or_else(|| {
        format!(
            "the top level must be a JSON object {{\"key\": value, …}}, not {}",
            kind(doc)
        )
    })?;
    // A key given both at the top level and under "parameters" is given twice.
    let mut seen: HashSet<&str> = HashSet::new();
    let mut once = |key: &'static str| -> Result<(), String> {
        if seen.insert(key) {
            Ok(())
        } else {
            Err(format!(
                "parameter {key} is given twice (at the top level and under \"parameters\"): give it once"
            ))
        }
    };
    for (key, value) in obj {
        match key.as_str() {
            "about" => {}
            "parameters" => {
                let params = value.as_object().ok_or_else(|| {
                    format!("\"parameters\" must be an object, not {}", kind(value))
                })?;
                for (k, v) in params {
                    let spec = spec_of(k)?;
                    once(spec.key)?;
                    apply_scalar(set, spec, v, origin)?;
                }
            }
            "cylinders" => apply_cylinders(set, value, origin)?,
            _ => {
                let spec = spec_of(key)?;
                once(spec.key)?;
                apply_scalar(set, spec, value, origin)?;
            }
        }
    }
    Ok(())
}

/// The schema of a key, or the core's unknown-key error with the nearest valid key.
fn spec_of(key: &str) -> Result<&'static ParamSpec, String> {
    SPECS.iter().find(|s| s.key == key).ok_or_else(|| {
        let shown = quoted(key);
        ParamSet::unknown_key(key)
            .to_string()
            .replacen(&format!("`{key}`"), &shown, 1)
    })
}

fn apply_scalar(
    set: &mut ParamSet,
    spec: &ParamSpec,
    v: &Value,
    origin: &str,
) -> Result<(), String> {
    let key = spec.key;
    let value = match v {
        Value::Object(entry) => {
            for field in entry.keys() {
                if ![
                    "value",
                    "unit",
                    "symbol",
                    "source",
                    "origin",
                    "derived_value",
                ]
                .contains(&field.as_str())
                {
                    return Err(format!(
                        "parameter {key}: unknown field {} (an entry has \"value\" and optionally \"unit\", \"symbol\", \"source\")",
                        quoted(field)
                    ));
                }
            }
            if let Some(unit) = entry.get("unit") {
                check_unit(key, spec.unit, unit)?;
            }
            let inner = entry
                .get("value")
                .ok_or_else(|| format!("parameter {key}: the entry has no \"value\""))?;
            scalar(key, inner)?
        }
        other => scalar(key, other)?,
    };
    set.set(key, value, Origin::Override(origin.into()))
        .map_err(|e| core_message(&e))
}

fn scalar(key: &str, v: &Value) -> Result<Option<f64>, String> {
    match v {
        Value::Null => Ok(None),
        // Without serde_json's arbitrary precision every number is an f64 (u64/i64 convert).
        Value::Number(n) => n
            .as_f64()
            .map(Some)
            .ok_or_else(|| format!("{key} = {n}: not a number")),
        Value::String(s) if s.trim().parse::<f64>().is_ok() => Err(format!(
            "{key} = {}: a string; write the number without quotes",
            quoted(s)
        )),
        Value::String(s) => Err(format!(
            "{key} = {}: expected a number, got a string",
            quoted(s)
        )),
        other => Err(format!("{key}: expected a number, got {}", kind(other))),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A unit written without decoration: lower case, no spaces, dots, `·`, `*` or `⋅`, `^` and
/// superscripts as digits.
fn canonical_unit(u: &str) -> String {
    let mut s = String::new();
    for c in u.chars().flat_map(char::to_lowercase) {
        match c {
            ' ' | '\t' | '·' | '⋅' | '*' | '.' | '^' | '•' => {}
            '²' => s.push('2'),
            '³' => s.push('3'),
            '–' | '—' | '−' => s.push('-'),
            c => s.push(c),
        }
    }
    s
}

/// The spellings accepted for the unit a key names (as `canonical_unit` writes them).
fn unit_spellings(unit: &str) -> &'static [&'static str] {
    match unit {
        "MPa (absolute)" => &[
            "mpa",
            "mpa(absolute)",
            "mpa(abs)",
            "mpaabs",
            "mpaabsolute",
            "mpa(a)",
            "mpaa",
        ],
        "MPa" => &["mpa"],
        "J/(kg·K)" => &[
            "j/(kgk)",
            "j/kg/k",
            "j/kgk",
            "j/(kg×k)",
            "nm/(kgk)",
            "nm/kg/k",
            "m2/(s2k)",
            "m2/s2/k",
            "j(kgk)-1",
            "jkg-1k-1",
        ],
        "1" => &["1", "", "-", "none", "dimensionless", "–"],
        "K" => &["k", "kelvin"],
        "kg" => &["kg"],
        "mm" => &["mm"],
        "m/V" => &["m/v", "mv-1"],
        "N·s/m" => &["ns/m", "n/(m/s)", "nsm-1", "kg/s"],
        "N" => &["n"],
        "V" => &["v"],
        _ => &[],
    }
}

/// A `unit` field must name the unit of its key, spelled any common way: `MPa` for a
/// `…_mpa` key, `J/(kg*K)` for `J/(kg·K)`, upper or lower case. A gauge pressure is refused,
/// since the pressures are absolute.
fn check_unit(key: &str, want: &'static str, given: &Value) -> Result<(), String> {
    let Some(text) = given.as_str() else {
        return Err(format!(
            "parameter {key}: \"unit\" must be a string such as \"{want}\", not {}",
            kind(given)
        ));
    };
    let c = canonical_unit(text);
    if want.contains("absolute") && (c.contains("gauge") || c.ends_with("(g)") || c == "mpag") {
        return Err(format!(
            "parameter {key}: unit {} is a gauge pressure; the key takes an absolute pressure in MPa (add the atmospheric pressure)",
            quoted(text)
        ));
    }
    if c == canonical_unit(want) || unit_spellings(want).contains(&c.as_str()) {
        return Ok(());
    }
    Err(format!(
        "parameter {key}: unit {} does not match the key's unit \"{want}\" (convert the value to {want})",
        quoted(text)
    ))
}

fn apply_cylinders(set: &mut ParamSet, v: &Value, origin: &str) -> Result<(), String> {
    let obj = v.as_object().ok_or_else(|| {
        format!(
            "\"cylinders\" must be an object with \"bores\" and/or \"strokes_mm\", not {}",
            kind(v)
        )
    })?;
    let mut bores = None;
    let mut strokes = None;
    for (key, value) in obj {
        match key.as_str() {
            "source" | "origin" => {}
            "bores" => {
                let list = value.as_array().ok_or_else(|| {
                    format!(
                        "cylinders.bores must be an array of {{\"bore_mm\": …, \"rod_mm\": …}}, not {}",
                        kind(value)
                    )
                })?;
                let mut out = Vec::with_capacity(list.len());
                for (i, b) in list.iter().enumerate() {
                    let entry = b.as_object().ok_or_else(|| {
                        format!(
                            "cylinders.bores[{i}] must be an object {{\"bore_mm\": …, \"rod_mm\": …}}, not {}",
                            kind(b)
                        )
                    })?;
                    if let Some(field) = entry.keys().find(|k| *k != "bore_mm" && *k != "rod_mm") {
                        return Err(format!(
                            "cylinders.bores[{i}]: unknown field {} (an entry has \"bore_mm\" and \"rod_mm\")",
                            quoted(field)
                        ));
                    }
                    let field = |name: &str| -> Result<f64, String> {
                        let path = format!("cylinders.bores[{i}].{name}");
                        let x = entry
                            .get(name)
                            .ok_or_else(|| format!("cylinders.bores[{i}] has no \"{name}\""))?;
                        scalar(&path, x)?.ok_or_else(|| format!("{path} = null: expected a number"))
                    };
                    out.push(BoreRod {
                        bore_mm: field("bore_mm")?,
                        rod_mm: field("rod_mm")?,
                    });
                }
                bores = Some(out);
            }
            "strokes_mm" => {
                let list = value.as_array().ok_or_else(|| {
                    format!(
                        "cylinders.strokes_mm must be an array of numbers, not {}",
                        kind(value)
                    )
                })?;
                let mut out = Vec::with_capacity(list.len());
                for (i, s) in list.iter().enumerate() {
                    let path = format!("cylinders.strokes_mm[{i}]");
                    out.push(
                        scalar(&path, s)?
                            .ok_or_else(|| format!("{path} = null: expected a number"))?,
                    );
                }
                strokes = Some(out);
            }
            other => {
                return Err(ParamSet::unknown_key(&format!("cylinders.{other}")).to_string());
            }
        }
    }
    set.set_cylinders(bores, strokes, Origin::Override(origin.into()))
        .map_err(|e| core_message(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        load_bytes("p.json", text.as_bytes()).unwrap_err()
    }

    #[test]
    fn byte_order_mark_is_accepted() {
        let (set, _) = load_bytes("p.json", "\u{feff}{\"load_mass_kg\": 7}".as_bytes()).unwrap();
        assert_eq!(set.get("load_mass_kg").unwrap(), Some(7.0));
    }

    #[test]
    fn nan_is_mentioned_only_when_the_file_has_it() {
        let e = err(r#"{"supply_pressure_mpa": NaN}"#);
        assert!(e.contains("NaN or Infinity") && e.starts_with(":1:"), "{e}");
        let e = err(r#"{"supply_pressure_mpa": -Infinity}"#);
        assert!(e.contains("NaN or Infinity"), "{e}");
        for t in [
            r#"{"supply_pressure_mpa": 0.7,}"#,
            r#"{"about": "NaN inf", "x": }"#,
            "{",
        ] {
            let e = err(t);
            assert!(
                e.contains("invalid JSON") && !e.contains("NaN or"),
                "{t}: {e}"
            );
        }
        assert!(err(r#"{"load_mass_kg": 1e400}"#).contains("64-bit float"));
    }

    #[test]
    fn units_are_matched_by_meaning() {
        for (key, unit) in [
            ("supply_pressure_mpa", "MPa"),
            ("supply_pressure_mpa", "mpa"),
            ("supply_pressure_mpa", "MPa abs"),
            ("supply_pressure_mpa", "MPa (absolute)"),
            ("balance_pressure_drop_mpa", "MPa"),
            ("gas_constant_j_per_kg_k", "J/(kg*K)"),
            ("gas_constant_j_per_kg_k", "J/kg/K"),
            ("viscous_damping_n_s_per_m", "N s/m"),
            ("viscous_damping_n_s_per_m", "Ns/m"),
            ("isentropic_index", "-"),
            ("isentropic_index", ""),
            ("temperature_k", "K"),
            ("valve_gain_m_per_v", "m/V"),
        ] {
            // The default value of each key, so only the unit is under test.
            let value = ParamSet::defaults().get(key).unwrap().unwrap();
            let t = format!(r#"{{"{key}": {{"value": {value}, "unit": "{unit}"}}}}"#);
            assert!(load_bytes("p.json", t.as_bytes()).is_ok(), "{key} {unit}");
        }
        for (key, unit) in [
            ("supply_pressure_mpa", "bar"),
            ("supply_pressure_mpa", "kPa"),
            ("supply_pressure_mpa", "MPa (gauge)"),
            ("load_mass_kg", "g"),
            ("temperature_k", "°C"),
        ] {
            let t = format!(r#"{{"{key}": {{"value": 1, "unit": "{unit}"}}}}"#);
            let e = err(&t);
            assert!(e.contains(key) && e.contains(unit), "{e}");
        }
    }

    #[test]
    fn duplicates_are_refused() {
        assert!(err(r#"{"load_mass_kg": 5, "load_mass_kg": 6}"#).contains("twice"));
        assert!(err(r#"{"load_mass_kg": 5, "parameters": {"load_mass_kg": 6}}"#).contains("twice"));
        assert!(
            err(r#"{"cylinders": {"bores": [{"bore_mm": 50, "rod_mm": 20}, {"bore_mm": 50, "rod_mm": 16}]}}"#)
                .contains("listed twice")
        );
    }

    #[test]
    fn duplicate_cylinders_are_kept_once() {
        let t = r#"{"cylinders": {"bores": [{"bore_mm": 50, "rod_mm": 20}, {"bore_mm": 50, "rod_mm": 20}, {"bore_mm": 32, "rod_mm": 12}], "strokes_mm": [100, 50, 100]}}"#;
        let (set, _) = load_bytes("p.json", t.as_bytes()).unwrap();
        assert_eq!(set.bores.len(), 2);
        assert_eq!(set.strokes_mm, vec![100.0, 50.0]);
        assert_eq!(pumpgrind::pneumatic::table2(&set).unwrap().len(), 4);
    }

    #[test]
    fn errors_name_the_key_and_range() {
        let e = err(r#"{"load_mass_kg": 1e308}"#);
        assert!(
            e.contains("load_mass_kg = 1e308") && e.contains("[0.001, 10000] kg"),
            "{e}"
        );
        let e = err(r#"{"cylinders": {"bores": [{"bore_mm": 1e308, "rod_mm": 20}]}}"#);
        assert!(
            e.contains("cylinders.bores[0].bore_mm = 1e308") && e.contains("[1, 1000] mm"),
            "{e}"
        );
        let e = err(r#"{"cylinders": {"strokes_mm": [100, -1]}}"#);
        assert!(e.contains("cylinders.strokes_mm[1] = -1"), "{e}");
        let e = err(r#"{"supply_pressure_mpa": "0.7"}"#);
        assert!(e.contains("without quotes"), "{e}");
        // A supply edge without a pressure drop f64 can resolve (K1 would vanish, K2 be NaN).
        let e = err(r#"{"rodless_pressure_mpa": 0.6999999999}"#);
        assert!(
            e.contains("rodless_pressure_mpa") && e.contains("1 ppm"),
            "{e}"
        );
        let e = err(r#"{"balance_pressure_drop_mpa": 1e-6, "supply_pressure_mpa": 100}"#);
        assert!(
            e.contains("balance_pressure_drop_mpa") && e.contains("supply edge"),
            "{e}"
        );
        let e = err("\u{0}\u{1}");
        assert!(e.contains("invalid JSON"), "{e}");
        assert!(
            load_bytes("p.json", &[0xff, 0xfe])
                .unwrap_err()
                .contains("UTF-8")
        );
    }
}
