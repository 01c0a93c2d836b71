use super::*;
use crate::pneumatic::params::{Origin, ParamSet, Params};
use crate::pneumatic::valve::{FlowLaw, Orifice, ValveModel, critical_ratio, linearize, phi};

const K: f64 = 1.4;

fn air() -> IsoShape {
    IsoShape {
        b: critical_ratio(K),
        m: 0.5,
    }
}

fn iso_params() -> Params {
    Params::defaults()
        .unwrap()
        .with_valve_model(ValveModel::Iso6358)
}

/// A deterministic sequence in [0, 1) (a linear congruential generator), for random cases.
fn uniform(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

#[test]
fn anr_density_from_r_and_t() {
    // 1e5/(287.1·293.15) = 1e5/84164.37 = 1.188165 kg/m³.
    assert!((anr_density(287.1) - 1.188_165_4).abs() < 1e-6);
}

/// In the choked range both laws give A·P_u·√(2/(R·T0))·Φ* with the equivalent conductance:
/// equal to 1e-9 for b = the critical ratio of k, at every upstream pressure and opening.
#[test]
fn choked_range_equals_sanville_for_the_equivalent_conductance() {
    let p = Params::defaults().unwrap();
    let (sv, iso) = (Orifice::sanville(&p), Orifice::iso6358(&p));
    assert!(p.conductance_derived() && p.critical_ratio_derived());
    let b = critical_ratio(K);
    for (i, t) in uniform(200, 7).into_iter().enumerate() {
        let r = b * t;
        let pu = 0.12e6 + 1e6 * (i as f64 / 200.0);
        let u = 0.1 + 4.9 * t;
        let (a, c) = (sv.mass_flow(u, pu, r * pu), iso.mass_flow(u, pu, r * pu));
        assert!((a / c - 1.0).abs() < 1e-9, "r = {r}: {a} vs {c}");
    }
    // At r = b itself, too.
    let (a, c) = (
        sv.mass_flow(5.0, 0.7e6, b * 0.7e6),
        iso.mass_flow(5.0, 0.7e6, b * 0.7e6),
    );
    assert!((a / c - 1.0).abs() < 1e-9);
    // Any other parameter set: the equivalence does not depend on T0 or R.
    let mut set = ParamSet::defaults();
    set.set("temperature_k", Some(350.0), Origin::Default)
        .unwrap();
    set.set("gas_constant_j_per_kg_k", Some(296.8), Origin::Default)
        .unwrap();
    set.set("isentropic_index", Some(1.3), Origin::Default)
        .unwrap();
    let p = set.resolve().unwrap();
    let (sv, iso) = (Orifice::sanville(&p), Orifice::iso6358(&p));
    let b = critical_ratio(1.3);
    let (a, c) = (
        sv.mass_flow(2.0, 0.5e6, 0.4 * b * 0.5e6),
        iso.mass_flow(2.0, 0.5e6, 0.4 * b * 0.5e6),
    );
    assert!((a / c - 1.0).abs() < 1e-9, "{a} vs {c}");
}

/// Subsonic: Eq. 12 is Saint-Venant's isentropic nozzle, ISO 6358's branch (m = 0.5) is an
/// ellipse through the same end points: they differ, by at most 0.3032 % on (b, 0.999].
#[test]
fn subsonic_range_differs_from_sanville_by_the_measured_amount() {
    let s = air();
    let phi_star = phi(0.0, K);
    // By hand at r = 0.8: Φ(0.8) = √(3.5·(0.8^(1/0.7) − 0.8^(1.7143))) = 0.396447;
    // x = (0.8 − 0.528282)/0.471718 = 0.576017, ψ = √(1 − x²) = 0.817437,
    // Φ*·ψ = 0.484178·0.817437 = 0.395785: ISO is 0.1670 % below.
    assert!((phi(0.8, K) - 0.396_447).abs() < 1e-6);
    assert!((s.psi(0.8) - 0.817_437).abs() < 1e-6);
    let d08 = phi_star * s.psi(0.8) / phi(0.8, K) - 1.0;
    assert!((d08 + 0.001_670).abs() < 1e-6, "{d08}");
    // The largest relative difference over the subsonic branch, on a fine grid: 0.30315 % at
    // its laminar end (as r → 1 the ellipse is Φ*·√(2/(1 − b))·√(1 − r) = 0.99696·√(1 − r),
    // Eq. 12 is √(1 − r): 0.304 %).
    let b = s.b;
    let (mut worst, mut at) = (0.0_f64, 0.0);
    for i in 1..=20_000 {
        let r = b + (LAMINAR_RATIO - b) * i as f64 / 20_000.0;
        let d = (phi_star * s.psi(r) / phi(r, K) - 1.0).abs();
        if d > worst {
            (worst, at) = (d, r);
        }
    }
    assert!((worst - 0.003_031_5).abs() < 1e-6, "{worst} at {at}");
    assert!((at - LAMINAR_RATIO).abs() < 1e-12);
    // Never equal to 1e-9 inside the branch (the claim holds for the ellipse only).
    assert!(worst > 1e-3);
}

#[test]
fn value_and_slope_continuous_at_b_for_random_shapes() {
    let t = uniform(150, 11);
    for i in 0..50 {
        let s = IsoShape {
            b: 0.05 + 0.9 * t[3 * i],
            m: 0.2 + 1.8 * t[3 * i + 1],
        };
        let e = 1e-9;
        // Value: 1 on both sides.
        assert!((s.psi(s.b - e) - s.psi(s.b + e)).abs() < 1e-6, "{s:?}");
        // Slope: 0 on the choked side; on the subsonic side m·(−2ε/(1−b)²)·(1 − x²)^(m−1) → 0.
        assert_eq!(s.dpsi_dr(s.b - e), 0.0);
        let right = s.dpsi_dr(s.b + e);
        let bound = 2.0 * s.m * 2.0 * e / ((1.0 - s.b) * (1.0 - s.b));
        assert!(right <= 0.0 && right.abs() <= bound, "{s:?}: {right}");
        // A random ratio in the subsonic branch: the analytic slope against central
        // differences, the shape inside [0, 1], non-increasing.
        let r = s.b + (s.laminar_start() - s.b) * (0.02 + 0.96 * t[3 * i + 2]);
        let h = 1e-7 * (1.0 - s.b);
        let fd = (s.psi(r + h) - s.psi(r - h)) / (2.0 * h);
        assert!(
            (s.dpsi_dr(r) - fd).abs() <= 1e-5 * fd.abs().max(1.0),
            "{s:?} r={r}"
        );
        assert!((0.0..=1.0).contains(&s.psi(r)) && s.psi(r + h) <= s.psi(r));
    }
}

/// The laminar junction: continuous value, a kink in the slope (the standard's). By hand for
/// b = 0.528282, m = 0.5 at r_l = 0.999: x = 0.997880, 1 − x² = 0.0042353, ψ = 0.065079;
/// the ellipse's slope m·(1 − x²)^(−1/2)·(−2x/(1 − b)) = −32.505, the line's −ψ/(1 − r_l)
/// = −65.079.
#[test]
fn laminar_junction_is_continuous_with_a_kink() {
    let s = air();
    let rl = s.laminar_start();
    assert_eq!(rl, 0.999);
    assert!((s.psi(rl) - 0.065_079).abs() < 1e-6);
    assert!((s.psi(rl) - s.psi(rl + 1e-12)).abs() < 1e-9);
    assert!((s.dpsi_dr(rl) + 32.505).abs() < 1e-3);
    assert!((s.dpsi_dr(rl + 1e-6) + 65.079).abs() < 1e-3);
    // Finite slope and zero flow at r = 1.
    assert_eq!(s.psi(1.0), 0.0);
    assert!((s.dpsi_dr(1.0) + 65.079).abs() < 1e-3);
    // b above 0.999: no subsonic branch, the line runs from b.
    let s = IsoShape { b: 0.9995, m: 0.5 };
    assert_eq!(s.laminar_start(), 0.9995);
    assert!((s.psi(0.99975) - 0.5).abs() < 1e-9);
}

#[test]
fn conversions_round_trip_and_by_hand() {
    // The paper's valve: A = μ·π·d_v·K_u·u_max = 0.8·π·0.006·2.998e-3·5 = 2.26044e-4 m²,
    // C = A·Φ*·√(2·287.1·293.15)/1e5 = 2.26044e-4·0.484178·410.280/1e5 = 4.49029e-7.
    let p = Params::defaults().unwrap();
    assert!((p.sanville_area() / 2.260_44e-4 - 1.0).abs() < 1e-5);
    let c = conductance_from_area(p.sanville_area(), K, 287.1);
    assert!((c / 4.490_29e-7 - 1.0).abs() < 1e-5, "{c}");
    assert_eq!(p.sonic_conductance(), c);
    for (i, t) in uniform(20, 3).into_iter().enumerate() {
        let a = 1e-7 * 10f64.powf(4.0 * t);
        let k = 1.1 + 0.05 * i as f64 % 0.5;
        let back = area_from_conductance(conductance_from_area(a, k, 287.1), k, 287.1);
        assert!((back / a - 1.0).abs() < 1e-14);
        let s = IsoShape {
            b: 0.1 + 0.8 * t,
            m: 0.3 + t,
        };
        let q = 50.0 + 5000.0 * t;
        let back = nominal_flow_from_conductance(conductance_from_nominal_flow(q, s), s);
        assert!((back / q - 1.0).abs() < 1e-14);
    }
    // 700 l/min ANR, b = 0.3, m = 0.5: Q = 700/60000 = 0.0116667 m³/s; r = 0.6/0.7 = 0.857143,
    // x = (0.857143 − 0.3)/0.7 = 0.795918, ψ = √(1 − 0.633486) = 0.605404,
    // C = 0.0116667/(0.7e6·0.605404) = 2.75298e-8 m³/(s·Pa) (2.75 l/(s·bar)).
    let c = conductance_from_nominal_flow(700.0, IsoShape { b: 0.3, m: 0.5 });
    assert!((c / 2.752_98e-8 - 1.0).abs() < 1e-5, "{c}");
}

/// K1, K3 under ISO 6358 at the defaults by hand, and the Jacobian against central differences.
#[test]
fn gains_under_iso_by_hand_and_by_differences() {
    let p = iso_params();
    let l = linearize(&p);
    // coefficient = C·ρ0·√(T_ANR/T0)/u_max = 4.49029e-7·1.188165/5 = 1.067034e-7;
    // K1 = coef·0.7e6·ψ(0.971429) = coef·0.7e6·0.342738 = 0.025600,
    // K3 = coef·0.12e6·ψ(0.833333) = coef·0.12e6·0.762760 = 0.0097668 kg/(s·V)
    // (Sanville: 0.025674 and 0.0097856, 0.3 % and 0.2 % above).
    assert!((l.k1 / 0.025_600_08 - 1.0).abs() < 1e-5, "{}", l.k1);
    assert!((l.k3 / 0.009_766_76 - 1.0).abs() < 1e-5, "{}", l.k3);
    assert!((l.phi_supply - 0.342_738).abs() < 1e-6);
    assert_eq!(l.critical_ratio, critical_ratio(K));
    let o = Orifice::of(&p);
    assert!(matches!(o.law, FlowLaw::Iso6358(_)));
    let central = |f: &dyn Fn(f64) -> f64, x: f64, h: f64| (f(x + h) - f(x - h)) / (2.0 * h);
    for &(u, pu, pd) in &[
        (0.0, 0.7e6, 0.68e6),
        (1.3, 0.7e6, 0.68e6),
        (2.5, 0.7e6, 0.2e6),
        (4.0, 0.12e6, 0.1e6),
        (0.7, 0.5e6, 0.45e6),
        (3.0, 0.5e6, 0.49980e6), // laminar
    ] {
        let j = o.jacobian(u, pu, pd);
        let du = central(&|x| o.mass_flow(x, pu, pd), u, 1e-4);
        let dup = central(&|x| o.mass_flow(u, x, pd), pu, 0.5);
        let dpd = central(&|x| o.mass_flow(u, pu, x), pd, 0.5);
        let scale = (j.du / pu).abs();
        assert!((j.du - du).abs() <= 1e-6 * du.abs(), "du at {pd}");
        assert!(
            (j.dp_up - dup).abs() <= 1e-5 * scale + 1e-18,
            "dpu at {pd}: {} {dup}",
            j.dp_up
        );
        assert!(
            (j.dp_down - dpd).abs() <= 1e-5 * scale + 1e-18,
            "dpd at {pd}: {} {dpd}",
            j.dp_down
        );
    }
    // At zero pressure drop the gain stays finite (the laminar end).
    let j = o.jacobian(1.0, 0.5e6, 0.5e6);
    assert!(j.dp_down.is_finite() && j.dp_down < 0.0);
}

/// The one-sided gains and the regimes follow the law: choked under either law for u < 0.
#[test]
fn one_sided_gains_under_iso() {
    let g = crate::pneumatic::valve::one_sided_gains(&iso_params());
    let s = crate::pneumatic::valve::one_sided_gains(&Params::defaults().unwrap());
    // Choked edges: equal to 1e-9 (the equivalence); subsonic edges: below Sanville's.
    assert!((g.negative.k1 / s.negative.k1 - 1.0).abs() < 1e-9);
    assert!((g.negative.k3 / s.negative.k3 - 1.0).abs() < 1e-9);
    assert!(g.positive.k1 < s.positive.k1 && g.positive.k3 < s.positive.k3);
}
