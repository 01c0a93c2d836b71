//! Property tests of the input layer, in-process: generated argument vectors go through the
//! real parser ([`super::parse`], clap's `try_parse_from`) and the validators the commands
//! call (cylinder, polynomial, duration, fraction, PID, Eq. 1 and the plant's coefficient
//! guard), and generated params files through [`params_file::load_bytes`] — without the
//! heavy computation (no simulation, tuning or report). Nothing may panic, and every
//! rejection must be a bad-input error (exit code 2) with a one-line message.
//!
//! The values are nasty on purpose: empty, huge, tiny, negative, NaN, inf, hex, non-ASCII
//! digits, a byte-order mark, duplicate keys, wrong types, units that do not match.

use clap::CommandFactory;
use proptest::prelude::*;
use proptest::sample::select;
use pumpgrind::grinding::{Conditions, setpoint};
use pumpgrind::{ParamSet, Plant};

use super::cli::{Cli, Command, CylinderArgs, ModelArgs};
use super::{
    InputError, Parsed, cylinder, cylinder_mm, error_line, exit_code, operating, params_file,
    parse, parse_pid, plant_params, polyarg, units, variant,
};

/// Cases per property; two properties, so 2 × 50,000 = 100,000 inputs in all.
const CASES: u32 = 50_000;

/// Words a user might type as a value.
const VALUES: &[&str] = &[
    "",
    " ",
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "25",
    "80",
    "100",
    "500",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e400",
    "-1e400",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "NaN",
    "-nan",
    "0x10",
    "1_000",
    "١٢٣",
    "８０",
    "80mm",
    "1e-10",
    "0.02",
    "1.5",
    "30",
    "4",
    "2s",
    "-2s",
    "0s",
    "500ms",
    "1.5min",
    "1e-200s",
    "1e300h",
    "NaN s",
    "2%",
    "-5%",
    "200%",
    "%",
    "6dB",
    "-6dB",
    "1 2 3",
    "1,2,3",
    "1 0 1",
    "0 1",
    "0",
    "1e308 1 1e-308",
    "1e-300 1 1e300",
    "1 NaN",
    "1,0,0,0",
    "-1,0,0,0",
    "1,0,0.1,0",
    "1,0,0.1,-1",
    "1e308,1e308,1e308,1e308",
    "NaN,0,0,0",
    "1,2",
    ",,,",
    "--stroke",
    "--bore",
    "--json",
    "-",
    "--",
    "\u{feff}1",
    "1\u{0}",
    "position",
    "force",
    "paper",
    "corrected",
    "373N",
    "0.4kN",
    "-1N",
    "p",
    "pi",
    "pd",
    "pid",
    "input",
    "output",
    "y",
    "é",
    "🙂",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999",
];

/// A value: one of [`VALUES`], or a generated number in one of Rust's formats.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => select(VALUES).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|x| format!("{x}")),
        1 => any::<f64>().prop_map(|x| format!("{x:e}")),
        1 => (-2000.0..2000.0f64).prop_map(|x| format!("{x}")),
        1 => any::<i64>().prop_map(|x| x.to_string()),
    ]
}

/// The long flags of each subcommand and whether each takes a value.
fn flags() -> Vec<(String, Vec<(String, bool)>)> {
    Cli::command()
        .get_subcommands()
        .map(|s| {
            let f = s
                .get_arguments()
                .filter_map(|a| {
                    let long = a.get_long()?;
                    // `--params FILE` would read a file: params files have their own property.
                    (long != "params" && long != "out" && long != "plot" && long != "csv")
                        .then(|| (format!("--{long}"), a.get_action().takes_values()))
                })
                .collect();
            (s.get_name().to_string(), f)
        })
        .collect()
}

/// An argument vector: a subcommand (sometimes a wrong one), up to seven flags of it with
/// values, sometimes a stray word.
fn argv() -> impl Strategy<Value = (usize, Vec<(usize, String, u8)>, Option<String>)> {
    (
        0..12usize,
        prop::collection::vec((any::<usize>(), value(), 0..10u8), 0..7),
        prop::option::weighted(0.05, value()),
    )
}

