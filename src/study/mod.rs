//! The study layer: what the paper and a user study, each one function returning a typed
//! result (plain structs deriving `serde::Serialize`, numbers by [`crate::num`]).
//!
//! It sits between the pneumatic domain and the CLI: it builds plants, closes loops, runs the
//! tuner and the simulations, and compares with [`crate::paper`], but does no I/O and knows
//! nothing of flags, text or plots. Which transfer function each loop simulates and which it
//! is judged stable with is decided once, in [`crate::pneumatic::loops`].
//!
//! | study | reproduces | function |
//! |---|---|---|
//! | [`plants`](mod@plants) | Table 2, Eq. 20–27 | [`plants::plants`] |
//! | [`stability`] | Eq. 28–42 | [`stability::stability`] |
//! | [`hurwitz`](mod@hurwitz) | Eq. 28–42 of any polynomial, open loop or cylinder (`hurwitz`) | [`hurwitz::hurwitz`] |
//! | [`steps`] | Fig. 7–10 | [`steps::step_case`], [`steps::closed_responses`] |
//! | [`tuning`] | Table 3, Fig. 13–14 | [`tuning::paper_rows`], [`tuning::tuned_rows`], [`tuning::table3`] |
//! | [`force`] | Fig. 16–18, Table 4 | [`force::force_loops`], [`force::table4`] |
//! | [`fig19`] | Fig. 19 | [`fig19::fig19`] |
//! | [`frequency`] | margins of the loops | [`frequency::loop_response`] |
//! | [`compare`] | the paper's numbers vs ours | [`compare::paper_vs_ours`] |
//! | [`simulate`](mod@simulate) | the linear design vs the nonlinear plant (issue 11 item 6) | [`simulate::simulate_loop`] |
//! | [`valve`](mod@valve) | the valve under Sanville and ISO 6358 (issue 12 item 3) | [`valve::valve_study`] |
//! | [`sizing`] | choosing the cylinder for a force (issue 12 item 1) | [`sizing::size`] |

pub mod compare;
pub mod fig19;
pub mod force;
pub mod frequency;
pub mod hurwitz;
pub mod metrics;
pub mod plants;
pub mod simulate;
pub mod sizing;
pub mod stability;
pub mod steps;
pub mod tuning;
pub mod valve;

pub use plants::{CylinderPlant, Dimensions, plants, plants_at};

