//! Parsing quantities given on the command line: durations ("2s", "500ms", "1.5min", a bare
//! number is seconds), forces, lengths and fractions ("2%", "0.02").

/// A number from its literal, refusing one that f64 rounds to 0 or to ±∞ although it is
/// neither (`1e-400`, `1e400`): the validators would otherwise see, and echo, a value the
/// user never wrote ("= 0"). Words like `inf` and `nan` pass, for the validators to refuse
/// with their ranges.
pub fn literal(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let x: f64 = t.parse().map_err(|_| format!("{t:?} is not a number"))?;
    let mantissa = t.split(['e', 'E']).next().unwrap_or("");
    if x == 0.0 && mantissa.chars().any(|c| c.is_ascii_digit() && c != '0') {
        return Err(format!(
            "{t} is below the smallest f64 (about 4.9e-324): it would be read as 0"
        ));
    }
    if x.is_infinite() && !t.to_ascii_lowercase().contains("inf") {
        return Err(format!("{t} is beyond the largest f64 (about 1.8e308)"));
    }
    Ok(x)
}

/// The number of a quantity's literal for `flag`: [`literal`], or `what` when it is none.
fn quantity(flag: &str, text: &str, number: &str, what: &str) -> Result<f64, String> {
    match literal(number) {
        Ok(x) => Ok(x),
        Err(e) if number.trim().parse::<f64>().is_ok() => Err(format!("{flag} = {text:?}: {e}")),
        Err(_) => Err(format!("{flag} = {text:?}: {what}")),
    }
}

/// Parse a duration in seconds for `flag`; it must be finite and > 0.
pub fn duration(flag: &str, text: &str) -> Result<f64, String> {
    let s = seconds(flag, text, "> 0")?;
    if !(s.is_finite() && s > 0.0) {
        return Err(format!("{flag} = {text:?}: must be a finite duration > 0"));
    }
    Ok(s)
}

/// Parse a time in seconds for `flag` that may be 0 (a start time, `--delay`): finite, ≥ 0.
pub fn start_time(flag: &str, text: &str) -> Result<f64, String> {
    let s = seconds(flag, text, "≥ 0")?;
    if !(s.is_finite() && s >= 0.0) {
        return Err(format!("{flag} = {text:?}: must be a finite time ≥ 0"));
    }
    Ok(s + 0.0)
}

/// The seconds of `text` (a number with a unit of time, or bare seconds), unchecked;
/// `bound` completes the message of a text that is not one ("a finite time > 0").
fn seconds(flag: &str, text: &str, bound: &str) -> Result<f64, String> {
    let t = text.trim();
    let (number, factor) = if let Some(v) = t.strip_suffix("ms") {
        (v, 1e-3)
    } else if let Some(v) = t.strip_suffix("us").or_else(|| t.strip_suffix("µs")) {
        (v, 1e-6)
    } else if let Some(v) = t.strip_suffix("min") {
        (v, 60.0)
    } else if let Some(v) = t.strip_suffix('s') {
        (v, 1.0)
    } else if let Some(v) = t.strip_suffix('h') {
        (v, 3600.0)
    } else {
        (t, 1.0)
    };
    let what =
        format!("not a duration (a finite time {bound} with its unit, e.g. 2s, 500ms, 1.5min)");
    Ok(quantity(flag, text, number, &what)? * factor)
}

/// Parse a force in newtons for `flag` ("373N", "0.373kN", a bare number is N); it must be
/// finite (its range is the cylinder's, checked where the cylinder is known).
pub fn force(flag: &str, text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (number, factor) = if let Some(v) = t.strip_suffix("kN") {
        (v, 1e3)
    } else if let Some(v) = t.strip_suffix('N') {
        (v, 1.0)
    } else {
        (t, 1.0)
    };
    let x = quantity(flag, text, number, "not a force (write e.g. 373N or 0.4kN)")?;
    let f = x * factor;
    if !f.is_finite() {
        return Err(format!("{flag} = {text:?}: must be a finite force"));
    }
    Ok(f)
}

