//! Pole classification ([`Modes::of`]) against the truth of how a system was built: 3,000
//! random systems whose poles are integrators (0–3 of them), decaying, growing and undamped
//! modes with time-scale separations up to 1e12 (within what f64 can resolve, see `Modes`:
//! a lightly damped pair is kept 1e-5·ω_max from the origin when its decay rate is below
//! 1e-11·ω_max), realised from their expanded denominators (so the poles classified are the
//! computed eigenvalues of a realisation, with its rounding), must be classified as built:
//! the number of integrators, whether a mode is undamped, the sign of the largest real part
//! and the slowest decay rate (to 1e-3).

use ctrlkit::sim::Modes;
use ctrlkit::sim::ss::StateSpace;
use ctrlkit::{C64, Tf};

mod common;
use common::{Rng, from_roots};

/// What a system was built with.
struct Truth {
    integrators: usize,
    undamped: bool,
    /// +1 growing, 0 largest real part on the axis, −1 every non-integrator decays.
    sign: i32,
    slowest_decay: Option<f64>,
}

fn case(rng: &mut Rng) -> (Vec<C64>, Truth) {
    let fast = rng.log(1e-3, 1e6);
    // Every pole within [fast·1e-12, fast]: separations up to 1e12.
    let mut poles = vec![C64::new(-fast, 0.0)];
    let mut t = Truth {
        integrators: (rng.next() * 4.0) as usize,
        undamped: false,
        sign: -1,
        slowest_decay: Some(fast),
    };
    poles.extend(std::iter::repeat_n(C64::new(0.0, 0.0), t.integrators));
    let others = (rng.next() * 5.0) as usize;
    for _ in 0..others {
        let w = fast * rng.log(1e-12, 1.0);
        let kind = rng.next();
        if kind < 0.35 {
            poles.push(C64::new(-w, 0.0));
            t.slowest_decay = t.slowest_decay.map(|s| s.min(w));
        } else if kind < 0.45 {
            poles.push(C64::new(w, 0.0));
            t.sign = 1;
        } else if kind < 0.6 {
            // An undamped pair: told from two integrators by its ω² alone, so at least
            // √κ·ω_max (here 1e-5·ω_max) from the origin.
            let w = if w < 1e-5 * fast {
                fast * rng.log(1e-5, 1.0)
            } else {
                w
            };
            poles.push(C64::new(0.0, w));
            poles.push(C64::new(0.0, -w));
            t.undamped = true;
            t.sign = t.sign.max(0);
        } else {
            // Damping ζ in ±[1e-3, 1]: lightly damped pairs of slow modes included.
            let zeta = rng.log(1e-3, 0.999) * if kind < 0.7 { -1.0 } else { 1.0 };
            // Resolvable (module doc of `Modes`): a decay rate above 1e-11·ω_max, or a
            // frequency above 1e-5·ω_max; closer, a pair is two integrators in f64.
            let w = if (zeta * w).abs() < 1e-11 * fast && w < 1e-5 * fast {
                fast * rng.log(1e-5, 1.0)
            } else {
                w
            };
            let (re, im) = (-zeta * w, w * (1.0 - zeta * zeta).sqrt());
            poles.push(C64::new(re, im));
            poles.push(C64::new(re, -im));
            if re > 0.0 {
                t.sign = 1;
            } else {
                t.slowest_decay = t.slowest_decay.map(|s| s.min(-re));
            }
        }
    }
    (poles, t)
}

#[test]
fn random_systems_are_classified_as_built() {
    let mut rng = Rng(0x5EED_0DE5);
    let mut failures = Vec::new();
    let n = 3000;
    for k in 0..n {
        let (poles, truth) = case(&mut rng);
        let den = from_roots(&poles, 1.0);
        let g = Tf::from_descending(&[1.0], &den).unwrap();
        let computed = StateSpace::from_tf(&g).unwrap().poles().unwrap();
        let m = Modes::of(&computed);
        let sign = if m.max_real > 0.0 {
            1
        } else if m.max_real == 0.0 {
            0
        } else {
            -1
        };
        let decay_ok = match (m.slowest_decay, truth.slowest_decay) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-3 * b,
            (a, b) => a.is_none() && b.is_none(),
        };
        if m.integrators != truth.integrators
            || m.undamped != truth.undamped
            || sign != truth.sign
            || !decay_ok
        {
            failures.push(format!(
                "case {k}: built {poles:?}\n  computed {computed:?}\n  got integrators {} undamped {} max_real {:e} slowest {:?}; built {} {} sign {} slowest {:?}",
                m.integrators,
                m.undamped,
                m.max_real,
                m.slowest_decay,
                truth.integrators,
                truth.undamped,
                truth.sign,
                truth.slowest_decay
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {n} misclassified:\n{}",
        failures.len(),
        failures[..failures.len().min(5)].join("\n")
    );
}
