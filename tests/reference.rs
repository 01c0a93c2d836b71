//! The plant against the reference values kept in data/reference_plant.json (docs/paper.md, Table 2), and
//! f_min = M·b0/(K_p·V1·V2) of docs/paper.md, computed here from the library's coefficients.

use pumpgrind::pneumatic::plant::Plant;
use pumpgrind::{Cylinder, Params, Variant};
use serde_json::Value;

fn value_of(plant: &Plant, key: &str) -> f64 {
    let c = plant.cylinder;
    match key {
        "a1_m2" => c.a1(),
        "a2_m2" => c.a2(),
        "v1_m3" => c.v1(),
        "v2_m3" => c.v2(),
        "plant_v1_m3" => plant.v1,
        "plant_v2_m3" => plant.v2,
        "air_spring_n_per_m" => plant.air_spring,
        "b0" => plant.b0,
        "a3" => plant.a3,
        "a2" => plant.a2,
        "a1" => plant.a1,
        "k1" => plant.valve.k1,
        "k3" => plant.valve.k3,
        "phi_supply" => plant.valve.phi_supply,
        "phi_exhaust" => plant.valve.phi_exhaust,
        "critical_ratio" => plant.valve.critical_ratio,
        other => panic!("reference key {other} not known to the test"),
    }
}

#[test]
fn notes_reference_points() {
    let doc: Value =
        serde_json::from_str(include_str!("../data/reference_plant.json")).expect("valid JSON");
    let tol = doc["rel_tol"].as_f64().unwrap();
    let params = Params::defaults().unwrap();
    for case in doc["cases"].as_array().unwrap() {
        let variant = match case["variant"].as_str().unwrap() {
            "paper" => Variant::Paper,
            _ => Variant::Corrected,
        };
        let c = Cylinder::from_mm(
            case["bore_mm"].as_f64().unwrap(),
            case["rod_mm"].as_f64().unwrap(),
            case["stroke_mm"].as_f64().unwrap(),
        )
        .unwrap();
        let plant = Plant::build(&params, c, variant).unwrap();
        for (key, want) in case["expect"].as_object().unwrap() {
            let want = want.as_f64().unwrap();
            let got = value_of(&plant, key);
            // The reference is rounded to its printed digits: allow half a unit of the last one.
            let digits_tol = 0.5 * 10f64.powi(want.abs().log10().floor() as i32 - 4);
            assert!(
                (got - want).abs() <= (tol * want.abs()).max(digits_tol),
                "{:?} {key}: got {got:e}, want {want:e}",
                variant
            );
        }
    }
}

#[test]
fn minimum_damping_of_notes() {
    // docs/paper.md: f_min = M·b0/(K_p·V1·V2), the same for every stroke of a bore:
    // paper 0.98 / 2.50 / 6.11 / 10.02 N·s/m for D = 80 / 50 / 32 / 25,
    // corrected 3.77 / 9.73 / 23.69 / 38.93.
    let params = Params::defaults().unwrap();
    let expect = [
        (Variant::Paper, [0.98, 2.50, 6.11, 10.02]),
        (Variant::Corrected, [3.77, 9.73, 23.69, 38.93]),
    ];
    for (variant, fmins) in expect {
        for (&(d, rod), want) in [(80.0, 25.0), (50.0, 20.0), (32.0, 12.0), (25.0, 10.0)]
            .iter()
            .zip(fmins)
        {
            for l in [100.0, 80.0, 50.0, 25.0] {
                let c = Cylinder::from_mm(d, rod, l).unwrap();
                let p = Plant::build(&params, c, variant).unwrap();
                // The volumes the variant uses (the corrected ones include the dead volume,
                // the same length l0 for both chambers, so f_min is unchanged by it).
                let fmin = params.mass() * p.b0 / (p.air_spring * p.v1 * p.v2);
                assert!(
                    (fmin - want).abs() < 0.006,
                    "{variant:?} D={d} L={l}: {fmin}"
                );
            }
        }
    }
}
