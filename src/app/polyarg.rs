//! Parsing polynomial coefficients given on the command line ("1 2 8 12", descending powers,
//! separated by spaces or commas).

use pumpgrind::Poly;

use super::InputError;

/// The largest degree of a polynomial given on the command line: every command answers
/// degree 200 within seconds (the control loops here are of degree ≤ 6; degree 2000 took
/// minutes in `hurwitz`, `step` and `bode`).
pub const MAX_DEGREE: usize = 200;

/// Parse `text` given to `flag`. `allow_zero` accepts the single coefficient "0" (a zero
/// numerator); otherwise the leading coefficient must be non-zero.
pub fn parse(flag: &str, text: &str, allow_zero: bool) -> Result<Poly, InputError> {
    // "1,,2" is a coefficient left out, not s + 2: refused rather than guessed.
    if text.contains(',') && text.split(',').any(|f| f.trim().is_empty()) {
        return Err(InputError(format!(
            "{flag} {text:?}: a coefficient is missing between commas (or after the last); give every coefficient, 0 included, e.g. {flag} \"1,0,2\""
        )));
    }
    let tokens: Vec<&str> = text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .collect();
    if tokens.is_empty() {
        return Err(InputError(format!(
            "{flag} is empty: give the coefficients in descending powers of s, e.g. {flag} \"1 2 3\""
        )));
    }
    let n = tokens.len() - 1;
    if n > MAX_DEGREE {
        return Err(InputError(format!(
            "{flag}: degree {n} is above {MAX_DEGREE}, the largest accepted (the analyses' cost grows with the cube of the degree: degree 2000 ran for minutes)"
        )));
    }
    let mut coeffs = Vec::with_capacity(tokens.len());
    for (i, t) in tokens.iter().enumerate() {
        let power = n - i;
        let x: f64 = t.parse().map_err(|_| {
            InputError(format!(
                "{flag}: coefficient {} (of s^{power}) is {t:?}, not a number",
                i + 1
            ))
        })?;
        if !x.is_finite() {
            return Err(InputError(format!(
                "{flag}: coefficient {} (of s^{power}) is {x}: coefficients must be finite",
                i + 1
            )));
        }
        coeffs.push(x);
    }
    if coeffs[0] == 0.0 && !(allow_zero && coeffs.len() == 1) {
        return Err(InputError(format!(
            "{flag}: the leading coefficient (coefficient 1, of s^{n}) is zero: drop it or give a non-zero one"
        )));
    }
    Poly::from_descending(&coeffs).map_err(|e| InputError(format!("{flag}: {e}")))
}

/// The transfer function of `--num` and `--den`.
pub fn transfer_function(num: &str, den: &str) -> anyhow::Result<pumpgrind::Tf> {
    Ok(pumpgrind::Tf::new(
        parse("--num", num, true)?,
        parse("--den", den, false)?,
    )?)
}

/// [`transfer_function`], refused unless proper (deg `--num` ≤ deg `--den`), as a step
/// response needs: the core's refusal named neither flag.
pub fn proper_transfer_function(num: &str, den: &str) -> anyhow::Result<pumpgrind::Tf> {
    let (n, d) = (parse("--num", num, true)?, parse("--den", den, false)?);
    let (dn, dd) = (n.degree().unwrap_or(0), d.degree().unwrap_or(0));
    if dn > dd {
        return Err(InputError(format!(
            "--num {:?} has degree {dn} and --den {:?} degree {dd}: the numerator degree must be <= the denominator degree (an improper transfer function has no step response)",
            num.trim(),
            den.trim()
        ))
        .into());
    }
    Ok(pumpgrind::Tf::new(n, d)?)
}

/// [`transfer_function`] of an open loop to be closed with unity feedback, refused when the
/// closed loop's characteristic polynomial `--den` + `--num` is zero (`--num -1 --den 1`).
pub fn open_loop(num: &str, den: &str) -> anyhow::Result<pumpgrind::Tf> {
    let (n, d) = (parse("--num", num, true)?, parse("--den", den, false)?);
    if (&d + &n).is_zero() {
        return Err(InputError(format!(
            "--num {:?} and --den {:?}: the closed loop's characteristic polynomial --den + --num is zero (the loop 1 + G = 0 has no transfer function); give a --num other than minus --den",
            num.trim(),
            den.trim()
        ))
        .into());
    }
    Ok(pumpgrind::Tf::new(n, d)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!(
            parse("--poly", "1 2, 3", false).unwrap(),
            Poly::from_descending(&[1.0, 2.0, 3.0]).unwrap()
        );
        assert!(
            parse("--poly", "  ", false)
                .unwrap_err()
                .0
                .contains("empty")
        );
        assert!(
            parse("--poly", "1 x 3", false)
                .unwrap_err()
                .0
                .contains("coefficient 2")
        );
        assert!(
            parse("--poly", "1 NaN", false)
                .unwrap_err()
                .0
                .contains("NaN")
        );
        assert!(
            parse("--poly", "1 inf", false)
                .unwrap_err()
                .0
                .contains("inf")
        );
        assert!(
            parse("--poly", "0 1 2", false)
                .unwrap_err()
                .0
                .contains("leading")
        );
        assert!(parse("--num", "0", true).unwrap().is_zero());
        assert!(parse("--poly", "0", false).is_err());
    }
}
