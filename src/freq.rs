//! Frequency response and stability margins of an open loop L(s).
//!
//! The crossovers are found as roots of polynomials, not read off a grid: the gain crossovers
//! |L(jω)| = 1 are the positive roots x = ω² of |N(jω)|² − |D(jω)|², a real polynomial in
//! ω² (both squares are even polynomials); the phase crossovers Im L(jω) = 0 are the positive
//! roots of Im N(jω)·D(−jω), ω times a real polynomial in ω². The polynomials are formed after
//! a frequency scaling s = α·z that makes L's coefficients O(1), and every root is then
//! polished on the exact frequency response.

use crate::C64;
use crate::error::Result;
use crate::poly::Poly;
use crate::tf::Tf;

/// The stability margins of an open loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain margin, dB (+∞ when the phase never crosses −180°).
    pub gain_margin_db: f64,
    /// Phase-crossover frequency of the gain margin, rad/s.
    pub phase_crossover: Option<f64>,
    /// Phase margin, degrees (+∞ when |L| never crosses 1).
    pub phase_margin: f64,
    /// Gain-crossover frequency of the phase margin, rad/s.
    pub gain_crossover: Option<f64>,
    /// Delay margin, s: the smallest pure delay that destabilises the loop (+∞ without a gain
    /// crossover).
    pub delay_margin: f64,
}

/// One point of a frequency response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// ω, rad/s.
    pub w: f64,
    /// 20·log10|L(jω)|, dB.
    pub magnitude_db: f64,
    /// ∠L(jω), degrees, continuous in ω.
    pub phase_deg: f64,
}

/// p(s)·p(−s) evaluated on s = jω, as a polynomial in x = ω².
fn abs_squared_in_w2(p: &Poly) -> Poly {
    let c = p.coeffs();
    let neg: Vec<f64> = c
        .iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
        .collect();
    let q = p * &Poly::from_coeffs_unchecked(neg);
    // q is even: q(jω) = Σ q_2m·(−1)^m·ω^{2m}.
    let r: Vec<f64> = q
        .coeffs()
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(m, v)| if m % 2 == 1 { -v } else { *v })
        .collect();
    Poly::from_coeffs_unchecked(r)
}

/// Im(N(jω)·D(−jω))/ω as a polynomial in x = ω².
fn imag_over_w_in_w2(n: &Poly, d: &Poly) -> Poly {
    let dc = d.coeffs();
    let dneg: Vec<f64> = dc
        .iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
        .collect();
    let m = n * &Poly::from_coeffs_unchecked(dneg);
    // Odd terms m_k·j^k·ω^k have Im = m_k·(−1)^((k−1)/2)·ω^k.
    let r: Vec<f64> = m
        .coeffs()
        .iter()
        .enumerate()
        .skip(1)
        .step_by(2)
        .map(|(k, v)| if (k / 2) % 2 == 1 { -v } else { *v })
        .collect();
    Poly::from_coeffs_unchecked(r)
}

/// Positive real roots of p (within a relative imaginary tolerance), ascending.
fn positive_real_roots(p: &Poly) -> Result<Vec<f64>> {
    if p.degree().is_none_or(|d| d == 0) {
        return Ok(Vec::new());
    }
    let mut out: Vec<f64> = p
        .roots()?
        .into_iter()
        .filter(|z| z.re > 0.0 && z.im.abs() <= 1e-7 * z.norm())
        .map(|z| z.re)
        .collect();
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    Ok(out)
}

/// Polish a root ω of f(ln ω) by secant steps in ln ω, keeping the better of the two.
fn polish(f: impl Fn(f64) -> f64, w: f64) -> f64 {
    let (mut x0, mut x1) = (w.ln(), w.ln() + 1e-6);
    let (mut f0, mut f1) = (f(x0.exp()), f(x1.exp()));
    for _ in 0..30 {
        if f1 == f0 {
            break;
        }
        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        if !x2.is_finite() || (x2 - x1).abs() > 0.1 {
            break;
        }
        x0 = x1;
        f0 = f1;
        x1 = x2;
        f1 = f(x1.exp());
        if (x1 - x0).abs() < 1e-15 {
            break;
        }
    }
    if f1.abs() <= f(w).abs() { x1.exp() } else { w }
}

/// L(jω).
pub fn response(l: &Tf, w: f64) -> C64 {
    l.eval(C64::new(0.0, w))
}

