//! Number formatting for the text outputs.

use pumpgrind::C64;
use pumpgrind::tf::DcGain;

/// Five significant digits in scientific notation, e.g. `2.1341e-3`.
pub fn sci(x: f64) -> String {
    format!("{:.4e}", x + 0.0)
}

/// A complex root as `-2.0000e0 ± 1.9565e2j` when its partner is implied, or `a + bj`.
pub fn root(z: C64) -> String {
    if z.im == 0.0 {
        sci(z.re)
    } else {
        let sign = if z.im < 0.0 { '-' } else { '+' };
        format!("{} {sign} {}j", sci(z.re), sci(z.im.abs()))
    }
}

/// A list of roots, conjugate pairs printed once with ±.
pub fn roots(zs: &[C64]) -> String {
    if zs.is_empty() {
        return "none".into();
    }
    let mut parts = Vec::new();
    for z in zs {
        if z.im < 0.0 && zs.iter().any(|w| w.im > 0.0 && *w == z.conj()) {
            continue;
        }
        if z.im > 0.0 {
            parts.push(format!("{} ± {}j", sci(z.re), sci(z.im)));
        } else {
            parts.push(root(*z));
        }
    }
    parts.join(", ")
}

/// The DC gain in words: a number, or the integrator and its gain lim s^n·G(s).
pub fn dc_gain(g: DcGain, unit: &str) -> String {
    match g {
        DcGain::Finite(v) => format!("{} {unit}", sci(v)),
        DcGain::Integrating { order: 1, gain } => {
            format!(
                "integrating (one pole at s = 0), lim s·G(s) = {} ({unit})/s",
                sci(gain)
            )
        }
        DcGain::Integrating { order, gain } => format!(
            "integrating ({order} poles at s = 0), lim s^{order}·G(s) = {} ({unit})/s^{order}",
            sci(gain)
        ),
        DcGain::Differentiating { order } => {
            format!("0 ({order} zero(s) at s = 0)")
        }
    }
}

/// Metres to millimetres, rounded so that 0.08 m prints as 80 mm, not 80.00000000000001.
pub fn mm(x: f64) -> f64 {
    (x * 1e3 * 1e9).round() / 1e9
}

/// A controller in words, only its non-zero terms: "P: Kp = 10", "PID: Kp = 2, Ki = 0.5,
/// Kd = 0.01, Tf = 0.01 s".
pub fn pid(c: &pumpgrind::control::Pid) -> String {
    let g = |x: f64| {
        let s = format!("{x:.4e}");
        // 4 significant digits, plain where that reads better.
        if (1e-3..1e4).contains(&x.abs()) {
            let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        } else {
            s
        }
    };
    let mut parts = vec![format!("Kp = {}", g(c.kp))];
    if c.ki != 0.0 {
        parts.push(format!("Ki = {}", g(c.ki)));
    }
    if c.kd != 0.0 {
        parts.push(format!("Kd = {}", g(c.kd)));
        parts.push(format!("Tf = {} s", g(c.tf)));
    }
    format!("{}: {}", c.form().name().to_uppercase(), parts.join(", "))
}

/// "D = 80 mm, d = 25 mm, L = 100 mm".
pub fn cylinder(c: &pumpgrind::Cylinder) -> String {
    format!(
        "D = {} mm, d = {} mm, L = {} mm",
        mm(c.bore()),
        mm(c.rod()),
        mm(c.stroke())
    )
}

/// A relative difference in whole per cent with its sign, "+4 %", "−2 %", "0 %" (no "−0").
pub fn pct_diff(ours: f64, theirs: f64) -> String {
    let p = (100.0 * (ours - theirs) / theirs).round();
    if p == 0.0 {
        "0 %".into()
    } else {
        format!("{p:+} %")
    }
}