/// Parse a length in metres for `flag` ("10mm", "1cm", "500um", "0.01m"; a bare number is
/// in `bare` metres: 1e-3 for a flag documented in mm); it must be finite (its range is the
/// cylinder's, checked where the cylinder is known).
pub fn length(flag: &str, text: &str, bare: f64) -> Result<f64, String> {
    let t = text.trim();
    let (number, factor) = if let Some(v) = t.strip_suffix("mm") {
        (v, 1e-3)
    } else if let Some(v) = t.strip_suffix("cm") {
        (v, 1e-2)
    } else if let Some(v) = t.strip_suffix("um").or_else(|| t.strip_suffix("µm")) {
        (v, 1e-6)
    } else if let Some(v) = t.strip_suffix('m') {
        (v, 1.0)
    } else {
        (t, bare)
    };
    let x = quantity(
        flag,
        text,
        number,
        "not a length (write e.g. 10mm, -2.5mm, 200um)",
    )?;
    let m = x * factor;
    if !m.is_finite() {
        return Err(format!("{flag} = {text:?}: must be a finite length"));
    }
    Ok(m)
}

/// [`fraction`], with what `flag` accepts (`range`, e.g. "[0, 100) %") added to the message of
/// a value that is not a number: the caller's range check never sees such a value.
pub fn fraction_in(flag: &str, text: &str, range: &str) -> Result<f64, String> {
    fraction(flag, text).map_err(|e| {
        if e.contains("not a number") {
            format!("{e}; accepted: {range}")
        } else {
            e
        }
    })
}

/// Parse a fraction for `flag`: "2%" is 0.02, a bare number is taken as is.
pub fn fraction(flag: &str, text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (number, factor) = match t.strip_suffix('%') {
        Some(v) => (v, 0.01),
        None => (t, 1.0),
    };
    let x = quantity(flag, text, number, "not a number (write e.g. 2% or 0.02)")?;
    if !x.is_finite() {
        return Err(format!("{flag} = {text:?}: must be finite"));
    }
    Ok(x * factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_that_f64_would_round_to_zero_or_infinity_are_refused() {
        assert_eq!(literal("1e-300"), Ok(1e-300));
        assert_eq!(literal("0"), Ok(0.0));
        assert_eq!(literal("0.000e-999"), Ok(0.0));
        assert_eq!(literal("-inf"), Ok(f64::NEG_INFINITY));
        assert!(literal("nan").unwrap().is_nan());
        assert!(literal("1e-400").unwrap_err().contains("read as 0"));
        assert!(literal("-2.5e-330").unwrap_err().contains("read as 0"));
        assert!(literal("1e400").unwrap_err().contains("beyond the largest"));
        assert!(literal("x").is_err());
        let e = duration("--t-final", "1e-400s").unwrap_err();
        assert!(
            e.starts_with("--t-final = \"1e-400s\": 1e-400 is below"),
            "{e}"
        );
        let e = length("--step", "1e999mm", 1e-3).unwrap_err();
        assert!(e.contains("beyond the largest"), "{e}");
    }

    #[test]
    fn durations() {
        assert_eq!(duration("--t", "2s"), Ok(2.0));
        assert_eq!(duration("--t", "500ms"), Ok(0.5));
        assert_eq!(duration("--t", "1.5min"), Ok(90.0));
        assert_eq!(duration("--t", "3"), Ok(3.0));
        assert!((duration("--t", "100us").unwrap() - 1e-4).abs() < 1e-18);
        assert!(duration("--t", "0s").is_err());
        assert!(duration("--t", "-2s").is_err());
        assert!(duration("--t", "inf").is_err());
        assert!(duration("--t", "NaN s").is_err());
        assert!(duration("--t", "abc").unwrap_err().contains("--t"));
    }

    #[test]
    fn forces() {
        assert_eq!(force("--load", "373N"), Ok(373.0));
        assert_eq!(force("--load", "0.5kN"), Ok(500.0));
        assert_eq!(force("--load", " 12 "), Ok(12.0));
        assert_eq!(force("--load", "-3 N"), Ok(-3.0));
        assert!(
            force("--load", "1e309N")
                .unwrap_err()
                .contains("beyond the largest f64")
        );
        assert!(force("--load", "NaN").is_err());
        assert!(force("--load", "5 lbf").unwrap_err().contains("--load"));
    }

    #[test]
    fn fractions() {
        assert_eq!(fraction("--b", "2%"), Ok(0.02));
        assert_eq!(fraction("--b", "0.05"), Ok(0.05));
        assert!(fraction("--b", "x%").is_err());
    }
}
