//! Tune a PI position controller for one cylinder to a 2 s settling time and check it, using
//! only the public library API: plant → tuner → exact step metrics and margins.
//!
//! Run with `cargo run --release --example tune_cylinder`.

use pumpgrind::control::Form;
use pumpgrind::tune::{Target, tune};
use pumpgrind::{Cylinder, Params, Plant, Variant};

fn main() -> pumpgrind::Result<()> {
    let params = Params::defaults()?;
    let plant = Plant::build(
        &params,
        Cylinder::from_mm(50.0, 20.0, 80.0)?,
        Variant::Paper,
    )?;
    let target = Target {
        settling_time: 2.0,
        ..Target::default()
    };
    let tuned = tune(&plant.position.tf, Form::Pi, target)?;
    let e = &tuned.best;
    println!("stop: {}", tuned.stop.describe());
    println!("Kp = {:.4}, Ki = {:.4e}", e.pid.kp, e.pid.ki);
    println!(
        "settling {:?} s, overshoot {:?} %, PM {:.1}°, GM {:.2} dB ({} designs evaluated)",
        e.step.settling_time(),
        e.step.overshoot(),
        e.margins.phase_margin,
        e.margins.gain_margin_db,
        tuned.evaluations
    );
    Ok(())
}
