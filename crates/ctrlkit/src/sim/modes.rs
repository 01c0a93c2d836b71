//! Pole classification: integrators, modes on the imaginary axis, decaying and growing
//! modes, and the horizon and grid a step response calls for.
//!
//! Poles come out of floating-point eigenvalue (or root) computations, so "at the origin"
//! and "on the axis" are decided from how far rounding can move a pole, not with a fixed
//! fraction of the fastest pole. With ω_max the largest |pole| (the scale of the matrix), n
//! the number of poles and κ = 64·n·ε (ε the f64 epsilon), the computed poles are the exact
//! poles of a system within κ of the true one, relative to ω_max. A simple pole moves by
//! about κ·ω_max; an m-fold pole splits into m poles up to κ^{1/m}·ω_max apart (the m-th
//! root of the perturbation). So a set of m poles is taken as one m-fold pole at c when the
//! polynomial Π(s − p_i) of the set, in s − c and in units of ω_max, has every coefficient
//! but the leading one within κ: the set is then the m-fold root c perturbed by rounding.
//! Its first coefficient is the (scaled) distance of the set's mean from c, the last its
//! product: a double integrator split by rounding into ±1.5e-8·ω_max is two integrators
//! (not an unstable pole), two slow poles −1e-3 and −2e-3 next to −2e6 are two decaying
//! modes (their mean is 1e4 times too far from 0), and an undamped pair ±jω with an
//! integrator is not a triple integrator (ω² is too large), however close to it.
//!
//! A slow pole is told apart from an integrator down to |p| ≈ κ·ω_max (1.4e-14·n·ω_max):
//! time-scale separations up to about 7e13/n are resolved (1e12 up to 70 poles). A lightly
//! damped slow pair is told apart from two integrators when either its decay rate exceeds
//! κ·ω_max or its frequency √κ·ω_max (3.8e-7·√n·ω_max); closer to the origin it is, in
//! floating point, the same thing.

use crate::C64;

/// κ/(n·ε) of the module doc: a simple pole is trusted to 64·n·ε·ω_max.
const KAPPA_PER_POLE: f64 = 64.0;

/// Pole-based facts about a system: how fast, how slow, stable or not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    /// Largest |pole|, rad/s.
    pub omega_max: f64,
    /// Slowest decay rate among the stable poles, 1/s (`None` if there are none).
    pub slowest_decay: Option<f64>,
    /// Largest real part among the poles that are not integrators (a pole on the axis
    /// counts as 0; −∞ when there are none).
    pub max_real: f64,
    /// A non-zero pole on the imaginary axis.
    pub undamped: bool,
    /// Slowest non-zero frequency on the imaginary axis, rad/s.
    pub undamped_frequency: Option<f64>,
    /// Poles at the origin (integrators), with multiplicity.
    pub integrators: usize,
    /// A multiple pole on the imaginary axis (not at the origin): its modes grow like
    /// t^{m−1}·sin(ωt), so the response is unbounded although no pole is in the right
    /// half-plane.
    pub repeated_on_axis: bool,
}

/// The tolerance κ of the module doc for `n` poles at scale `omega_max`.
#[derive(Debug, Clone, Copy)]
struct Tolerance {
    /// κ·ε.
    relative: f64,
    /// ω_max.
    scale: f64,
}

impl Tolerance {
    fn new(n: usize, omega_max: f64) -> Tolerance {
        Tolerance {
            relative: KAPPA_PER_POLE * n.max(1) as f64 * f64::EPSILON,
            scale: omega_max,
        }
    }

    /// κ^{1/m}·ω_max: how far rounding may move the members of an m-fold pole.
    fn spread(&self, m: usize) -> f64 {
        self.relative.powf(1.0 / m as f64) * self.scale
    }
}

/// The largest m such that the first m poles of `members` (indices into `poles`) are one
/// m-fold pole perturbed by rounding (module doc) at the centre `centre` gives for them;
/// `members` is cut to those m (emptied when not even the first qualifies).
fn cluster(
    poles: &[C64],
    members: &mut Vec<usize>,
    tol: Tolerance,
    centre: impl Fn(&[usize]) -> C64,
) {
    for m in (1..=members.len()).rev() {
        if one_multiple_pole(poles, &members[..m], centre(&members[..m]), tol) {
            members.truncate(m);
            return;
        }
    }
    members.clear();
}

/// Whether the poles `set` are one multiple pole at `c`: the coefficients of Π(z − u_i),
/// u_i = (p_i − c)/ω_max, all within κ (the leading 1 aside).
fn one_multiple_pole(poles: &[C64], set: &[usize], c: C64, tol: Tolerance) -> bool {
    let mut coeffs = vec![C64::new(1.0, 0.0)];
    for &i in set {
        // (Poles all exactly 0 have scale 0: u = 0.)
        let u = (poles[i] - c) / tol.scale.max(f64::MIN_POSITIVE);
        if u.norm() > 2.0 {
            return false;
        }
        coeffs.push(C64::new(0.0, 0.0));
        for k in (1..coeffs.len()).rev() {
            let prev = coeffs[k - 1];
            coeffs[k] -= prev * u;
        }
    }
    coeffs[1..].iter().all(|a| a.norm() <= tol.relative)
}

