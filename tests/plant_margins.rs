//! The gain margin of the paper's position loop against the Hurwitz bound (the core's
//! margin routine on a pneumatic plant).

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
        let m = margins(&plant.position.tf.scale(k)).unwrap();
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
