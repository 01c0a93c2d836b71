//! What each plain-number flag accepts, for the message of a value that is not a number
//! (`--bore 80mm`, `--bore 1,5`, `--bore 0x10`): the validators, which give the range, never
//! see such a value, so the parse error names it from here. The test below checks every entry
//! against the validator's own message for the same flag.

/// The flags that take a plain number: (subcommand, flag, what it accepts). The subcommand is
/// `None` where the flag means the same everywhere.
const ACCEPTED: &[(Option<&str>, &str, &str)] = &[
    (None, "--bore", "in [1, 1000] mm"),
    (None, "--stroke", "in [1, 10000] mm"),
    (
        None,
        "--rod",
        "in [0.1 mm, the bore), leaving at least 1 % of the piston area",
    ),
    (None, "--conductance", "in [1e-13, 0.0001] m³/(s·Pa) ANR"),
    (None, "--nominal-flow", "in [0.001, 1e7] l/min ANR"),
    (None, "--critical-ratio", "in (0, 1)"),
    (None, "--subsonic-index", "in (0, 10]"),
    (None, "--depth-mm", "in [0.0001, 10] mm"),
    (None, "--feed-m-min", "in [0.001, 100] m/min"),
    (None, "--speed-m-min", "in [0.01, 10000] m/min"),
    (None, "--ratio", "in [1.5, 3]"),
    (Some("disturb"), "--amplitude", "finite"),
    (None, "--amplitude", "finite and non-zero"),
    (None, "--reference", "finite and non-zero"),
    (None, "--phase-margin", "in [0, 90] degrees"),
    (None, "--rtol", "in (0, 1e-6]"),
    (
        None,
        "--cycles-per-min",
        "in (0, 10000] double strokes per minute",
    ),
    (None, "--speed-mm-s", "in (0, 10000] mm/s"),
];

/// What `flag` of `sub` accepts, when it takes a plain number.
pub fn accepted(sub: &str, flag: &str) -> Option<&'static str> {
    ACCEPTED
        .iter()
        .find(|(s, f, _)| *f == flag && s.is_some_and(|s| s == sub))
        .or_else(|| ACCEPTED.iter().find(|(s, f, _)| *f == flag && s.is_none()))
        .map(|(_, _, what)| *what)
}

#[cfg(test)]
mod tests {
    use super::accepted;

    /// A command line for each entry, with `X` for the value of the flag under test.
    const CASES: &[&str] = &[
        "step --bore X --stroke 100",
        "step --bore 80 --stroke X",
        "valve --conductance X",
        "valve --nominal-flow X",
        "valve --critical-ratio X",
        "valve --subsonic-index X",
        "force --depth-mm X --feed-m-min 1 --speed-m-min 1",
        "force --depth-mm 1 --feed-m-min X --speed-m-min 1",
        "force --depth-mm 1 --feed-m-min 1 --speed-m-min X",
        "force --depth-mm 1 --feed-m-min 1 --speed-m-min 1 --ratio X",
        "hurwitz --amplitude X",
        "step --amplitude X",
        "disturb --amplitude X",
        "disturb --reference X",
        "tune --phase-margin X",
        "simulate --rtol X",
        "size --force 373N --cycles-per-min X",
        "size --force 373N --speed-mm-s X",
    ];

    fn words(case: &str, value: &str) -> Vec<String> {
        std::iter::once("pumpgrind".to_string())
            .chain(
                case.split(' ')
                    .map(|w| if w == "X" { value.into() } else { w.into() }),
            )
            .collect()
    }

    /// Each entry says what the validator says: the flag's value `nan` is refused with a
    /// message that contains the entry's range (the number words of it, so "must be in [1,
    /// 1000] mm" matches "in [1, 1000] mm").
    #[test]
    fn every_entry_matches_its_validator() {
        for case in CASES {
            let w = words(case, "nan");
            let flag = w[w.iter().position(|x| x == "nan").unwrap() - 1].clone();
            let what = accepted(&w[1], &flag).unwrap_or_else(|| panic!("{case}: no entry"));
            let cli = super::super::parse(&w).unwrap_or_else(|_| panic!("{case}: parse"));
            let e = super::super::run(cli).expect_err(case);
            let msg = super::super::error_line(&e, &w);
            let core = what.trim_start_matches("in ");
            assert!(
                msg.contains(core) || msg.contains(&what.replace(" and ", " ")),
                "{case}: {msg:?} does not state {what:?}"
            );
        }
    }

    /// A value that is not a number names the flag, the value and what the flag accepts.
    #[test]
    fn a_value_that_is_not_a_number_names_the_range() {
        for case in CASES {
            for bad in ["1,5", "0x10", "80mm"] {
                let w = words(case, bad);
                let flag = &w[w.iter().position(|x| x == bad).unwrap() - 1];
                let what = accepted(&w[1], flag).unwrap();
                let line = match super::super::parse(&w) {
                    Err(super::super::Parsed::Error(line)) => line,
                    _ => panic!("{case} {bad}: accepted"),
                };
                assert!(
                    line.contains(flag.as_str()) && line.contains(bad) && line.contains(what),
                    "{case} {bad}: {line}"
                );
                assert_eq!(line.lines().count(), 1, "{line}");
            }
        }
    }
}
