//! The corrected variant is exactly the linearisation of the nonlinear plant at mid-stroke
//! (issue 11, item 1): the right-hand side of `pneumatic::nonlinear` is differentiated by
//! finite differences at the balance point (u → 0⁺, one-sided), the Jacobian (A, B, C) is
//! turned into Y/U and F/U here (Cramer's rule on polynomial matrices, no library
//! conversion), and their coefficients are compared with the corrected variant's to 1e-6
//! relative for all 16 cylinders of Table 2.
//!
//! The states differ — the linearised pressures carry the air spring that the paper puts
//! into Eq. 19 as K_p·y — but the transfer functions must agree.

use pumpgrind::pneumatic::nonlinear::{NonlinearPlant, State};
use pumpgrind::pneumatic::operating::held_force;
use pumpgrind::pneumatic::params::Origin;
use pumpgrind::pneumatic::plant::Plant;
use pumpgrind::pneumatic::table2;
use pumpgrind::pneumatic::valve::one_sided_gains;
use pumpgrind::tf::MINREAL_REL_TOL;
use pumpgrind::{ParamSet, Params, Poly, Tf, Variant};

type Matrix = Vec<Vec<f64>>;

/// ∂f/∂x by central differences and ∂f/∂u one-sided (u = 0 → +h_u or −h_u), at the state
/// `x0` under the load that holds it.
fn jacobian(pl: &NonlinearPlant, x0: State, load: f64, u_side: f64) -> (Matrix, Vec<f64>) {
    let f = |x: [f64; 4], u: f64| {
        pl.rhs(&State::from_array(x), u, load)
            .expect("a physical state")
            .to_array()
    };
    let x0a = x0.to_array();
    // Steps: 1 µm, 1 mm/s, 1 Pa. The RHS is linear in v and in the pressures near the
    // balance point (u = 0), so the differences are exact up to rounding.
    let h = [1e-6, 1e-3, 1.0, 1.0];
    let mut a = vec![vec![0.0; 4]; 4];
    for j in 0..4 {
        let (mut xp, mut xm) = (x0a, x0a);
        xp[j] += h[j];
        xm[j] -= h[j];
        let (fp, fm) = (f(xp, 0.0), f(xm, 0.0));
        for i in 0..4 {
            a[i][j] = (fp[i] - fm[i]) / (2.0 * h[j]);
        }
    }
    // One-sided in u: the flow is linear in u on each side of the null, not across it.
    let hu = 1e-6 * u_side;
    let (fp, f0) = (f(x0a, hu), f(x0a, 0.0));
    let b = (0..4).map(|i| (fp[i] - f0[i]) / hu).collect();
    (a, b)
}

/// The determinant of a square matrix of polynomials by Laplace expansion along the first row
/// (exact zeros stay exact, so structural roots at s = 0 come out exactly).
fn det(m: &[Vec<Poly>]) -> Poly {
    let n = m.len();
    if n == 1 {
        return m[0][0].clone();
    }
    let mut acc = Poly::zero();
    for j in 0..n {
        if m[0][j].is_zero() {
            continue;
        }
        let minor: Vec<Vec<Poly>> = m[1..]
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .filter(|(k, _)| *k != j)
                    .map(|(_, p)| p.clone())
                    .collect()
            })
            .collect();
        let term = &m[0][j] * &det(&minor);
        acc = if j % 2 == 0 {
            &acc + &term
        } else {
            &acc - &term
        };
    }
    acc
}

/// C·(sI − A)⁻¹·B = det([[sI − A, −B], [C, 0]]) / det(sI − A) (Cramer's rule).
fn ss_to_tf(a: &Matrix, b: &[f64], c: &[f64]) -> Tf {
    let n = a.len();
    let entry = |i: usize, j: usize| {
        let d = if i == j { 1.0 } else { 0.0 };
        Poly::from_ascending(vec![-a[i][j], d]).unwrap()
    };
    let si_a: Vec<Vec<Poly>> = (0..n)
        .map(|i| (0..n).map(|j| entry(i, j)).collect())
        .collect();
    let mut big: Vec<Vec<Poly>> = si_a
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let mut r = row.clone();
            r.push(Poly::constant(-b[i]));
            r
        })
        .collect();
    let mut last: Vec<Poly> = c.iter().map(|&x| Poly::constant(x)).collect();
    last.push(Poly::zero());
    big.push(last);
    Tf::new(det(&big), det(&si_a)).unwrap()
}

/// Minimal, monic-denominator form: the comparable coefficients.
fn canonical(g: &Tf) -> Tf {
    g.minreal(MINREAL_REL_TOL).unwrap().tf.normalize_monic_den()
}

/// The largest relative coefficient difference of two transfer functions of the same
/// degrees (a zero reference coefficient must come out zero to 1e-12 of its polynomial).
fn disagreement(got: &Tf, want: &Tf) -> f64 {
    let mut worst: f64 = 0.0;
    for (g, w) in [(got.num(), want.num()), (got.den(), want.den())] {
        assert_eq!(g.degree(), w.degree(), "degrees: {got} vs {want}");
        let scale = w.coeffs().iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (x, y) in g.coeffs().iter().zip(w.coeffs()) {
            let d = if *y == 0.0 {
                x.abs() / (1e-6 * scale)
            } else {
                (x - y).abs() / y.abs()
            };
            worst = worst.max(d);
        }
    }
    worst
}

