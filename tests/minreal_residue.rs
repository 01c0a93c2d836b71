//! minreal leaves no rounding residue (issue 9, section 3b): F/U = b0/(V1·V2·s) is an
//! integrator for every parameter set; a root within the cancellation tolerance of the
//! origin is the origin.

use pumpgrind::pneumatic::params::Origin;
use pumpgrind::tf::DcGain;
use pumpgrind::{Cylinder, ParamSet, Plant, Variant};

/// A small deterministic generator (SplitMix64), so the search is reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Randomised parameter sets: every scalar default scaled by 10^U(−0.5, 0.5) (kept when the
/// result is refused), a random cylinder.
fn random_case(rng: &mut Rng) -> Option<(ParamSet, Cylinder, Variant)> {
    let mut set = ParamSet::defaults();
    let keys: Vec<(String, f64)> = set
        .entries()
        .iter()
        .filter_map(|e| e.value.map(|v| (e.key.to_string(), v)))
        .collect();
    for (k, v) in keys {
        let x = v * 10f64.powf(rng.next() - 0.5);
        let _ = set.set(&k, Some(x), Origin::Override("search".into()));
    }
    let bore = 10.0 + 290.0 * rng.next();
    let rod = bore * (0.1 + 0.5 * rng.next());
    let stroke = 10.0 + 490.0 * rng.next();
    let c = Cylinder::from_mm(bore, rod, stroke).ok()?;
    let v = if rng.next() < 0.5 {
        Variant::Paper
    } else {
        Variant::Corrected
    };
    Some((set, c, v))
}

#[test]
fn force_loop_is_an_integrator_for_random_parameter_sets() {
    let mut rng = Rng(9);
    let mut checked = 0;
    for _ in 0..3000 {
        let Some((set, c, v)) = random_case(&mut rng) else {
            continue;
        };
        let Ok(params) = set.resolve() else { continue };
        let Ok(plant) = Plant::build(&params, c, v) else {
            continue;
        };
        checked += 1;
        let f = &plant.force.tf;
        // b0/(V1·V2·s): den is exactly a monomial of degree 1, num a constant.
        assert_eq!(f.den().degree(), Some(1), "{c:?} {v:?}: {f}");
        assert_eq!(f.den().coeff(0), 0.0, "{c:?} {v:?}: residue in {f}");
        assert!(
            matches!(f.dc_gain(), DcGain::Integrating { order: 1, .. }),
            "{f}"
        );
        let want = plant.b0 / (plant.v1 * plant.v2);
        let got = f.num().coeff(0) / f.den().coeff(1);
        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
    }
    assert!(checked > 1000, "{checked}");
}

/// The first parameter set of the search above that left a residue before the fix:
/// F/U = 7.747e-1/(6.486e-5 s − 6.776e-21), a pole at +1e-16 and a "finite" DC gain of
/// −1.1e20, for a plant that is an integrator.
#[test]
fn minreal_residue_pinned_case_is_an_integrator() {
    let mut set = ParamSet::defaults();
    for (k, v) in [
        ("gas_constant_j_per_kg_k", 183.30292130761046),
        ("temperature_k", 254.10441343511582),
        ("supply_pressure_mpa", 1.7697172908084544),
        ("atmospheric_pressure_mpa", 0.1497148503472284),
        ("balance_pressure_drop_mpa", 0.010819029577235078),
        ("load_mass_kg", 9.218678792639395),
        ("spool_diameter_mm", 4.58483533293731),
        ("valve_gain_m_per_v", 0.0021820611938574534),
        ("viscous_damping_n_s_per_m", 7.382202743330354),
        ("friction_n", 0.0),
        ("valve_voltage_limit_v", 2.5162545697072174),
    ] {
        set.set(k, Some(v), Origin::Override("test".into()))
            .unwrap();
    }
    let params = set.resolve().unwrap();
    let c = Cylinder::from_mm(202.49620916194814, 71.03354362836711, 175.8994125045912).unwrap();
    let plant = Plant::build(&params, c, Variant::Paper).unwrap();
    let f = &plant.force.tf;
    assert_eq!(f.den().coeffs().len(), 2, "{f}");
    assert_eq!(f.den().coeff(0), 0.0, "{f}");
    assert!(matches!(f.dc_gain(), DcGain::Integrating { order: 1, .. }));
    // The open force loop is marginal (a pole at the origin), not unstable.
    let s = pumpgrind::stability::analyze(f.den()).unwrap();
    assert_eq!(s.verdict, pumpgrind::stability::Verdict::Marginal);
}
