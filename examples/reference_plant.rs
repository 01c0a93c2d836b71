//! The plant of the reference cylinder of docs/paper.md (D = 80, d = 25, L = 100 mm), in both
//! variants, using only the public library API.
//!
//! Run with `cargo run --example reference_plant`.

use pumpgrind::{Cylinder, Params, Plant, Variant};

fn main() -> pumpgrind::Result<()> {
    let params = Params::defaults()?;
    let cylinder = Cylinder::from_mm(80.0, 25.0, 100.0)?;
    for variant in [Variant::Paper, Variant::Corrected] {
        let plant = Plant::build(&params, cylinder, variant)?;
        println!("variant {}", variant.name());
        println!(
            "  K_p = {:.4e} N/m, b0 = {:.4e}",
            plant.air_spring, plant.b0
        );
        println!("  Y/U = {}", plant.position.tf);
        println!(
            "  F/U = {}  (cancelled {} roots)",
            plant.force.tf,
            plant.force.cancelled.len()
        );
        println!("  poles of Y/U: {:?}", plant.position.tf.poles()?);
    }
    Ok(())
}