/// Gain and phase margins, their crossover frequencies and the delay margin of the open loop
/// `l` (closed with negative unity feedback). With several crossovers the smallest margin is
/// reported.
pub fn margins(l: &Tf) -> Result<Margins> {
    let none = Margins {
        gain_margin_db: f64::INFINITY,
        phase_crossover: None,
        phase_margin: f64::INFINITY,
        gain_crossover: None,
        delay_margin: f64::INFINITY,
    };
    if l.num().is_zero() {
        return Ok(none);
    }
    // Frequency-scale so that the polynomials below are well conditioned: L(α·z).
    let e = l.den().balancing_exponent().clamp(-500, 500);
    let alpha = 2f64.powi(e as i32);
    let scale = |p: &Poly| -> Poly {
        Poly::from_coeffs_unchecked(
            p.coeffs()
                .iter()
                .enumerate()
                .map(|(k, c)| c * alpha.powi(k as i32))
                .collect(),
        )
    };
    let (n, d) = (scale(l.num()), scale(l.den()));
    let norm = d.coeffs().iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let (n, d) = (n.scale(1.0 / norm), d.scale(1.0 / norm));

    let mut m = none;
    // Gain crossovers.
    let gain_eq = &abs_squared_in_w2(&n) - &abs_squared_in_w2(&d);
    for x in positive_real_roots(&gain_eq)? {
        let w = polish(|w| response(l, w).norm().ln(), alpha * x.sqrt());
        let phase = response(l, w).arg().to_degrees();
        // PM = 180° + ∠L, wrapped into (−180°, 180°].
        let mut pm = 180.0 + phase;
        while pm > 180.0 {
            pm -= 360.0;
        }
        while pm <= -180.0 {
            pm += 360.0;
        }
        if pm < m.phase_margin {
            m.phase_margin = pm;
            m.gain_crossover = Some(w);
        }
        let dm = if pm > 0.0 { pm.to_radians() / w } else { 0.0 };
        m.delay_margin = m.delay_margin.min(dm);
    }
    // Phase crossovers on the negative real axis.
    let phase_eq = imag_over_w_in_w2(&n, &d);
    for x in positive_real_roots(&phase_eq)? {
        let w = polish(
            |w| response(l, w).im / response(l, w).norm(),
            alpha * x.sqrt(),
        );
        let v = response(l, w);
        if v.re < 0.0 {
            let gm_db = -20.0 * v.norm().log10();
            if gm_db < m.gain_margin_db {
                m.gain_margin_db = gm_db;
                m.phase_crossover = Some(w);
            }
        }
    }
    Ok(m)
}

/// The frequency response on `points` log-spaced frequencies over [w_min, w_max], plus 41
/// points across each lightly damped pole or zero pair (ζ < 0.2: ω_n·(1 ± 5ζ)) so that sharp
/// resonances are drawn with their true height; the phase continuous in ω (summed over the
/// poles and zeros, each angle continuous).
pub fn bode(l: &Tf, w_min: f64, w_max: f64, points: usize) -> Result<Vec<Point>> {
    let zeros = l.zeros()?;
    let poles = l.poles()?;
    let gain_sign = {
        let lead = l.num().leading() / l.den().leading();
        if lead < 0.0 { 180.0 } else { 0.0 }
    };
    let angle = |r: &C64, w: f64| -> f64 {
        // arg(jω − r), continuous for ω > 0: in (−90°, 270°).
        let v = C64::new(-r.re, w - r.im);
        let a = v.im.atan2(v.re).to_degrees();
        if a < -90.0 { a + 360.0 } else { a }
    };
    let n = points.max(2);
    let (l0, l1) = (w_min.ln(), w_max.ln());
    let mut ws: Vec<f64> = (0..n)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp())
        .collect();
    for r in zeros.iter().chain(poles.iter()).filter(|r| r.im > 0.0) {
        let wn = r.norm();
        let zeta = -r.re / wn;
        if zeta.abs() < 0.2 {
            let span = 5.0 * zeta.abs().max(1e-4);
            for i in 0..41 {
                let w = wn * (1.0 + span * (i as f64 / 20.0 - 1.0));
                if w > w_min && w < w_max {
                    ws.push(w);
                }
            }
        }
    }
    ws.sort_by(f64::total_cmp);
    ws.dedup();
    Ok(ws
        .into_iter()
        .map(|w| {
            let phase = gain_sign + zeros.iter().map(|z| angle(z, w)).sum::<f64>()
                - poles.iter().map(|p| angle(p, w)).sum::<f64>();
            Point {
                w,
                magnitude_db: 20.0 * response(l, w).norm().log10(),
                phase_deg: phase,
            }
        })
        .collect())
}

