//! The text of a params file (`--params FILE`, Python's `params(file=…)`): any subset of the
//! parameters, as bare numbers or as the entry objects that `pumpgrind params --json` prints,
//! on top of the built-in defaults. No I/O: the caller reads the file and passes its bytes.
//!
//! The text is read with serde in two passes: a strict JSON value (syntax errors with their
//! position, duplicate keys refused), then the typed structure of the file (parameters as
//! numbers or entry objects with a checked unit, the cylinder table) deserialised from it onto
//! the defaults in document order.
//!
//! Every error is one line that starts with the file name (`p.json: …`, with `:LINE:COLUMN`
//! for a syntax error), names the key as written in the file and, for a value out of range,
//! the accepted range.

use std::collections::HashSet;

use serde::de::{self, Deserialize, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};

use crate::pneumatic::params::{BoreRod, Origin, ParamSpec, SPECS};
use crate::{ParamSet, Params};

/// A params file refused: one line, `{file}{detail}` (`p.json: load_mass_kg = -5: …`,
/// `p.json:1:27: invalid JSON: …`). Always bad input.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}{detail}")]
pub struct ParamsTextError {
    /// The file's name, as given to [`parse`].
    pub file: String,
    /// The message after the name: it starts with `:` (a position) or `: `.
    pub detail: String,
}

/// The parameter set of a params file's contents (`bytes`, UTF-8 JSON) on the defaults;
/// `file_label` (the file's name) is the origin of its overrides and starts each message.
///
/// ```
/// use pumpgrind::pneumatic::params_text::parse;
/// let (set, params) = parse(br#"{"load_mass_kg": 5}"#, "p.json")?;
/// assert_eq!(set.get("load_mass_kg").unwrap(), Some(5.0));
/// let e = parse(br#"{"load_mass_kg": -5}"#, "p.json").unwrap_err();
/// assert!(e.to_string().starts_with("p.json: load_mass_kg = -5"));
/// # let _ = params;
/// # Ok::<(), pumpgrind::pneumatic::params_text::ParamsTextError>(())
/// ```
pub fn parse(bytes: &[u8], file_label: &str) -> Result<(ParamSet, Params), ParamsTextError> {
    parse_detail(file_label, bytes).map_err(|detail| ParamsTextError {
        file: file_label.to_string(),
        detail,
    })
}

/// [`parse`] with the error as the message after the file name.
fn parse_detail(name: &str, bytes: &[u8]) -> Result<(ParamSet, Params), String> {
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
    Document {
        set: &mut set,
        origin: name,
    }
    .deserialize(&doc)
    .map_err(|e| format!(": {e}"))?;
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
fn core_message(e: &crate::Error) -> String {
    e.message_with(&crate::error::Names {
        core: &|p| Some(p.key()),
        domain: &|p| Some(p.key()),
    })
}

// ---------------------------------------------------------------------------------------------
// The file's structure, deserialised onto the defaults.
//
// The document is first read as a [`Strict`] value (syntax errors and duplicate keys, with
// their position); then the typed structure below is deserialised from it with serde, in
// document order, each key applied to the set as it comes ([`DeserializeSeed`] over the
// set), so the first problem in the file is the one reported. Every message says what was
// expected and what the file has ("…, not an array").

/// What a JSON value is, in words ("a number", "an object").
#[derive(Debug, Clone, Copy)]
enum Kind {
    Null,
    Bool,
    Number,
    Str,
    Array,
    Object,
}

impl Kind {
    fn words(self) -> &'static str {
        match self {
            Kind::Null => "null",
            Kind::Bool => "a boolean",
            Kind::Number => "a number",
            Kind::Str => "a string",
            Kind::Array => "an array",
            Kind::Object => "an object",
        }
    }
}

/// A visitor that refuses the JSON kinds it does not list, each with its own message.
trait Refuse {
    /// The message for a value of the wrong kind.
    fn wrong(&self, kind: Kind) -> String;
}

