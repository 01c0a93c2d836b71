//! `pumpgrind params`: the effective parameter set, as a table or as an editable JSON file
//! in the format of `data/default_params.json`.

use std::fmt::Write as _;

use pumpgrind::pneumatic::params::{BoreRod, Entry, Origin};
use pumpgrind::{ParamKey, ParamSet};
use serde::Serialize;

use super::cli::ParamsArgs;
use super::fmt::num;
use super::{params_file, render};

pub fn run(a: &ParamsArgs) -> anyhow::Result<String> {
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let derived = |e: &Entry| -> Option<f64> {
        match e.value {
            None => ParamKey::from_key(e.key).and_then(|k| params.derived(k)),
            Some(_) => None,
        }
    };
    if a.common.json {
        return render::json(&shown(&set, derived));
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

/// `params --json` (docs/json.md): the format of `data/default_params.json`.
#[derive(Serialize)]
struct Shown<'a> {
    about: &'static str,
    parameters: Parameters<'a>,
    cylinders: Cylinders<'a>,
}

/// The entries as one object keyed by parameter, in print order.
struct Parameters<'a>(Vec<(&'static str, EntryShown<'a>)>);

impl Serialize for Parameters<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

#[derive(Serialize)]
struct EntryShown<'a> {
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    value: Option<f64>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "pumpgrind::num::opt_f64"
    )]
    derived_value: Option<f64>,
    unit: &'static str,
    symbol: &'static str,
    source: &'static str,
    origin: &'a Origin,
}

#[derive(Serialize)]
struct Cylinders<'a> {
    source: &'static str,
    origin: &'a Origin,
    bores: &'a [BoreRod],
    #[serde(serialize_with = "pumpgrind::num::vec_f64")]
    strokes_mm: &'a [f64],
}

fn shown(set: &ParamSet, derived: impl Fn(&Entry) -> Option<f64>) -> Shown<'_> {
    let parameters = set
        .entries()
        .iter()
        .map(|e| {
            (
                e.key,
                EntryShown {
                    value: e.value,
                    derived_value: derived(e),
                    unit: e.unit,
                    symbol: e.symbol,
                    source: e.source,
                    origin: &e.origin,
                },
            )
        })
        .collect();
    Shown {
        about: "pumpgrind effective parameter set; edit any subset and pass it back with --params FILE",
        parameters: Parameters(parameters),
        cylinders: Cylinders {
            source: ParamSet::cylinders_source(),
            origin: &set.cylinders_origin,
            bores: &set.bores,
            strokes_mm: &set.strokes_mm,
        },
    }
}
