//! Table 3 of the paper (position PID gains per cylinder), paper vs tuned, through the study
//! layer: the plants of Table 2 → `study::tuning::table3` → one line per cylinder, and the
//! whole typed result as JSON.
//!
//! Run with `cargo run --release --example table3` (add `-- --json` for the JSON).

use pumpgrind::study::{self, tuning};
use pumpgrind::tune::Target;
use pumpgrind::{ParamSet, Params, Variant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let set = ParamSet::defaults();
    let plants = study::plants(&set, &Params::defaults()?, Variant::Paper)?;
    let t3 = tuning::table3(&plants, Target::default())?;
    if std::env::args().any(|a| a == "--json") {
        println!("{}", serde_json::to_string_pretty(&t3.rows)?);
        return Ok(());
    }
    let opt = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.4}"));
    println!(
        "{:>4} {:>4} {:>5} | {:>8} {:>10} | {:>9} {:>11} {:>9} {:>8}  tuner",
        "D", "d", "L", "paper Kp", "t_s (s)", "tuned Kp", "Ki", "t_s (s)", "OS (%)"
    );
    for row in &t3.rows {
        let t = &row.tuned;
        // A cylinder whose Table 3 row is lost has no paper value, not a default gain.
        let (kp, ts) = match row.paper {
            Some(p) => (format!("{}", p.kp), opt(p.settling_time)),
            None => ("(lost)".into(), "—".into()),
        };
        println!(
            "{:>4} {:>4} {:>5} | {kp:>8} {ts:>10} | {:>9.4} {:>11.4e} {:>9} {:>8}  {}",
            t.dims.bore_mm,
            t.dims.rod_mm,
            t.dims.stroke_mm,
            t.pid.kp,
            t.pid.ki,
            opt(t.step_info.settling_time),
            opt(t.step_info.overshoot),
            t.stop_reason
        );
    }
    Ok(())
}