/// Y/U and F/U of the linearised nonlinear plant. F is the paper's force of Eq. 27,
/// F = (M·s² + f·s + K_p)·Y = A1·δP1 − A2·δP2 + K_p·y: the pneumatic force less the air
/// spring that the pressures carry (equal to the force on a blocked piston). A1, A2 and K_p
/// are read off the Jacobian: M·∂v̇/∂P1 = A1, M·∂v̇/∂P2 = −A2, and K_p = −(A1·∂Ṗ1/∂v −
/// A2·∂Ṗ2/∂v), the force per unit displacement of the closed chambers.
fn linearised(pl: &NonlinearPlant, x0: State, load: f64, u_side: f64) -> (Tf, Tf) {
    let (a, b) = jacobian(pl, x0, load, u_side);
    let m = pl.mass;
    let (a1, a2) = (m * a[1][2], -m * a[1][3]);
    let kp = -(a1 * a[2][1] - a2 * a[3][1]);
    let y = ss_to_tf(&a, &b, &[1.0, 0.0, 0.0, 0.0]);
    let f = ss_to_tf(&a, &b, &[kp, 0.0, a1, -a2]);
    (canonical(&y), canonical(&f))
}

fn setup(p: &Params) -> Vec<(NonlinearPlant, Plant, State, f64)> {
    table2(&ParamSet::defaults())
        .unwrap()
        .into_iter()
        .map(|c| {
            let nl = NonlinearPlant::new(p, c);
            let lin = Plant::build(p, c, Variant::Corrected).unwrap();
            let x0 = NonlinearPlant::balance_state(p);
            (nl, lin, x0, held_force(p, &c))
        })
        .collect()
}

#[test]
fn corrected_variant_is_the_linearisation_of_the_nonlinear_plant() {
    let p = Params::defaults().unwrap();
    let cases = setup(&p);
    assert_eq!(cases.len(), 16);
    let mut worst: f64 = 0.0;
    for (nl, lin, x0, load) in &cases {
        // The balance point under the load it holds is an equilibrium.
        let d = nl.rhs(x0, 0.0, *load).unwrap();
        assert!(d.v.abs() < 1e-9 && d.p1 == 0.0 && d.p2 == 0.0, "{d:?}");
        let (y, f) = linearised(nl, *x0, *load, 1.0);
        let dy = disagreement(&y, &canonical(&lin.position.tf));
        let df = disagreement(&f, &canonical(&lin.force.tf));
        assert!(
            dy < 1e-6,
            "{:?}: Y/U {y} vs {}",
            lin.cylinder,
            lin.position.tf
        );
        assert!(df < 1e-6, "{:?}: F/U {f} vs {}", lin.cylinder, lin.force.tf);
        // Y/U is third order with a pole at the origin, F/U the integrator b0/(V1·V2·s).
        assert_eq!(y.den().degree(), Some(3));
        assert_eq!(f.den().degree(), Some(1));
        worst = worst.max(dy).max(df);
        // The test can fail: the paper variant (no dead volume, minus sign in b0, symmetric
        // air spring) disagrees with the same Jacobian by far more than 1e-6.
        let paper = Plant::build(&p, lin.cylinder, Variant::Paper).unwrap();
        assert!(disagreement(&y, &canonical(&paper.position.tf)) > 1e-2);
    }
    eprintln!("largest relative coefficient difference over 16 cylinders: {worst:.3e}");
}

#[test]
fn linearisation_holds_for_another_parameter_set() {
    // A polytropic index, a longer dead length, friction-free but heavier, other pressures:
    // the corrected variant follows the nonlinear model's parameters, not the defaults.
    let mut set = ParamSet::defaults();
    for (k, v) in [
        ("polytropic_index", 1.2),
        ("dead_length_mm", 12.0),
        ("load_mass_kg", 17.0),
        ("viscous_damping_n_s_per_m", 150.0),
        ("supply_pressure_mpa", 0.9),
        ("balance_pressure_drop_mpa", 0.05),
    ] {
        set.set(k, Some(v), Origin::Default).unwrap();
    }
    let p = set.resolve().unwrap();
    for (nl, lin, x0, load) in setup(&p) {
        let (y, f) = linearised(&nl, x0, load, 1.0);
        assert!(disagreement(&y, &canonical(&lin.position.tf)) < 1e-6, "{y}");
        assert!(disagreement(&f, &canonical(&lin.force.tf)) < 1e-6, "{f}");
    }
}

#[test]
fn the_two_directions_differ_by_the_one_sided_gains() {
    // Linearised for u → 0⁻ the position gain is (K1⁻·A1·V2 + K3⁻·A2·V1)/(K1⁺·A1·V2 +
    // K3⁺·A2·V1) times that for u → 0⁺; with equal dead lengths V1/A1 = V2/A2, so the ratio
    // is (K1⁻ + K3⁻)/(K1⁺ + K3⁺) = 4.1527 (valve::one_sided_gains, checked by hand there).
    let p = Params::defaults().unwrap();
    let (_, _, sum) = one_sided_gains(&p).ratios();
    assert!((sum - 4.152_70).abs() < 1e-5);
    for (nl, _, x0, load) in setup(&p) {
        let (yp, _) = linearised(&nl, x0, load, 1.0);
        let (yn, _) = linearised(&nl, x0, load, -1.0);
        let r = yn.num().coeff(0) / yp.num().coeff(0);
        assert!((r / sum - 1.0).abs() < 1e-6, "{r} vs {sum}");
        // Same poles: only the input gain changes with the direction.
        assert!(disagreement_poly(yn.den(), yp.den()) < 1e-9);
    }
}

/// Polynomials compared like the numerators of transfer functions.
fn disagreement_poly(a: &Poly, b: &Poly) -> f64 {
    let tf = |p: &Poly| Tf::new(p.clone(), Poly::constant(1.0)).unwrap();
    disagreement(&tf(a), &tf(b))
}