/// `visit_*` methods that refuse the given kinds through [`Refuse::wrong`].
macro_rules! refuse {
    ($($kind:ident)*) => { $( refuse!(@ $kind); )* };
    (@ null) => {
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Null)))
        }
    };
    (@ bool) => {
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Bool)))
        }
    };
    (@ number) => {
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Number)))
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Number)))
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Number)))
        }
    };
    (@ str) => {
        fn visit_str<E: de::Error>(self, _: &str) -> Result<Self::Value, E> {
            Err(E::custom(self.wrong(Kind::Str)))
        }
    };
    (@ array) => {
        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(de::Error::custom(self.wrong(Kind::Array)))
        }
    };
    (@ object) => {
        fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(de::Error::custom(self.wrong(Kind::Object)))
        }
    };
}

/// The whole file, applied onto `set`: `{"about"?, "parameters"?: {key: entry}, "cylinders"?,
/// key: entry, …}`.
struct Document<'a> {
    set: &'a mut ParamSet,
    origin: &'a str,
}

/// The keys given so far: a key given both at the top level and under "parameters" is given
/// twice.
type Seen = HashSet<&'static str>;

fn once(seen: &mut Seen, key: &'static str) -> Result<(), String> {
    if seen.insert(key) {
        Ok(())
    } else {
        Err(format!(
            "parameter {key} is given twice (at the top level and under \"parameters\"): give it once"
        ))
    }
}

impl<'de> DeserializeSeed<'de> for Document<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl Refuse for Document<'_> {
    fn wrong(&self, kind: Kind) -> String {
        format!(
            "the top level must be a JSON object {{\"key\": value, …}}, not {}",
            kind.words()
        )
    }
}

impl<'de> Visitor<'de> for Document<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON object")
    }
    refuse!(null bool number str array);
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = Seen::new();
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "about" => {
                    map.next_value::<de::IgnoredAny>()?;
                }
                "parameters" => map.next_value_seed(Parameters {
                    set: &mut *self.set,
                    origin: self.origin,
                    seen: &mut seen,
                })?,
                "cylinders" => {
                    let c: CylindersFile = map.next_value()?;
                    self.set
                        .set_cylinders(c.bores, c.strokes_mm, Origin::Override(self.origin.into()))
                        .map_err(|e| de::Error::custom(core_message(&e)))?;
                }
                _ => {
                    let spec = spec_of(&key).map_err(de::Error::custom)?;
                    once(&mut seen, spec.key).map_err(de::Error::custom)?;
                    let value = map.next_value_seed(Scalar::entry(spec))?;
                    apply(self.set, spec, value, self.origin).map_err(de::Error::custom)?;
                }
            }
        }
        Ok(())
    }
}

/// `"parameters": {key: entry, …}`.
struct Parameters<'a> {
    set: &'a mut ParamSet,
    origin: &'a str,
    seen: &'a mut Seen,
}

impl<'de> DeserializeSeed<'de> for Parameters<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl Refuse for Parameters<'_> {
    fn wrong(&self, kind: Kind) -> String {
        format!("\"parameters\" must be an object, not {}", kind.words())
    }
}

impl<'de> Visitor<'de> for Parameters<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an object of parameters")
    }
    refuse!(null bool number str array);
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(key) = map.next_key::<String>()? {
            let spec = spec_of(&key).map_err(de::Error::custom)?;
            once(self.seen, spec.key).map_err(de::Error::custom)?;
            let value = map.next_value_seed(Scalar::entry(spec))?;
            apply(self.set, spec, value, self.origin).map_err(de::Error::custom)?;
        }
        Ok(())
    }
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

fn apply(
    set: &mut ParamSet,
    spec: &ParamSpec,
    value: Result<Option<f64>, String>,
    origin: &str,
) -> Result<(), String> {
    set.set(spec.key, value?, Origin::Override(origin.into()))
        .map_err(|e| core_message(&e))
}

/// One number (or `null`) named `name`; with `entry`, also an entry object
/// `{"value", "unit"?, "symbol"?, "source"?, "origin"?, "derived_value"?}` whose unit is
/// checked against `spec`. Its value is the number or the message for what the file has
/// instead, so that the caller decides which problem of an object comes first.
struct Scalar<'a> {
    name: &'a str,
    entry: Option<&'a ParamSpec>,
}