fn build_argv(
    table: &[(String, Vec<(String, bool)>)],
    (sub, flags, stray): (usize, Vec<(usize, String, u8)>, Option<String>),
) -> Vec<String> {
    let mut argv = vec!["pumpgrind".to_string()];
    let Some((name, list)) = table.get(sub) else {
        argv.push("frobnicate".into());
        return argv;
    };
    argv.push(name.clone());
    for (i, v, form) in flags {
        let (flag, takes) = &list[i % list.len()];
        match (takes, form) {
            (false, _) => argv.push(flag.clone()),
            // `--flag=value`, or the value missing.
            (true, 0) => argv.push(format!("{flag}={v}")),
            (true, 1) => argv.push(flag.clone()),
            (true, _) => {
                argv.push(flag.clone());
                argv.push(v);
            }
        }
    }
    if let Some(s) = stray {
        argv.push(s);
    }
    argv
}

/// The checks each command makes on its inputs before computing, through the same functions.
fn validate(cli: &Cli) -> anyhow::Result<()> {
    let set = ParamSet::defaults();
    let params = set.resolve()?;
    let plant = |cyl: &CylinderArgs, m: &ModelArgs| -> anyhow::Result<()> {
        let op = operating(&m.operating)?;
        if let Some(c) = cylinder(cyl, &set)? {
            Plant::build(&plant_params(&set, &params, &c, op)?, c, variant(m.variant))?;
        }
        Ok(())
    };
    let dur = |flag: &str, t: &str| units::duration(flag, t).map_err(InputError);
    let frac = |flag: &str, t: &str| units::fraction(flag, t).map_err(InputError);
    match &cli.command {
        Command::Params(_) => {}
        Command::Linearize(a) => {
            let op = operating(&a.operating)?;
            if let Some(c) = cylinder(&a.cyl, &set)? {
                plant_params(&set, &params, &c, op)?;
            }
        }
        Command::Tf(a) => plant(&a.cyl, &a.model)?,
        Command::Force(a) => {
            let c = Conditions {
                depth_mm: a.depth_mm,
                feed_m_min: a.feed_m_min,
                speed_m_min: a.speed_m_min,
            };
            let s = setpoint(&c, a.ratio)?;
            assert!(s.tangential_n.is_finite() && s.normal_n.1.is_finite());
        }
        Command::Hurwitz(a) => {
            plant(&a.cyl, &a.model)?;
            if let Some(p) = &a.poly {
                polyarg::parse("--poly", p, false)?;
            }
            if let (Some(n), Some(d)) = (&a.num, &a.den) {
                polyarg::transfer_function(n, d)?;
            }
        }
        Command::Step(a) => {
            frac("--settle-band", &a.settle_band)?;
            if let Some(t) = &a.t_final {
                dur("--t-final", t)?;
            }
            plant(&a.cyl, &a.model)?;
            if let (Some(n), Some(d)) = (&a.num, &a.den) {
                polyarg::transfer_function(n, d)?;
            }
        }
        Command::Bode(a) => {
            if let Some(p) = &a.pid {
                parse_pid(p)?;
            }
            plant(&a.cyl, &a.model)?;
            if let (Some(n), Some(d)) = (&a.num, &a.den) {
                polyarg::transfer_function(n, d)?;
            }
        }
        Command::Tune(a) => {
            dur("--target-settle", &a.target_settle)?;
            frac("--overshoot", &a.overshoot)?;
            frac("--settle-band", &a.settle_band)?;
            plant(&a.cyl, &a.model)?;
        }
        Command::Disturb(a) => validate_disturb(a, &set)?,
        Command::Report(a) => {
            dur("--target-settle", &a.target_settle)?;
        }
        Command::Simulate(a) => super::check_simulate(a, &set)?,
        Command::Valve(a) => super::check_valve(a)?,
        Command::Size(a) => super::check_size(a, &set)?,
    }
    Ok(())
}

