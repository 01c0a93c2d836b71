//! `pumpgrind params`: the effective parameter set, as a table or as an editable JSON file
//! in the format of `data/default_params.json`.

use std::fmt::Write as _;

use pumpgrind::ParamSet;
use pumpgrind::pneumatic::params::{Entry, Origin};
use serde_json::{Map, Value, json};

use super::cli::ParamsArgs;
use super::fmt::num;
use super::{json, params_file};

pub fn run(a: &ParamsArgs) -> anyhow::Result<String> {
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let derived = |e: &Entry| -> Option<f64> {
        match (e.key, e.value) {
            ("rodless_pressure_mpa", None) => Some(params.p10 / 1e6),
            ("rod_pressure_mpa", None) => Some(params.p20 / 1e6),
            _ => None,
        }
    };
    if a.common.json {
        return json::to_string(&to_json(&set, derived));
    }
    let mut out = String::new();
    writeln!(
        out,
        "Parameters (Table 1; SI inside, units as in the key names)"
    )?;
    let w = set.entries().iter().map(|e| e.key.len()).max().unwrap_or(0);
    for e in set.entries() {
        let value = match (e.value, derived(e)) {
            (Some(v), _) => num(v),
            (None, Some(d)) => format!("{} (derived)", num(d)),
            (None, None) => "derived".into(),
        };
        let origin = match &e.origin {
            Origin::Default => e.source.to_string(),
            Origin::Override(f) => format!("overridden by {f}"),
        };
        writeln!(
            out,
            "  {:<w$}  {:>18}  {:<16} {:<6} {}",
            e.key, value, e.unit, e.symbol, origin
        )?;
    }
    writeln!(out)?;
    match &set.cylinders_origin {
        Origin::Default => writeln!(out, "Cylinders (Table 2): {}", ParamSet::cylinders_source())?,
        Origin::Override(f) => writeln!(out, "Cylinders (from {f}, replacing Table 2)")?,
    }
    let bores: Vec<String> = set
        .bores
        .iter()
        .map(|b| format!("{}/{}", num(b.bore_mm), num(b.rod_mm)))
        .collect();
    writeln!(out, "  bore/rod, mm: {}", bores.join(", "))?;
    let strokes: Vec<String> = set.strokes_mm.iter().map(|&s| num(s)).collect();
    writeln!(out, "  strokes, mm:  {}", strokes.join(", "))?;
    Ok(out)
}

fn to_json(set: &ParamSet, derived: impl Fn(&Entry) -> Option<f64>) -> Value {
    let mut params = Map::new();
    for e in set.entries() {
        let mut entry = Map::new();
        entry.insert("value".into(), e.value.map_or(Value::Null, json::num));
        if let Some(d) = derived(e) {
            entry.insert("derived_value".into(), json::num(d));
        }
        entry.insert("unit".into(), json!(e.unit));
        entry.insert("symbol".into(), json!(e.symbol));
        entry.insert("source".into(), json!(e.source));
        entry.insert("origin".into(), json!(origin(&e.origin)));
        params.insert(e.key.into(), Value::Object(entry));
    }
    let bores: Vec<Value> = set
        .bores
        .iter()
        .map(|b| json!({"bore_mm": json::num(b.bore_mm), "rod_mm": json::num(b.rod_mm)}))
        .collect();
    let strokes: Vec<Value> = set.strokes_mm.iter().map(|&s| json::num(s)).collect();
    json!({
        "about": "pumpgrind effective parameter set; edit any subset and pass it back with --params FILE",
        "parameters": params,
        "cylinders": {
            "source": ParamSet::cylinders_source(),
            "origin": origin(&set.cylinders_origin),
            "bores": bores,
            "strokes_mm": strokes,
        }
    })
}

fn origin(o: &Origin) -> String {
    match o {
        Origin::Default => "default".into(),
        Origin::Override(f) => format!("override: {f}"),
    }
}
