//! "Choosing the cylinder" (issue 12, item 4): the sizing study (`study::sizing`) at the
//! Eq. 1 example force over the report's cylinders: the table, the recommendation and its
//! air use, and why each other cylinder fails.

use pumpgrind::grinding::{Conditions, setpoint};
use pumpgrind::pneumatic::catalogue;
use pumpgrind::study::sizing::{
    CylinderSizing, DEFAULT_CYCLES_PER_MIN, DYNAMIC_LOAD_FACTOR, Sizing, Spec, size,
};
use pumpgrind::{ParamSet, Params, Variant};

use pumpgrind::study::valve::{Law, valve_study};

use super::Report;
use super::common::opt4;
use super::sections::Ctx;
use crate::app::{size_table, valve_figure};

/// The Eq. 1 example: f_r = 0.02 mm, f_av = 1.5 m/min, v_w = 30 m/min, ratio 2 (373.46 N).
const EXAMPLE: Conditions = Conditions {
    depth_mm: 0.02,
    feed_m_min: 1.5,
    speed_m_min: 30.0,
};
const RATIO: f64 = 2.0;

/// The section. A parameter set the sizing refuses (a force no cylinder can give, explicit
/// balance pressures) is said in a paragraph instead of a table.
pub(super) fn section(
    r: &mut Report,
    cx: &Ctx,
    (set, params): (&ParamSet, &Params),
    v: Variant,
) -> anyhow::Result<()> {
    r.h(1, "Choosing the cylinder: sizing at the Eq. 1 force");
    let force_n = setpoint(&EXAMPLE, Some(RATIO))?.normal_n.0;
    let spec = Spec {
        force_n,
        load_factor: DYNAMIC_LOAD_FACTOR,
        cycles_per_min: DEFAULT_CYCLES_PER_MIN,
        variant: v,
        target: cx.target(),
        speed_m_s: None,
    };
    let cylinders: Vec<_> = cx.plants.iter().map(|p| p.cylinder).collect();
    let valves = catalogue::default().map_err(anyhow::Error::from)?;
    let s = match size(set, params, &cylinders, &spec, &valves) {
        Ok(s) => s,
        Err(e) if e.is_bad_input() => {
            r.p(format!("Not sized with this parameter set: {e}."));
            return Ok(());
        }
        Err(e) => return Err(e.into()),
    };
    r.p(format!(
        "`pumpgrind size --depth-mm 0.02 --feed-m-min 1.5 --speed-m-min 30 --ratio 2`: the Eq. 1 force F_n = {RATIO}·F_t = {force_n:.2} N over every cylinder (docs/model.md, \"Sizing\"). Theoretical force F_th = (Ps − Pa)·A1 at Ps = {} MPa; load factor η = F/F_th against {} (a dynamic load: pneumatic vendors' sizing guides keep half the theoretical force in reserve for a moving load, 70 % for a static one); P1, P2 the chamber pressures that hold F with the paper's equal drops; the force loop through the contact PI-tuned there to settle in {} s (variant `{}`); air per double stroke, each chamber (swept and dead volume) filled from Pa to its operating pressure, in normal litres (ANR: 20 °C, 100 kPa), and per minute at {} double strokes per minute.",
        s.supply_pressure_mpa,
        s.load_factor_limit,
        s.settling_target_s,
        s.variant,
        s.cycles_per_min
    ));
    table(r, &s);
    r.p(recommendation(&s));
    let why: Vec<String> = s
        .cylinders
        .iter()
        .filter(|c| !is_recommended(&s, c))
        .map(|c| {
            format!(
                "D = {}, L = {}: {}",
                c.dims.bore_mm,
                c.dims.stroke_mm,
                reason(c)
            )
        })
        .collect();
    if !why.is_empty() {
        r.p("Why not the others:");
        r.list(why);
    }
    valve_curves(r, params)
}

