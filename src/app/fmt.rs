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

/// A force in N: two decimals from 10 N up (186.73), five significant digits below
/// (1.1166e-3: 0.02 N was 1 digit, 0.0011 N printed as 0.00) and from 1e9 N on. The sizing
/// study's own (its reasons print forces so), so a force reads the same everywhere.
pub fn newtons(x: f64) -> String {
    pumpgrind::study::sizing::newtons(x)
}

/// A user value as echoed in text and errors: readable at any magnitude (`1e308`, `1e-10`,
/// `0.02`, `80`), never hundreds of digits. The same function as the core's error values.
pub fn num(x: f64) -> String {
    pumpgrind::error::number(x)
}

/// A derived value (a fraction as %, a unit conversion) as echoed: 12 significant digits,
/// then as [`num`] (an overshoot limit of 1e-300 reads 1e-298 %, not 1.0000000000000001e-298).
pub fn rounded(x: f64) -> String {
    pumpgrind::error::rounded(x)
}

/// Metres to millimetres, rounded to 12 significant digits so that 0.08 m prints as 80 mm,
/// not 80.00000000000001, while a rod of 1e-10 mm stays 1e-10 mm (not 0).
pub fn mm(x: f64) -> f64 {
    pumpgrind::pneumatic::mm(x)
}

/// Rewrite every number of more than 25 digits in `text` (how Rust's `{}` prints a float
/// beyond 1e25 or below 1e-8 with all its digits) as the same value in [`num`]'s form, so no
/// message or table prints a 300-digit number, whichever code formatted it. Values are
/// preserved exactly (round trip). JSON numbers (at most 17 significant digits and 5 leading
/// zeros) are below the threshold and never touched.
pub fn readable_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let mut last = 0;
    while i < b.len() {
        if b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.'))
        {
            let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            let mut digits = 0;
            let mut dot = false;
            while j < b.len() && (b[j].is_ascii_digit() || (b[j] == b'.' && !dot)) {
                if b[j] == b'.' {
                    // A dot not followed by a digit ends the number ("80 mm." stays).
                    if !(j + 1 < b.len() && b[j + 1].is_ascii_digit()) {
                        break;
                    }
                    dot = true;
                } else {
                    digits += 1;
                }
                j += 1;
            }
            let followed_by_exponent = j < b.len() && matches!(b[j], b'e' | b'E');
            if digits > 25
                && !followed_by_exponent
                && let Ok(x) = text[start..j].parse::<f64>()
            {
                out.push_str(&text[last..start]);
                out.push_str(&num(x));
                last = j;
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out.push_str(&text[last..]);
    out
}

/// A controller in words, only its non-zero terms: "P: Kp = 10", "PID: Kp = 2, Ki = 0.5,
/// Kd = 0.01, Tf = 0.01 s".
pub fn pid(c: &pumpgrind::control::Pid) -> String {
    let g = |x: f64| {
        let x = x + 0.0; // −0 reads as 0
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
        num(mm(c.bore())),
        num(mm(c.rod())),
        num(mm(c.stroke()))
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

/// What a list of cylinders is called: Table 2 for the built-in table, else the file it came
/// from (a params file may replace the table).
pub fn cylinder_table(set: &pumpgrind::ParamSet) -> String {
    match &set.cylinders_origin {
        pumpgrind::pneumatic::params::Origin::Default => "Table 2 cylinders".to_string(),
        pumpgrind::pneumatic::params::Origin::Override(f) => format!("Cylinders of {f}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn millimetres_keep_small_values_and_drop_float_noise() {
        assert_eq!(mm(0.08), 80.0);
        assert_eq!(mm(0.025), 25.0);
        assert_eq!(mm(1e-13), 1e-10);
        assert_eq!(num(mm(1e-13)), "1e-10");
    }

    #[test]
    fn long_digit_runs_become_readable() {
        let long = format!("f_r = {} mm, v = {} m/min", 1e308, -1e300);
        let r = readable_numbers(&long);
        assert_eq!(r, "f_r = 1e308 mm, v = -1e300 m/min");
        let small = format!("x = {}.", 1e-30);
        assert_eq!(readable_numbers(&small), "x = 1e-30.");
        // Ordinary numbers, exponents and identifiers are left alone.
        for t in [
            "D = 80 mm, 2.1341e-3, 0.30000000000000004, v2_m3 1234567890123",
            "abc123456789012345678901234 x",
            "",
            "1e3000000000000000000000000000",
        ] {
            assert_eq!(readable_numbers(t), t);
        }
    }

    proptest::proptest! {
        #[test]
        fn readable_numbers_preserve_values_and_leave_json_alone(x in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO) {
            // JSON (serde_json's shortest form) is never rewritten.
            let j = serde_json::to_string(&x).unwrap();
            proptest::prop_assert_eq!(readable_numbers(&j), j.clone());
            // Rust's positional `{}` is rewritten only when long, and to the same value.
            let text = format!("v = {x} m");
            let r = readable_numbers(&text);
            let back: f64 = r.trim_start_matches("v = ").trim_end_matches(" m").parse().unwrap();
            proptest::prop_assert_eq!(back, x);
            proptest::prop_assert!(r.len() <= 40, "{}", r);
        }
    }
}
