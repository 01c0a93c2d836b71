//! The step metrics' two paths agree: the modal form's certified bisection (the fast path of
//! `step_metrics`) against the grid that follows the realisation (`step_metrics_on_grid`,
//! itself checked against closed forms and 60-digit partial fractions elsewhere), on 600
//! random stable systems of order 1–8: real poles and complex pairs spread over four decades,
//! damping from 0.002 to 1, zeros in either half-plane, feedthrough, negative gains. Every
//! metric must agree to the grid's accuracy (times to 1e-7 relative to themselves or to the
//! fastest time constant, values to 1e-9 of |Δ|, overshoot/undershoot to 1e-7 percentage
//! points; where they differ most, the modal form is the closer to 50-digit references: see
//! `a_seventh_order_rise_matches_its_50_digit_reference`), and the modal path
//! must have answered (it declines only ill-conditioned forms, which these are not built to
//! be; among the cases whose Σ|r_i| is within 50·|y_f − y(0)| it may decline one in twenty, so a fast
//! path that never runs fails here).

use ctrlkit::sim::ss::StateSpace;
use ctrlkit::sim::stepinfo::{StepInfo, StepWorkspace, step_metrics, step_metrics_on_grid};
use ctrlkit::{C64, Tf};

mod common;
use common::{Rng, from_roots};

/// A random case: (numerator, denominator) in descending powers, and Σ|r_i|/|y_f − y(0)| of its
/// partial fractions (computed here from the poles it was built from).
fn case(rng: &mut Rng) -> (Vec<f64>, Vec<f64>, f64) {
    let order = 1 + (rng.next() * 8.0) as usize;
    let mut poles = Vec::new();
    while poles.len() < order {
        let w = rng.log(0.01, 100.0);
        if order - poles.len() >= 2 && rng.next() < 0.5 {
            let zeta = rng.log(0.002, 1.0).min(0.999);
            let (re, im) = (-zeta * w, w * (1.0 - zeta * zeta).sqrt());
            poles.push(C64::new(re, im));
            poles.push(C64::new(re, -im));
        } else {
            poles.push(C64::new(-w, 0.0));
        }
    }
    // Real poles closer than 30 % in ratio make cancelling residues: spread them.
    poles.sort_by(|a, b| a.re.total_cmp(&b.re));
    for i in 1..poles.len() {
        if poles[i].im == 0.0 && poles[i - 1].im == 0.0 && poles[i].re > 1.3 * poles[i - 1].re {
            poles[i].re = 1.3 * poles[i - 1].re;
        }
    }
    let zeros = (rng.next() * order as f64) as usize;
    let zs: Vec<C64> = (0..zeros)
        .map(|_| {
            let z = rng.log(0.01, 100.0);
            C64::new(if rng.next() < 0.3 { z } else { -z }, 0.0)
        })
        .collect();
    let gain = if rng.next() < 0.3 { -1.0 } else { 1.0 } * rng.log(0.1, 10.0);
    let mut num = from_roots(&zs, gain);
    let den = from_roots(&poles, 1.0);
    // Feedthrough in one case of ten: numerator of the same degree.
    if rng.next() < 0.1 {
        let extra = from_roots(&poles, 0.3 * gain);
        let pad = extra.len() - num.len();
        let mut full = extra;
        for (i, c) in num.iter().enumerate() {
            full[pad + i] += c;
        }
        num = full;
    }
    let n_at = |s: C64| num.iter().fold(C64::new(0.0, 0.0), |acc, &c| acc * s + c);
    let size: f64 = poles
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let others: C64 = poles
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &q)| p - q)
                .product();
            (n_at(p) / (p * others)).norm()
        })
        .sum();
    let yf = (n_at(C64::new(0.0, 0.0)) / poles.iter().map(|p| -p).product::<C64>()).re;
    let y0 = if num.len() == den.len() { num[0] } else { 0.0 };
    (num, den, size / (yf - y0).abs())
}

fn close(a: Option<f64>, b: Option<f64>, scale: f64, tol: f64) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= tol * scale,
        (None, None) => true,
        _ => false,
    }
}