/// The configured valve under both flow laws (`pumpgrind valve`): its flow curve, the
/// regimes and the gains at the report's operating point.
fn valve_curves(r: &mut Report, params: &Params) -> anyhow::Result<()> {
    let s = valve_study(params, CURVE_POINTS)?;
    r.h(2, "The valve under Sanville's law and ISO 6358");
    r.p(format!(
        "`pumpgrind valve`: the parameter set's valve (configured law: {}) at full opening from Ps = {} MPa, under the paper's Sanville law (Eq. 12–16, area μ·π·d_v·K_u·u_max = {:.4e} m²) and under ISO 6358 with C = {:.4e} m³/(s·Pa) ANR{}, b = {:.6}, m = {} (nominal flow {:.0} l/min ANR, 6 → 5 bar gauge; docs/model.md, \"ISO 6358 valve\"). Choked below b the two laws agree exactly; above it they differ by at most {:.4} % (at r = {}): the ellipse of ISO 6358 is not the isentropic Φ of Eq. 12.",
        s.configured.name(),
        s.upstream_mpa,
        s.sanville_area_m2,
        s.sonic_conductance_m3_per_s_pa,
        if s.conductance_derived { " (the Sanville valve's equivalent)" } else { "" },
        s.iso6358.critical_ratio,
        s.subsonic_index,
        s.nominal_flow_l_min,
        s.largest_relative_difference * 100.0,
        s.largest_difference_at_ratio
    ));
    r.figure(
        "valve_flow",
        "Valve mass flow q_m against the pressure ratio P_d/P_u, both laws",
        valve_figure::figure(&s),
    );
    let row = |l: &Law| {
        let g = &l.gains;
        vec![
            l.model.name().to_string(),
            format!("{:.6}", l.critical_ratio),
            l.laminar_start.map_or("—".into(), |x| format!("{x}")),
            format!("{:.4e}", l.choked_flow_kg_s),
            format!("{:.4e} ({})", g.k1, g.regime_supply.name()),
            format!("{:.4e}", g.k2),
            format!("{:.4e} ({})", g.k3, g.regime_exhaust.name()),
            format!("{:.4e}", g.k4),
        ]
    };
    r.table(
        &[
            "law",
            "b",
            "laminar above",
            "choked q_m (kg/s)",
            "K1 (kg/(s·V))",
            "K2 (kg/(s·Pa))",
            "K3 (kg/(s·V))",
            "K4 (kg/(s·Pa))",
        ],
        vec![row(&s.sanville), row(&s.iso6358)],
    );
    Ok(())
}

/// Points of the report's flow curve (r from 0 to 1).
const CURVE_POINTS: usize = 201;

fn reason(c: &CylinderSizing) -> String {
    let r: Vec<String> = c.reasons.iter().map(ToString::to_string).collect();
    r.join("; ")
}

fn is_recommended(s: &Sizing, c: &CylinderSizing) -> bool {
    s.recommended.as_ref().is_some_and(|b| b.dims == c.dims)
}

/// The table (4 decimals) and its full-precision CSV, `data/sizing.csv`.
fn table(r: &mut Report, s: &Sizing) {
    let rows = s
        .cylinders
        .iter()
        .map(|c| {
            vec![
                format!("{}", c.dims.bore_mm),
                format!("{}", c.dims.rod_mm),
                format!("{}", c.dims.stroke_mm),
                format!("{:.2}", c.theoretical_force_n),
                format!("{:.3}", c.load_factor),
                opt4(c.p1_mpa),
                opt4(c.p2_mpa),
                opt4(c.settling_time_s),
                opt4(c.overshoot_pct),
                opt4(c.gain_margin_db),
                opt4(c.phase_margin_deg),
                opt4(c.air_nl_per_cycle),
                opt4(c.air_nl_per_min),
                c.valve.as_ref().map_or("—".into(), |v| v.name.clone()),
                if c.ok { "ok" } else { "fails" }.into(),
            ]
        })
        .collect();
    let head = [
        "D (mm)",
        "d (mm)",
        "L (mm)",
        "F_th (N)",
        "η",
        "P1 (MPa)",
        "P2 (MPa)",
        "t_s (s)",
        "OS (%)",
        "GM (dB)",
        "PM (°)",
        "air (NL/cycle)",
        "air (NL/min)",
        "valve",
        "verdict",
    ];
    r.table(&head, rows);
    r.data("sizing.csv", &size_table::HEADER, &size_table::rows(s));
}

fn recommendation(s: &Sizing) -> String {
    match &s.recommended {
        Some(c) => format!(
            "Recommended: D = {} mm, d = {} mm, L = {} mm, the passing cylinder with the least air: load factor {:.3}, settling time {} s, {} NL per double stroke, {} NL/min at {} double strokes per minute; valve {}.",
            c.dims.bore_mm,
            c.dims.rod_mm,
            c.dims.stroke_mm,
            c.load_factor,
            opt4(c.settling_time_s),
            opt4(c.air_nl_per_cycle),
            opt4(c.air_nl_per_min),
            s.cycles_per_min,
            c.valve.as_ref().map_or("— (none of the catalogue gives the speed)".into(), |v| format!(
                "{} of the generic catalogue ({} l/min ANR): {:.1} mm/s fully open at P1, P2, for the {:.1} mm/s of the stroke in the settling target",
                v.name, v.nominal_flow_l_min, v.speed_mm_s, v.required_speed_mm_s
            ))
        ),
        None => "No cylinder of the set meets the load factor and the settling target.".into(),
    }
}