impl Modes {
    /// Classify poles with the tolerances of the module doc: the poles nearest the origin
    /// that form one m-fold pole there are integrators; a pole that is, alone or as part of
    /// a multiple pole, within tolerance of the imaginary axis is undamped; the others
    /// decay or grow by their real parts.
    pub fn of(poles: &[C64]) -> Modes {
        let omega_max = poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let tol = Tolerance::new(poles.len(), omega_max);
        let at_origin = integrators(poles, tol);
        let mut m = Modes {
            omega_max,
            slowest_decay: None,
            max_real: f64::NEG_INFINITY,
            undamped: false,
            undamped_frequency: None,
            integrators: at_origin.iter().filter(|&&b| b).count(),
            repeated_on_axis: false,
        };
        let rest: Vec<usize> = (0..poles.len()).filter(|&i| !at_origin[i]).collect();
        for &i in &rest {
            let z = poles[i];
            let multiplicity = on_axis(poles, &rest, i, tol);
            m.repeated_on_axis |= multiplicity > 1;
            let re = if multiplicity > 0 { 0.0 } else { z.re };
            m.max_real = m.max_real.max(re);
            if re < 0.0 {
                m.slowest_decay = Some(m.slowest_decay.map_or(-re, |s: f64| s.min(-re)));
            } else if re == 0.0 {
                m.undamped = true;
                let w = z.im.abs();
                m.undamped_frequency = Some(m.undamped_frequency.map_or(w, |u: f64| u.min(w)));
            }
        }
        m
    }

    /// A horizon long enough to settle into `band` and a grid fine enough for the fastest
    /// mode: t_final = 1.5·ln(100/band)/σ_slow (σ_slow the slowest decay rate), steps of at
    /// most 0.25/ω_max, between 1001 and 1,000,001 samples.
    pub fn horizon(&self, band: f64) -> (f64, usize) {
        let w = self.omega_max.max(1e-12);
        let t_final = if self.max_real > 0.0 {
            6.0 / self.max_real
        } else if let Some(wu) = self.undamped_frequency {
            10.0 * 2.0 * std::f64::consts::PI / wu
        } else if let Some(s) = self.slowest_decay {
            1.5 * (100.0 / band).ln() / s
        } else {
            10.0 / w.max(1.0)
        };
        let t_final = if t_final.is_finite() && t_final > 0.0 {
            t_final
        } else {
            10.0
        };
        let samples = ((t_final * w / 0.25).ceil() + 1.0).clamp(1001.0, 1_000_001.0) as usize;
        (t_final, samples)
    }
}

/// Which poles are integrators: the largest set of poles nearest the origin that is one
/// multiple pole there.
fn integrators(poles: &[C64], tol: Tolerance) -> Vec<bool> {
    let mut by_size: Vec<usize> = (0..poles.len()).filter(|&i| poles[i].is_finite()).collect();
    by_size.sort_by(|&a, &b| poles[a].norm().total_cmp(&poles[b].norm()));
    cluster(poles, &mut by_size, tol, |_| C64::new(0.0, 0.0));
    let mut out = vec![false; poles.len()];
    for i in by_size {
        out[i] = true;
    }
    out
}