fn agree(m: &StepInfo, g: &StepInfo, fastest: f64) -> Result<(), String> {
    let (Some(yf), true) = (g.steady_state(), g.is_settled()) else {
        return Err(format!("grid did not settle: {g:?}"));
    };
    if !m.is_settled() {
        return Err(format!("modal not settled: {m:?}"));
    }
    let delta = yf.abs().max(f64::MIN_POSITIVE);
    let time = |a: Option<f64>, b: Option<f64>| {
        let s = a.unwrap_or(0.0).abs().max(1.0 / fastest);
        close(a, b, s, 1e-7)
    };
    let checks = [
        ("rise", time(m.rise_time(), g.rise_time())),
        ("settling", time(m.settling_time(), g.settling_time())),
        ("overshoot", close(m.overshoot(), g.overshoot(), 1.0, 1e-7)),
        (
            "undershoot",
            close(m.undershoot(), g.undershoot(), 1.0, 1e-7),
        ),
        ("peak", close(m.peak(), g.peak(), delta, 1e-9)),
        (
            "settling_min",
            close(m.settling_min(), g.settling_min(), delta, 1e-9),
        ),
        (
            "settling_max",
            close(m.settling_max(), g.settling_max(), delta, 1e-9),
        ),
        (
            "steady",
            close(m.steady_state(), g.steady_state(), delta, 1e-12),
        ),
    ];
    match checks.iter().find(|c| !c.1) {
        Some((name, _)) => Err(format!("{name}: modal {m:?}\n grid {g:?}")),
        None => Ok(()),
    }
}

#[test]
fn the_modal_form_and_the_grid_give_the_same_metrics_on_random_systems() {
    let mut rng = Rng(0x5eed_2026_1220);
    let (mut ws, mut wg) = (StepWorkspace::default(), StepWorkspace::default());
    let (mut used, mut compared, mut conditioned) = (0, 0, 0);
    for k in 0..600 {
        let (num, den, cond) = case(&mut rng);
        let g = Tf::from_descending(&num, &den).unwrap();
        let ss = StateSpace::from_tf(&g).unwrap();
        let fastest = ss
            .poles()
            .unwrap()
            .iter()
            .map(|p| p.norm())
            .fold(0.0, f64::max);
        let grid = step_metrics_on_grid(&ss, 0, 0, &g, 0.02, &mut wg).unwrap();
        if !grid.is_settled() {
            // Too lightly damped for the grid's budget: nothing to compare with.
            continue;
        }
        let modal = step_metrics(&ss, 0, 0, &g, 0.02, &mut ws).unwrap();
        compared += 1;
        if cond <= 50.0 {
            conditioned += 1;
            used += usize::from(ws.used_modal_form());
        }
        if let Err(e) = agree(&modal, &grid, fastest) {
            panic!("case {k}: num {num:?} den {den:?}\n{e}");
        }
    }
    assert!(compared >= 500, "only {compared} cases compared");
    assert!(
        conditioned >= 300,
        "only {conditioned} well-conditioned cases"
    );
    assert!(
        used * 20 >= conditioned * 19,
        "modal path used in {used} of {conditioned} well-conditioned cases"
    );
}

/// A textbook loop the modal path must take and get right by hand: the second-order
/// ω_n = 1, ζ = 0.5 step, overshoot e^{−πζ/√(1−ζ²)} = 16.303 %, peak at π/ω_d.
#[test]
fn second_order_overshoot_and_peak_time_from_the_modal_form() {
    let g = Tf::from_descending(&[1.0], &[1.0, 1.0, 1.0]).unwrap();
    let ss = StateSpace::from_tf(&g).unwrap();
    let mut ws = StepWorkspace::default();
    let i = step_metrics(&ss, 0, 0, &g, 0.02, &mut ws).unwrap();
    assert!(ws.used_modal_form());
    let zeta: f64 = 0.5;
    let wd = (1.0 - zeta * zeta).sqrt();
    let os = 100.0 * (-std::f64::consts::PI * zeta / wd).exp();
    assert!((i.overshoot().unwrap() - os).abs() < 1e-10, "{i:?}");
    assert!(
        (i.peak_time().unwrap() - std::f64::consts::PI / wd).abs() < 1e-12,
        "{i:?}"
    );
    assert!((i.peak().unwrap() - (1.0 + os / 100.0)).abs() < 1e-12);
}

/// Repeated poles have no modal form (infinite residues): the grid answers.
#[test]
fn a_repeated_pole_goes_to_the_grid() {
    let g = Tf::from_descending(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let ss = StateSpace::from_tf(&g).unwrap();
    let mut ws = StepWorkspace::default();
    let i = step_metrics(&ss, 0, 0, &g, 0.02, &mut ws).unwrap();
    assert!(i.is_settled());
    assert!(!ws.used_modal_form());
}