impl<'a> Scalar<'a> {
    fn entry(spec: &'a ParamSpec) -> Scalar<'a> {
        Scalar {
            name: spec.key,
            entry: Some(spec),
        }
    }
    fn number(name: &'a str) -> Scalar<'a> {
        Scalar { name, entry: None }
    }
    fn got(&self, kind: Kind) -> String {
        format!("{}: expected a number, got {}", self.name, kind.words())
    }
}

impl<'de> DeserializeSeed<'de> for Scalar<'_> {
    type Value = Result<Option<f64>, String>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Scalar<'_> {
    type Value = Result<Option<f64>, String>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number")
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(Ok(None))
    }
    // Without serde_json's arbitrary precision every number is an f64 (u64/i64 convert).
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(Ok(Some(v as f64)))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(Ok(Some(v as f64)))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(Ok(Some(v)))
    }
    fn visit_bool<E>(self, _: bool) -> Result<Self::Value, E> {
        Ok(Err(self.got(Kind::Bool)))
    }
    fn visit_str<E>(self, s: &str) -> Result<Self::Value, E> {
        Ok(Err(if s.trim().parse::<f64>().is_ok() {
            format!(
                "{} = {}: a string; write the number without quotes",
                self.name,
                quoted(s)
            )
        } else {
            format!(
                "{} = {}: expected a number, got a string",
                self.name,
                quoted(s)
            )
        }))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        while seq.next_element::<de::IgnoredAny>()?.is_some() {}
        Ok(Err(self.got(Kind::Array)))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let Some(spec) = self.entry else {
            while map
                .next_entry::<de::IgnoredAny, de::IgnoredAny>()?
                .is_some()
            {}
            return Ok(Err(self.got(Kind::Object)));
        };
        let key = spec.key;
        // Read the whole entry, then report in order: an unknown field, the unit, the value.
        let mut unknown: Option<String> = None;
        let mut unit: Option<UnitField> = None;
        let mut value: Option<Result<Option<f64>, String>> = None;
        while let Some(field) = map.next_key::<String>()? {
            match field.as_str() {
                "value" => value = Some(map.next_value_seed(Scalar::number(key))?),
                "unit" => unit = Some(map.next_value()?),
                "symbol" | "source" | "origin" | "derived_value" => {
                    map.next_value::<de::IgnoredAny>()?;
                }
                _ => {
                    map.next_value::<de::IgnoredAny>()?;
                    unknown.get_or_insert(field);
                }
            }
        }
        if let Some(field) = unknown {
            return Ok(Err(format!(
                "parameter {key}: unknown field {} (an entry has \"value\" and optionally \"unit\", \"symbol\", \"source\")",
                quoted(&field)
            )));
        }
        if let Some(unit) = unit
            && let Err(e) = check_unit(key, spec.unit, unit)
        {
            return Ok(Err(e));
        }
        Ok(value.unwrap_or_else(|| Err(format!("parameter {key}: the entry has no \"value\""))))
    }
}

/// An entry's `"unit"`: the text, or the kind of value given instead.
enum UnitField {
    Text(String),
    Not(Kind),
}

impl<'de> Deserialize<'de> for UnitField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = UnitField;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a unit")
            }
            fn visit_str<E>(self, s: &str) -> Result<UnitField, E> {
                Ok(UnitField::Text(s.to_string()))
            }
            fn visit_unit<E>(self) -> Result<UnitField, E> {
                Ok(UnitField::Not(Kind::Null))
            }
            fn visit_bool<E>(self, _: bool) -> Result<UnitField, E> {
                Ok(UnitField::Not(Kind::Bool))
            }
            fn visit_u64<E>(self, _: u64) -> Result<UnitField, E> {
                Ok(UnitField::Not(Kind::Number))
            }
            fn visit_i64<E>(self, _: i64) -> Result<UnitField, E> {
                Ok(UnitField::Not(Kind::Number))
            }
            fn visit_f64<E>(self, _: f64) -> Result<UnitField, E> {
                Ok(UnitField::Not(Kind::Number))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<UnitField, A::Error> {
                while seq.next_element::<de::IgnoredAny>()?.is_some() {}
                Ok(UnitField::Not(Kind::Array))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<UnitField, A::Error> {
                while map
                    .next_entry::<de::IgnoredAny, de::IgnoredAny>()?
                    .is_some()
                {}
                Ok(UnitField::Not(Kind::Object))
            }
        }
        d.deserialize_any(V)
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
        "N/m" => &["n/m", "nm-1"],
        "V/N" => &["v/n", "vn-1"],
        "m³/(s·Pa) ANR" => &[
            "m3/(spa)",
            "m3/(pas)",
            "m3/s/pa",
            "m3/(spa)anr",
            "m3/(spa)(anr)",
            "m3/s/paanr",
            "m3s-1pa-1",
            "m3s-1pa-1anr",
        ],
        _ => &[],
    }
}