/// Whether pole `i` lies on the imaginary axis: the multiplicity m of the pole at jω (ω the
/// mean imaginary part of its members) that it is part of, among the poles `rest`; 0 when
/// it is off the axis.
fn on_axis(poles: &[C64], rest: &[usize], i: usize, tol: Tolerance) -> usize {
    let z = poles[i];
    if !z.is_finite() || tol.scale == 0.0 {
        return 0;
    }
    // A member of an m-fold pole lies within 2·κ^{1/m}·ω_max of it.
    if z.re.abs() > 2.0 * tol.spread(rest.len().max(1)) {
        return 0;
    }
    let mut near: Vec<usize> = rest
        .iter()
        .copied()
        .filter(|&j| poles[j].is_finite())
        .collect();
    near.sort_by(|&a, &b| (poles[a] - z).norm().total_cmp(&(poles[b] - z).norm()));
    // The nearest is pole i itself: a cluster found always holds it.
    cluster(poles, &mut near, tol, |set| {
        let im = set.iter().map(|&j| poles[j].im).sum::<f64>() / set.len() as f64;
        C64::new(0.0, im)
    });
    near.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    #[test]
    fn a_multiple_integrator_split_by_rounding_is_integrators() {
        // λ² = e splits a double zero into ±√e: with e = ε·ω² (one rounding at the scale
        // ω = 1e3) the pair is ±1.5e-8·ω, an "unstable" +1.5e-5 for a test of simple poles.
        let split = f64::EPSILON.sqrt() * 1e3;
        let m = Modes::of(&[c(split, 0.0), c(-split, 0.0), c(-1e3, 0.0)]);
        assert_eq!(m.integrators, 2);
        assert_eq!(m.max_real, -1e3);
        assert!(!m.undamped);
        // Split into a complex pair ±j√e, the same.
        let m = Modes::of(&[c(0.0, split), c(0.0, -split), c(-1e3, 0.0)]);
        assert_eq!((m.integrators, m.undamped), (2, false));
        // A triple zero: λ³ = e, the three cube roots of e = ε·ω³.
        let r = f64::EPSILON.cbrt() * 1e3;
        let third = 2.0 * std::f64::consts::PI / 3.0;
        let m = Modes::of(&[
            c(r, 0.0),
            c(r * third.cos(), r * third.sin()),
            c(r * third.cos(), -r * third.sin()),
            c(-1e3, 0.0),
        ]);
        assert_eq!((m.integrators, m.max_real), (3, -1e3));
    }

    #[test]
    fn slow_poles_next_to_a_fast_one_decay() {
        // Two slow poles 2e9 times slower than the fast one: the first coefficient of their
        // polynomial, 1.5e-9 in units of ω_max, is far beyond κ = 64·3·ε = 4.3e-14.
        let m = Modes::of(&[c(-1e-3, 0.0), c(-2e-3, 0.0), c(-2e6, 0.0)]);
        assert_eq!(m.integrators, 0);
        assert_eq!(m.slowest_decay, Some(1e-3));
        // A lightly damped slow pair −1e-3 ± j next to −1e7: decaying, not undamped (a
        // tolerance of 1e-9·ω_max = 1e-2 called it undamped).
        let m = Modes::of(&[c(-1e-3, 1.0), c(-1e-3, -1.0), c(-1e7, 0.0)]);
        assert!(!m.undamped);
        assert_eq!(m.slowest_decay, Some(1e-3));
        // Separation 1e12: a pole at −1e-6 next to −1e6 is a slow mode, not an integrator.
        let m = Modes::of(&[c(-1e-6, 0.0), c(-1e6, 0.0)]);
        assert_eq!((m.integrators, m.slowest_decay), (0, Some(1e-6)));
        // Below κ·ω_max (here 64·2·ε·1e6 = 2.8e-8) a pole cannot be told from the origin.
        let m = Modes::of(&[c(-1e-8, 0.0), c(-1e6, 0.0)]);
        assert_eq!((m.integrators, m.slowest_decay), (1, Some(1e6)));
    }

    #[test]
    fn axis_poles_alone_or_repeated() {
        // (s² + 1)² split by rounding into re = ±√ε: on the axis, not unstable.
        let e = f64::EPSILON.sqrt();
        let m = Modes::of(&[c(e, 1.0), c(-e, 1.0), c(e, -1.0), c(-e, -1.0)]);
        assert!(m.undamped && m.repeated_on_axis);
        assert_eq!(m.max_real, 0.0);
        assert_eq!(m.undamped_frequency, Some(1.0));
        // A simple pair with a rounding-size real part, next to a stable pole.
        let m = Modes::of(&[c(1e-17, 2.0), c(1e-17, -2.0), c(-3.0, 0.0)]);
        assert!(m.undamped && !m.repeated_on_axis);
        assert_eq!((m.max_real, m.slowest_decay), (0.0, Some(3.0)));
        // Mirror pairs ±0.01 ± j are two distinct pairs, one growing.
        let m = Modes::of(&[c(0.01, 1.0), c(0.01, -1.0), c(-0.01, 1.0), c(-0.01, -1.0)]);
        assert!(!m.undamped);
        assert_eq!(m.max_real, 0.01);
        // An integrator and an undamped pair (a mass on a spring, undamped), and the same with
        // the pair 3e4 times slower than a fast pole: still one integrator and a pair.
        let m = Modes::of(&[c(0.0, 0.0), c(0.0, 122.3), c(0.0, -122.3)]);
        assert_eq!((m.integrators, m.undamped), (1, true));
        assert_eq!(m.max_real, 0.0);
        assert_eq!(m.slowest_decay, None);
        let m = Modes::of(&[
            c(0.0, 0.0),
            c(0.0, 0.0161),
            c(0.0, -0.0161),
            c(-4689.0, 0.0),
        ]);
        assert_eq!((m.integrators, m.undamped), (1, true));
        assert_eq!(m.undamped_frequency, Some(0.0161));
    }

    #[test]
    fn no_poles_and_non_finite_poles() {
        let m = Modes::of(&[]);
        assert_eq!(
            (m.integrators, m.max_real, m.undamped),
            (0, f64::NEG_INFINITY, false)
        );
        let m = Modes::of(&[c(0.0, 0.0), c(0.0, 0.0)]);
        assert_eq!((m.integrators, m.max_real), (2, f64::NEG_INFINITY));
        let m = Modes::of(&[c(f64::NAN, 0.0), c(-1.0, 0.0)]);
        assert_eq!(m.integrators, 0);
    }
}