/// [`validate`] of `disturb`: the cylinder at its operating point, the PID, the scenario's
/// durations and width.
fn validate_disturb(a: &super::cli::DisturbArgs, set: &ParamSet) -> anyhow::Result<()> {
    if let Some(c) = cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, set)? {
        let op = operating(&a.model.operating)?;
        let p = plant_params(set, &set.resolve()?, &c, op)?;
        Plant::build(&p, c, variant(a.model.variant))?;
    }
    if let Some(p) = &a.pid {
        parse_pid(p)?;
    }
    units::duration("--period", &a.period).map_err(InputError)?;
    units::start_time("--delay", &a.delay).map_err(InputError)?;
    if let Some(t) = &a.t_final {
        units::duration("--t-final", t).map_err(InputError)?;
    }
    units::fraction("--width", &a.width).map_err(InputError)?;
    Ok(())
}

/// A message the user sees: one line, not empty, no digit run of a hundred digits.
fn assert_one_line(msg: &str, input: &dyn std::fmt::Debug) {
    assert!(!msg.trim().is_empty(), "empty message for {input:?}");
    assert!(
        !msg.contains('\n') && !msg.contains('\r'),
        "multi-line message {msg:?} for {input:?}"
    );
    let mut run = 0;
    let long = msg.chars().any(|c| {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        run > 90
    });
    assert!(!long, "unreadable number in {msg:?} for {input:?}");
}

