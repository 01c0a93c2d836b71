//! The core's margin routine on pneumatic plants: the gain margin of the paper's position
//! loop against the Hurwitz bound, and the crossing counts of the tuned loops. The generic
//! margin tests (textbook loops, python-control references) are in crates/ctrlkit/tests.

use pumpgrind::freq::margins;
use pumpgrind::pneumatic::loops::{Loop, margins as loop_margins};
use pumpgrind::{Cylinder, Params, Plant, Variant};

#[test]
fn gain_margin_of_the_p_loop_is_k_crit_over_k() {
    // L = K·b0/(s·(a3·s² + a2·s + a1)) crosses −180° at ω² = a1/a3 with
    // |L| = K·b0/(a2·ω²), so GM = a1·a2/(a3·b0·K) = K_crit/K (stability.rs).
    let params = Params::defaults().unwrap();
    for (d, rod) in [(80.0, 25.0), (25.0, 10.0)] {
        let c = Cylinder::from_mm(d, rod, 100.0).unwrap();
        let plant = Plant::build(&params, c, Variant::Paper).unwrap();
        let k = 3.0;
        let m = margins(&plant.position.tf.scale(k).unwrap()).unwrap();
        let lm = loop_margins(&plant, Loop::Position);
        let want = 20.0 * (lm.k_crit / k).log10();
        assert!(
            (m.gain_margin_db - want).abs() < 1e-7,
            "{} vs {want}",
            m.gain_margin_db
        );
        let w = lm.w_crit.unwrap();
        assert!((m.phase_crossover.unwrap() / w - 1.0).abs() < 1e-9);
    }
}

/// Every reported crossing is a true one: |L| = 1 at the gain crossover, Im L = 0 with
/// Re L < 0 at the phase crossover, to 1e-9 relative (as in ctrlkit's tests/margins.rs).
fn assert_verified(l: &pumpgrind::Tf, m: &pumpgrind::freq::Margins) {
    use pumpgrind::C64;
    use pumpgrind::freq::CROSSING_VERIFY_REL;
    if let Some(w) = m.gain_crossover {
        let v = l.eval(C64::new(0.0, w));
        assert!(
            (v.norm() - 1.0).abs() <= 2.0 * CROSSING_VERIFY_REL,
            "|L({w})| = {}",
            v.norm()
        );
    }
    if let Some(w) = m.phase_crossover {
        let v = l.eval(C64::new(0.0, w));
        assert!(
            v.re < 0.0 && v.im.abs() <= 2.0 * CROSSING_VERIFY_REL * v.norm(),
            "L({w}) = {v}"
        );
    }
}

/// The tuner's loops for the D=80/L=100 cylinder (PI and PID, both loops) are counted by
/// the floating-point certification, not the big-integer path, and its counts are the
/// exact ones.
#[test]
fn fast_count_is_taken_for_the_tuned_d80_l100_loops() {
    use pumpgrind::control::Form;
    use pumpgrind::freq::{Count, margins_counted};
    use pumpgrind::poly::exact::{crossing_polys, float_crossing_counts};
    use pumpgrind::tune::{Target, tune};
    use pumpgrind::{Cylinder, Params, Plant, Variant};
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let plant = Plant::build(&params, c, Variant::Paper).unwrap();
    for g in [&plant.position.tf, &plant.force.tf] {
        for form in [Form::Pi, Form::Pid] {
            let t = tune(g, form, Target::default()).unwrap();
            let l = t.best.pid.tf().unwrap().series(g).unwrap();
            let (m, count) = margins_counted(&l).unwrap();
            assert_eq!(count, Count::Float, "{form:?} {l:?}");
            assert_eq!(m, margins(&l).unwrap());
            assert_verified(&l, &m);
            let fast = float_crossing_counts(l.num().coeffs(), l.den().coeffs()).unwrap();
            let exact = crossing_polys(l.num().coeffs(), l.den().coeffs()).unwrap();
            assert_eq!(fast, exact.counts(), "{form:?} {l:?}");
        }
    }
}