/// A `unit` field must name the unit of its key, spelled any common way: `MPa` for a
/// `…_mpa` key, `J/(kg*K)` for `J/(kg·K)`, upper or lower case. A gauge pressure is refused,
/// since the pressures are absolute.
fn check_unit(key: &str, want: &'static str, given: UnitField) -> Result<(), String> {
    let text = match given {
        UnitField::Text(t) => t,
        UnitField::Not(kind) => {
            return Err(format!(
                "parameter {key}: \"unit\" must be a string such as \"{want}\", not {}",
                kind.words()
            ));
        }
    };
    let text = text.as_str();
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

/// `"cylinders": {"bores"?: [{"bore_mm", "rod_mm"}, …], "strokes_mm"?: [L, …],
/// "source"?, "origin"?}`: replaces Table 2 (validated by [`ParamSet::set_cylinders`]).
struct CylindersFile {
    bores: Option<Vec<BoreRod>>,
    strokes_mm: Option<Vec<f64>>,
}

impl<'de> Deserialize<'de> for CylindersFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(CylindersVisitor)
    }
}

struct CylindersVisitor;

impl Refuse for CylindersVisitor {
    fn wrong(&self, kind: Kind) -> String {
        format!(
            "\"cylinders\" must be an object with \"bores\" and/or \"strokes_mm\", not {}",
            kind.words()
        )
    }
}