#[test]
fn argument_vectors_are_answered_or_refused_in_one_line() {
    let table = flags();
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    runner
        .run(&argv(), |raw| {
            let argv = build_argv(&table, raw);
            match parse(&argv) {
                Err(Parsed::Help(_)) => {}
                Err(Parsed::Error(line)) => assert_one_line(&line, &argv),
                Ok(cli) => {
                    if let Err(e) = validate(&cli) {
                        assert_eq!(
                            exit_code(&e),
                            2,
                            "not a bad-input error: {e:#} for {argv:?}"
                        );
                        assert_one_line(&error_line(&e, &argv), &argv);
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}

/// Keys a params file might hold: valid ones, near misses, nested and odd ones.
const KEYS: &[&str] = &[
    "gas_constant_j_per_kg_k",
    "isentropic_index",
    "temperature_k",
    "supply_pressure_mpa",
    "atmospheric_pressure_mpa",
    "balance_pressure_drop_mpa",
    "rodless_pressure_mpa",
    "rod_pressure_mpa",
    "load_mass_kg",
    "flow_coefficient",
    "spool_diameter_mm",
    "valve_gain_m_per_v",
    "viscous_damping_n_s_per_m",
    "friction_n",
    "valve_voltage_limit_v",
    "about",
    "suply_pressure_mpa",
    "Load_Mass_KG",
    "bore",
    "",
    "ключ",
    "\u{feff}load_mass_kg",
];

/// JSON values: numbers of every size, the non-JSON NaN/Infinity/hex, wrong types.
const JSON_VALUES: &[&str] = &[
    "0",
    "-0",
    "1",
    "-5",
    "0.7",
    "0.68",
    "0.12",
    "1.4",
    "5",
    "20",
    "1e6",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e400",
    "NaN",
    "Infinity",
    "-Infinity",
    "0x10",
    "null",
    "true",
    "\"0.7\"",
    "\"high\"",
    "\"\"",
    "[]",
    "[1, 2]",
    "{}",
    "{\"value\": 0.7}",
    "{\"value\": 0.7, \"unit\": \"MPa\"}",
    "{\"value\": 0.7, \"unit\": \"bar\"}",
    "{\"value\": 300, \"unit\": \"K\"}",
    "{\"value\": 5, \"unit\": \"kg\", \"unit\": \"kg\"}",
    "{\"value\": null}",
    "{\"unit\": \"kg\"}",
    "{\"value\": 1, \"unit\": 7}",
    "{\"value\": 1, \"colour\": \"red\"}",
    "{\"value\": \"1\"}",
    "99999999999999999999999999999999999999",
];

/// A `cylinders` section, valid or not.
const CYLINDERS: &[&str] = &[
    "{\"bores\": [{\"bore_mm\": 80, \"rod_mm\": 25}], \"strokes_mm\": [100]}",
    "{\"bores\": [{\"bore_mm\": 80, \"rod_mm\": 25}, {\"bore_mm\": 80, \"rod_mm\": 25}]}",
    "{\"bores\": [{\"bore_mm\": 80, \"rod_mm\": 25}, {\"bore_mm\": 80, \"rod_mm\": 20}]}",
    "{\"bores\": [{\"bore_mm\": 1e308, \"rod_mm\": 25}]}",
    "{\"bores\": [{\"bore_mm\": 50, \"rod_mm\": 1e-10}]}",
    "{\"bores\": [{\"bore_mm\": 50, \"rod_mm\": 50}]}",
    "{\"bores\": [{\"bore_mm\": 50}]}",
    "{\"bores\": [{\"bore_mm\": 50, \"rod_mm\": 20, \"stroke\": 3}]}",
    "{\"bores\": [50, 20]}",
    "{\"bores\": []}",
    "{\"bores\": {}}",
    "{\"strokes_mm\": [100, 100, 50]}",
    "{\"strokes_mm\": [0]}",
    "{\"strokes_mm\": [1e400]}",
    "{\"strokes_mm\": [\"100\"]}",
    "{\"strokes_mm\": []}",
    "{\"strokes_mm\": [null]}",
    "{\"diameters\": []}",
    "[]",
    "null",
];

/// A params file: a JSON object of generated entries (some under "parameters", some at the
/// top level), sometimes with a BOM, sometimes cut short, sometimes raw bytes.
fn params_file() -> impl Strategy<Value = Vec<u8>> {
    let entry = (select(KEYS), select(JSON_VALUES), any::<bool>());
    let doc = (
        prop::collection::vec(entry, 0..6),
        prop::option::weighted(0.3, select(CYLINDERS)),
        any::<bool>(),
        0..20u8,
    )
        .prop_map(|(entries, cyl, bom, cut)| {
            let mut top = Vec::new();
            let mut nested = Vec::new();
            for (k, v, under) in entries {
                let item = format!("{}: {v}", serde_json::to_string(k).unwrap());
                if under {
                    nested.push(item)
                } else {
                    top.push(item)
                }
            }
            if !nested.is_empty() {
                top.push(format!("\"parameters\": {{{}}}", nested.join(", ")));
            }
            if let Some(c) = cyl {
                top.push(format!("\"cylinders\": {c}"));
            }
            let mut text = format!("{{{}}}", top.join(", "));
            if bom {
                text.insert(0, '\u{feff}');
            }
            let mut bytes = text.into_bytes();
            // Now and then the file is cut short (an editor crash, a partial copy).
            if cut == 0 && !bytes.is_empty() {
                bytes.truncate(bytes.len() / 2);
            }
            bytes
        });
    prop_oneof![
        20 => doc,
        1 => prop::collection::vec(any::<u8>(), 0..40),
        1 => select(&["", "[1, 2]", "null", "7", "\"x\"", "{", "\u{feff}", "{}{}"][..])
            .prop_map(|s| s.as_bytes().to_vec()),
    ]
}

#[test]
fn params_files_are_loaded_or_refused_in_one_line() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    runner
        .run(&params_file(), |bytes| {
            match params_file::load_bytes("p.json", &bytes) {
                Err(msg) => {
                    // The app prints `error: p.json{msg}`: one line starting with the name.
                    assert!(msg.starts_with(':'), "{msg:?}");
                    assert_one_line(&msg, &String::from_utf8_lossy(&bytes));
                }
                Ok((set, params)) => {
                    // An accepted file gives a valid set: the plant of its first cylinder
                    // builds (coefficients finite) or is refused as bad input.
                    assert!(params.ps() > params.p10() && params.p10() > params.p20());
                    let c = pumpgrind::pneumatic::table2(&set).unwrap()[0];
                    if let Err(e) = Plant::build(&params, c, pumpgrind::Variant::Paper) {
                        assert!(e.is_bad_input(), "{e}");
                        assert_one_line(&e.to_string(), &String::from_utf8_lossy(&bytes));
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}