/// Metres to millimetres as the paper writes them: 0.025 m is 25 mm, not 25.000000000000004
/// (rounded to 12 significant digits, far below any tolerance of a cylinder dimension).
pub fn mm(x: f64) -> f64 {
    let v = x * 1e3;
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// `g` with numerator and denominator scaled by the same power of two (exact: the transfer
/// function is unchanged) when its unity-feedback characteristic polynomial den + num would
/// leave f64 although every coefficient is finite (1e308/(1e308·s + 1e308) closes to
/// 1e308·s + 2e308): the loop is then closed from the scaled form, whose sum is finite.
pub(crate) fn closable(g: &crate::Tf) -> crate::error::Result<crate::Tf> {
    // Well posed: 1 + G(∞) ≠ 0, or den + num loses the leading term of den (G = s/(1 − s):
    // den + num = 1, "stable, no roots", while the closed loop is T = s).
    if (g.num() + g.den()).degree() < g.den().degree() {
        return Err(ctrlkit::Error::Input(ctrlkit::error::InputError::IllPosedFeedback).into());
    }
    let (n, d) = (g.num().coeffs(), g.den().coeffs());
    let overflows = (0..n.len().max(d.len()))
        .any(|k| !(n.get(k).unwrap_or(&0.0) + d.get(k).unwrap_or(&0.0)).is_finite());
    if !overflows {
        return Ok(g.clone());
    }
    Ok(crate::Tf::new(g.num().scale(0.25), g.den().scale(0.25))?)
}

#[cfg(test)]
mod tests {
    use super::tuning::{paper_controllers, table3};
    use super::*;
    use crate::pneumatic::loops::{Contact, Loop};
    use crate::tune::Target;
    use crate::{Cylinder, Params, Variant};

    fn plant(d: f64, rod: f64, l: f64) -> CylinderPlant {
        let c = Cylinder::from_mm(d, rod, l).unwrap();
        CylinderPlant::build(&Params::defaults().unwrap(), c, Variant::Paper).unwrap()
    }

    #[test]
    fn paper_controllers_follow_table3_fig13_and_fig16_17() {
        // D = 80, L = 100: Table 3's Kp = 10 and Fig. 13's Kp = 5 read at ≈4 s.
        let c = paper_controllers(80.0, 100.0, Loop::Position);
        let got: Vec<_> = c
            .iter()
            .map(|(p, r)| (p.kp, r.source, r.settling_time))
            .collect();
        assert_eq!(got, [(10.0, "Table 3", None), (5.0, "Fig. 13", Some(4.0))]);
        // L = 80 keeps its Table 3 row but has no Fig. 13 curve; L = 50 is lost.
        assert_eq!(paper_controllers(80.0, 80.0, Loop::Position).len(), 1);
        assert!(paper_controllers(80.0, 50.0, Loop::Position).is_empty());
        // Fig. 16–17: Kp = 2e-4, Kd = 1e-5 only for D = 80 at L = 50 and 25.
        let f = |d, l| paper_controllers(d, l, Loop::Force(Contact::None))[0].0;
        assert_eq!((f(80.0, 50.0).kp, f(80.0, 50.0).kd), (2e-4, 1e-5));
        assert_eq!((f(50.0, 50.0).kp, f(50.0, 50.0).kd), (1e-4, 1e-6));
    }

    #[test]
    fn a_bore_without_a_paper_gain_has_no_paper_value() {
        // D = 40 mm is in neither Table 3 nor Fig. 13: no paper row, no default gain.
        assert_eq!(crate::paper::fig13(40.0), None);
        let p = vec![plant(40.0, 16.0, 100.0)];
        let t = table3(&p, Target::default()).unwrap();
        assert!(t.paper.is_empty());
        assert_eq!(t.rows.len(), 1);
        assert_eq!(t.rows[0].paper, None);
        let json = serde_json::to_value(&t.rows[0]).unwrap();
        assert!(json["paper"].is_null());
    }

    #[test]
    fn simulation_uses_the_reduced_force_loop_stability_the_composed_one() {
        let p = plant(80.0, 25.0, 100.0);
        // F/U after minreal is b0/(V1·V2·s), first order; as composed (Eq. 27) it is third
        // order over second; the position loop is the same transfer function for both.
        let eq27 = Loop::Force(Contact::None);
        let sim = eq27.simulated(&p.plant);
        let raw = eq27.open_loop(&p.plant);
        assert_eq!((sim.num().degree(), sim.den().degree()), (Some(0), Some(1)));
        assert_eq!((raw.num().degree(), raw.den().degree()), (Some(2), Some(3)));
        assert_eq!(
            Loop::Position.simulated(&p.plant),
            Loop::Position.open_loop(&p.plant)
        );
        let k = p.plant.b0 / (p.plant.v1 * p.plant.v2);
        assert!((sim.num().descending()[0] / sim.den().descending()[0] / k - 1.0).abs() < 1e-9);
        // Through the contact both uses see K_s·F_c/U: nothing physical cancels.
        let sd = Loop::Force(Contact::SpringDamper);
        assert_eq!(sd.simulated(&p.plant), sd.open_loop(&p.plant));
        assert_eq!(sd.simulated(&p.plant), &p.plant.contact.sensed);
    }

    /// The fit of docs/model.md, "Contact": with the default Ke = 1e5 N/m, Ce = 150 N·s/m and
    /// K_s = 1e-3 V/N the unit-gain force loop of D = 80/L = 100 settles in ≈0.3 s (Fig. 9)
    /// on a real pole, with a lightly damped ≈240 rad/s contact mode. Hand check: the
    /// characteristic polynomial 2.8498e-7·s³ + 9.6894e-6·s² + 1.6930e-2·s + 2.1341e-1 has
    /// the roots −12.663 and −10.668 ± 242.95j (ζ = 0.0439), and 4/12.663 = 0.316 s.
    #[test]
    fn fitted_contact_force_step_resembles_fig9() {
        let p = plant(80.0, 25.0, 100.0);
        let l = Loop::Force(Contact::SpringDamper);
        let roots = crate::pneumatic::loops::characteristic(&p.plant, l, 1.0)
            .roots()
            .unwrap();
        let real: Vec<_> = roots.iter().filter(|z| z.im == 0.0).collect();
        let pair = roots.iter().find(|z| z.im > 0.0).unwrap();
        assert_eq!(real.len(), 1);
        assert!((real[0].re / -12.663 - 1.0).abs() < 1e-3, "{roots:?}");
        assert!((pair.re / -10.668 - 1.0).abs() < 1e-3, "{roots:?}");
        assert!((pair.im / 242.95 - 1.0).abs() < 1e-3, "{roots:?}");
        let zeta = -pair.re / pair.norm();
        assert!((zeta / 0.04387 - 1.0).abs() < 1e-3, "ζ {zeta}");
        let r = steps::closed_step(&p, l, None, &crate::sim::StepOptions::default()).unwrap();
        let ts = r.info.settling_time().unwrap();
        assert!((ts / 0.3154 - 1.0).abs() < 1e-3, "settling {ts}");
        // Without the contact the same loop is Eq. 27's integrator at b0/(V1·V2) ≈ 3.7e4
        // rad/s: settling in ≈0.1 ms, the number the contact model replaces.
        let eq27 = steps::closed_step(
            &p,
            Loop::Force(Contact::None),
            None,
            &crate::sim::StepOptions::default(),
        )
        .unwrap();
        assert!(eq27.info.settling_time().unwrap() < 2e-4);
    }

    #[test]
    fn stability_row_matches_the_closed_forms() {
        let p = plant(50.0, 20.0, 80.0);
        let s = &stability::stability(std::slice::from_ref(&p), Loop::Position).unwrap()[0];
        let pl = &p.plant;
        // K_crit = a1·a2/(a3·b0) and ω_crit = √(a1/a3), written out again here.
        assert!((s.k_crit / (pl.a1 * pl.a2 / (pl.a3 * pl.b0)) - 1.0).abs() < 1e-12);
        assert!((s.w_crit.unwrap() / (pl.a1 / pl.a3).sqrt() - 1.0).abs() < 1e-12);
        assert_eq!(
            s.verdict,
            if s.k_crit > 1.0 { "stable" } else { "unstable" }
        );
    }

    #[test]
    fn mm_rounds_away_binary_noise() {
        assert_eq!(mm(0.025), 25.0);
        assert_eq!(mm(0.0125), 12.5);
        assert_eq!(mm(f64::INFINITY), f64::INFINITY);
    }
}
