//! Reading `--params FILE`: any subset of the parameters, as bare numbers or as the entry
//! objects that `pumpgrind params --json` prints, on top of the built-in defaults.

use std::path::Path;

use anyhow::Context;
use pumpgrind::pneumatic::params::{BoreRod, Origin, SPECS};
use pumpgrind::{ParamSet, Params};
use serde_json::Value;

use super::InputError;

/// Defaults with the overrides of `path` (if any) applied, and the validated SI set.
pub fn load(path: Option<&Path>) -> anyhow::Result<(ParamSet, Params)> {
    let mut set = ParamSet::defaults();
    if let Some(path) = path {
        let ctx = || format!("params file {}", path.display());
        let text = std::fs::read_to_string(path).with_context(ctx)?;
        let doc: Value = serde_json::from_str(&text)
            .map_err(|e| {
                InputError(format!(
                    "invalid JSON ({e}); note that JSON has no NaN or Infinity: write a finite number"
                ))
            })
            .with_context(ctx)?;
        apply(&mut set, &doc, &path.display().to_string()).with_context(ctx)?;
    }
    let params = set.resolve()?;
    Ok((set, params))
}

/// Apply the overrides of one JSON document.
fn apply(set: &mut ParamSet, doc: &Value, origin: &str) -> anyhow::Result<()> {
    let obj = doc
        .as_object()
        .ok_or_else(|| InputError("the top level must be a JSON object".into()))?;
    for (key, value) in obj {
        match key.as_str() {
            "about" => {}
            "parameters" => {
                let params = value
                    .as_object()
                    .ok_or_else(|| InputError("`parameters` must be an object".into()))?;
                for (k, v) in params {
                    apply_scalar(set, k, v, origin)?;
                }
            }
            "cylinders" => apply_cylinders(set, value, origin)?,
            _ => apply_scalar(set, key, value, origin)?,
        }
    }
    Ok(())
}

fn apply_scalar(set: &mut ParamSet, key: &str, v: &Value, origin: &str) -> anyhow::Result<()> {
    // An unknown key is reported by the core, with the nearest valid key.
    let Some(spec) = SPECS.iter().find(|s| s.key == key) else {
        return Err(ParamSet::unknown_key(key).into());
    };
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
                    return Err(InputError(format!(
                        "parameter `{key}`: unknown field `{field}` (an entry has `value` and optionally `unit`, `symbol`, `source`)"
                    ))
                    .into());
                }
            }
            if let Some(unit) = entry.get("unit")
                && unit.as_str() != Some(spec.unit)
            {
                return Err(InputError(format!(
                    "parameter `{key}`: unit {unit} does not match the key's unit \"{}\"",
                    spec.unit
                ))
                .into());
            }
            let inner = entry.get("value").ok_or_else(|| {
                InputError(format!("parameter `{key}`: the entry has no `value`"))
            })?;
            scalar(key, inner)?
        }
        other => scalar(key, other)?,
    };
    set.set(key, value, Origin::Override(origin.into()))?;
    Ok(())
}

fn scalar(key: &str, v: &Value) -> Result<Option<f64>, InputError> {
    match v {
        Value::Null => Ok(None),
        Value::Number(n) => n
            .as_f64()
            .map(Some)
            .ok_or_else(|| InputError(format!("parameter `{key}`: {n} is not a number"))),
        other => Err(InputError(format!(
            "parameter `{key}` = {other}: expected a number, got {}",
            kind(other)
        ))),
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

fn apply_cylinders(set: &mut ParamSet, v: &Value, origin: &str) -> anyhow::Result<()> {
    let obj = v.as_object().ok_or_else(|| {
        InputError("`cylinders` must be an object with `bores` and/or `strokes_mm`".into())
    })?;
    let mut bores = None;
    let mut strokes = None;
    for (key, value) in obj {
        match key.as_str() {
            "source" | "origin" => {}
            "bores" => {
                let list = value.as_array().ok_or_else(|| {
                    InputError(
                        "`cylinders.bores` must be an array of {\"bore_mm\", \"rod_mm\"}".into(),
                    )
                })?;
                let mut out = Vec::new();
                for b in list {
                    let field = |name: &str| -> Result<f64, InputError> {
                        let x = b.get(name).ok_or_else(|| {
                            InputError(format!("`cylinders.bores`: entry {b} has no `{name}`"))
                        })?;
                        scalar(name, x)?.ok_or_else(|| {
                            InputError(format!("parameter `{name}` = null: expected a number"))
                        })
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
                    InputError("`cylinders.strokes_mm` must be an array of numbers".into())
                })?;
                let mut out = Vec::new();
                for s in list {
                    out.push(scalar("stroke_mm", s)?.ok_or_else(|| {
                        InputError("parameter `stroke_mm` = null: expected a number".into())
                    })?);
                }
                strokes = Some(out);
            }
            other => return Err(ParamSet::unknown_key(&format!("cylinders.{other}")).into()),
        }
    }
    set.set_cylinders(bores, strokes, Origin::Override(origin.into()))?;
    Ok(())
}