/// A frequency range covering the dynamics of `l`: two decades below its slowest and above
/// its fastest non-zero pole or zero, widened to include the crossovers.
pub fn default_range(l: &Tf, m: &Margins) -> Result<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for z in l.zeros()?.iter().chain(l.poles()?.iter()) {
        let r = z.norm();
        if r > 0.0 {
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    for w in [m.gain_crossover, m.phase_crossover].into_iter().flatten() {
        lo = lo.min(w);
        hi = hi.max(w);
    }
    if !lo.is_finite() || hi <= 0.0 {
        return Ok((1e-2, 1e2));
    }
    Ok((lo / 100.0, hi * 100.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(n: &[f64], d: &[f64]) -> Tf {
        Tf::from_descending(n, d).unwrap()
    }

    #[test]
    fn third_order_lag() {
        // 2/(s+1)³: phase −180° at ω = √3 where |L| = 2/8 → GM = 4 (12.0412 dB);
        // |L| = 1 at ω = √(2^(2/3) − 1) = 0.766421, PM = 180° − 3·atan ω = 67.5981°.
        let m = margins(&tf(&[2.0], &[1.0, 3.0, 3.0, 1.0])).unwrap();
        assert!((m.gain_margin_db - 20.0 * 4f64.log10()).abs() < 1e-9);
        assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-10);
        let wc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
        assert!((m.gain_crossover.unwrap() - wc).abs() < 1e-10);
        let pm = 180.0 - 3.0 * wc.atan().to_degrees();
        assert!((m.phase_margin - pm).abs() < 1e-8);
        assert!((pm - 67.5981).abs() < 1e-4);
        assert!((m.delay_margin - pm.to_radians() / wc).abs() < 1e-10);
    }

    #[test]
    fn cubic_from_the_stability_tests() {
        // 1/(s³ + 2s² + 3s + 4): Im = 0 at ω = √3, L = 1/(4 − 2·3) = −1/2 → GM = 2.
        let m = margins(&tf(&[1.0], &[1.0, 2.0, 3.0, 4.0])).unwrap();
        assert!((m.gain_margin_db - 20.0 * 2f64.log10()).abs() < 1e-9);
        assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-10);
        // |L| < 1 everywhere (|D(j0)| = 4): no gain crossover.
        assert_eq!(m.phase_margin, f64::INFINITY);
        assert_eq!(m.gain_crossover, None);
    }

    #[test]
    fn integrator_loop() {
        // 1/(s(s+1)): |L| = 1 at ω⁴ + ω² − 1 = 0 → ω² = (√5 − 1)/2; PM = 90° − atan ω.
        let m = margins(&tf(&[1.0], &[1.0, 1.0, 0.0])).unwrap();
        let w = ((5f64.sqrt() - 1.0) / 2.0).sqrt();
        assert!((m.gain_crossover.unwrap() - w).abs() < 1e-10);
        assert!((m.phase_margin - (90.0 - w.atan().to_degrees())).abs() < 1e-8);
        assert_eq!(m.gain_margin_db, f64::INFINITY);
    }

    #[test]
    fn bode_phase_is_continuous() {
        let l = tf(&[2.0], &[1.0, 3.0, 3.0, 1.0]);
        let pts = bode(&l, 1e-3, 1e3, 200).unwrap();
        assert!((pts[0].phase_deg).abs() < 1.0);
        assert!((pts[199].phase_deg + 270.0).abs() < 1.0);
        for w in pts.windows(2) {
            assert!((w[1].phase_deg - w[0].phase_deg).abs() < 10.0);
        }
        assert!((pts[0].magnitude_db - 20.0 * 2f64.log10()).abs() < 1e-3);
    }
}

#[cfg(test)]
mod plant_tests {
    use super::*;
    use crate::pneumatic::loops::{Loop, margins as loop_margins};
    use crate::{Cylinder, Params, Plant, Variant};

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
}
