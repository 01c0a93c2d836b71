//! The sizing table (`study::sizing`) as cells, shared by `size --csv` and the report's data:
//! one row per cylinder, the keys of `size --json` as columns.

use pumpgrind::study::sizing::{CylinderSizing, Sizing};

/// The columns: the keys of a cylinder of `size --json` (docs/json.md).
pub const HEADER: [&str; 16] = [
    "bore_mm",
    "rod_mm",
    "stroke_mm",
    "theoretical_force_n",
    "load_factor",
    "p1_mpa",
    "p2_mpa",
    "settling_time_s",
    "overshoot_pct",
    "gain_margin_db",
    "phase_margin_deg",
    "air_nl_per_cycle",
    "air_nl_per_min",
    "valve",
    "ok",
    "reason",
];

/// A number as the JSON writes it (shortest round trip; ∞ as `inf`), empty for `None`.
fn cell(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(v) if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Some(v) => format!("{}", v + 0.0),
    }
}

/// One cylinder's cells, in [`HEADER`]'s order.
pub fn row(r: &CylinderSizing) -> Vec<String> {
    let reason: Vec<String> = r.reasons.iter().map(ToString::to_string).collect();
    let mut v: Vec<String> = [
        Some(r.dims.bore_mm),
        Some(r.dims.rod_mm),
        Some(r.dims.stroke_mm),
        Some(r.theoretical_force_n),
        Some(r.load_factor),
        r.p1_mpa,
        r.p2_mpa,
        r.settling_time_s,
        r.overshoot_pct,
        r.gain_margin_db,
        r.phase_margin_deg,
        r.air_nl_per_cycle,
        r.air_nl_per_min,
    ]
    .into_iter()
    .map(cell)
    .collect();
    v.push(r.valve.as_ref().map_or(String::new(), |c| c.name.clone()));
    v.push(r.ok.to_string());
    v.push(reason.join("; "));
    v
}

/// Every cylinder's cells.
pub fn rows(s: &Sizing) -> Vec<Vec<String>> {
    s.cylinders.iter().map(row).collect()
}