impl<'de> Visitor<'de> for CylindersVisitor {
    type Value = CylindersFile;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a cylinder table")
    }
    refuse!(null bool number str array);
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<CylindersFile, A::Error> {
        let mut out = CylindersFile {
            bores: None,
            strokes_mm: None,
        };
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "source" | "origin" => {
                    map.next_value::<de::IgnoredAny>()?;
                }
                "bores" => out.bores = Some(map.next_value_seed(Bores)?),
                "strokes_mm" => out.strokes_mm = Some(map.next_value_seed(Strokes)?),
                other => {
                    return Err(de::Error::custom(
                        ParamSet::unknown_key(&format!("cylinders.{other}")).to_string(),
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// `"bores": [{"bore_mm", "rod_mm"}, …]`.
struct Bores;

impl<'de> DeserializeSeed<'de> for Bores {
    type Value = Vec<BoreRod>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl Refuse for Bores {
    fn wrong(&self, kind: Kind) -> String {
        format!(
            "cylinders.bores must be an array of {{\"bore_mm\": …, \"rod_mm\": …}}, not {}",
            kind.words()
        )
    }
}

impl<'de> Visitor<'de> for Bores {
    type Value = Vec<BoreRod>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a list of bores")
    }
    refuse!(null bool number str object);
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        while let Some(b) = seq.next_element_seed(Bore(out.len()))? {
            out.push(b);
        }
        Ok(out)
    }
}

/// `cylinders.bores[i]`.
struct Bore(usize);

impl<'de> DeserializeSeed<'de> for Bore {
    type Value = BoreRod;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl Refuse for Bore {
    fn wrong(&self, kind: Kind) -> String {
        format!(
            "cylinders.bores[{}] must be an object {{\"bore_mm\": …, \"rod_mm\": …}}, not {}",
            self.0,
            kind.words()
        )
    }
}

impl<'de> Visitor<'de> for Bore {
    type Value = BoreRod;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a bore with its rod")
    }
    refuse!(null bool number str array);
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<BoreRod, A::Error> {
        let i = self.0;
        let path = |name: &str| format!("cylinders.bores[{i}].{name}");
        let (bore_path, rod_path) = (path("bore_mm"), path("rod_mm"));
        // Read the whole entry, then report in order: an unknown field, bore_mm, rod_mm.
        let mut unknown: Option<String> = None;
        let (mut bore, mut rod) = (None, None);
        while let Some(field) = map.next_key::<String>()? {
            match field.as_str() {
                "bore_mm" => bore = Some(map.next_value_seed(Scalar::number(&bore_path))?),
                "rod_mm" => rod = Some(map.next_value_seed(Scalar::number(&rod_path))?),
                _ => {
                    map.next_value::<de::IgnoredAny>()?;
                    unknown.get_or_insert(field);
                }
            }
        }
        if let Some(field) = unknown {
            return Err(de::Error::custom(format!(
                "cylinders.bores[{i}]: unknown field {} (an entry has \"bore_mm\" and \"rod_mm\")",
                quoted(&field)
            )));
        }
        let number = |x: Option<Result<Option<f64>, String>>, name: &str, path: &str| {
            x.ok_or_else(|| format!("cylinders.bores[{i}] has no \"{name}\""))??
                .ok_or_else(|| format!("{path} = null: expected a number"))
        };
        Ok(BoreRod {
            bore_mm: number(bore, "bore_mm", &bore_path).map_err(de::Error::custom)?,
            rod_mm: number(rod, "rod_mm", &rod_path).map_err(de::Error::custom)?,
        })
    }
}

/// `"strokes_mm": [L, …]`.
struct Strokes;

impl<'de> DeserializeSeed<'de> for Strokes {
    type Value = Vec<f64>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl Refuse for Strokes {
    fn wrong(&self, kind: Kind) -> String {
        format!(
            "cylinders.strokes_mm must be an array of numbers, not {}",
            kind.words()
        )
    }
}

impl<'de> Visitor<'de> for Strokes {
    type Value = Vec<f64>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a list of strokes")
    }
    refuse!(null bool number str object);
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        loop {
            let path = format!("cylinders.strokes_mm[{}]", out.len());
            let Some(x) = seq.next_element_seed(Scalar::number(&path))? else {
                return Ok(out);
            };
            let x = x
                .and_then(|x| x.ok_or_else(|| format!("{path} = null: expected a number")))
                .map_err(de::Error::custom)?;
            out.push(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_bytes(name: &str, bytes: &[u8]) -> Result<(ParamSet, Params), String> {
        parse_detail(name, bytes)
    }

    fn err(text: &str) -> String {
        load_bytes("p.json", text.as_bytes()).unwrap_err()
    }

    #[test]
    fn the_error_is_the_file_name_then_the_detail() {
        let e = parse(br#"{"load_mass_kg": 5, "load_mass_kg": 6}"#, "dir/p.json").unwrap_err();
        assert_eq!(e.file, "dir/p.json");
        assert_eq!(e.to_string(), format!("dir/p.json{}", e.detail));
        assert!(
            e.detail.starts_with(':') && e.detail.contains("twice"),
            "{e}"
        );
        let (set, _) = parse(b"{}", "p.json").unwrap();
        assert_eq!(set, ParamSet::defaults());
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
            ("sonic_conductance_m3_per_s_pa", "m3/(s·Pa)"),
            ("sonic_conductance_m3_per_s_pa", "m³/(s·Pa)"),
            ("sonic_conductance_m3_per_s_pa", "m^3/(s Pa)"),
            ("sonic_conductance_m3_per_s_pa", "m3/s/Pa ANR"),
        ] {
            // The default value of each key, so only the unit is under test.
            // (The conductance defaults to null, derived: any value in its range will do.)
            let value = ParamSet::defaults().get(key).unwrap().unwrap_or(4.49e-7);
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
        assert_eq!(crate::pneumatic::table2(&set).unwrap().len(), 4);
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
