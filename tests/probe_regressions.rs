//! Regressions of the issue-9 re-probe with new values of its classes (2 output files, 3
//! numerical extremes, 4 disturbance truth, 5 messages): one test per fixed finding, each
//! failing without its fix. The library is called in-process where it can be; the CLI cases
//! are refused before any work (one short process each).

use assert_cmd::Command;
use pumpgrind::disturbance::Scenario;
use pumpgrind::pneumatic::loops::Contact;
use pumpgrind::stability::Verdict;
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::fig19::fig19;
use pumpgrind::study::frequency::frequency_response;
use pumpgrind::study::hurwitz::{HurwitzStudy, Subject, hurwitz};
use pumpgrind::{Cylinder, Params, Tf, Variant};

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

/// Exit code 2, one line on stderr containing every needle, nothing on stdout.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let out = pumpgrind().args(args).assert().code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    for n in needles {
        assert!(stderr.contains(n), "stderr {stderr:?} lacks {n:?}");
    }
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(out.get_output().stdout.is_empty());
    stderr
}

/// 1e308/(1e308·s + 1e308) = 1/(s + 1): closing it with unity feedback sums den + num to
/// 2e308 (beyond f64). Before the fix `hurwitz --num 1e308 --den "1e308 1e308"` was refused
/// with "polynomial coefficient of s^0 (inf)", a value the user never wrote. The closed loop
/// is 1/(s + 2): stable, step error 1/(1 + K_p) = 1/2.
#[test]
fn open_loop_whose_closing_sum_overflows_is_closed_exactly() {
    let g = Tf::from_descending(&[1e308], &[1e308, 1e308]).unwrap();
    let HurwitzStudy::One(c) = hurwitz(Subject::OpenLoop(&g), 1.0).unwrap() else {
        panic!("one case")
    };
    assert_eq!(c.stability.verdict, Verdict::Stable);
    let chi = c.stability.characteristic.descending();
    // A positive multiple of s + 2.
    assert!((chi[1] / chi[0] - 2.0).abs() < 1e-12, "{chi:?}");
    let e = c.steady_state.as_ref().unwrap().step.unwrap();
    assert!((e - 0.5).abs() < 1e-12, "e_ss = {e}");
    // bode's closed-loop verdict goes the same way.
    let fr = frequency_response(&g, 20, None).unwrap();
    assert_eq!(fr.closed_loop, "stable");
    // A loop that does not overflow is closed unscaled (the label carries no note).
    let small = Tf::from_descending(&[1.0], &[1.0, 1.0]).unwrap();
    let HurwitzStudy::One(c) = hurwitz(Subject::OpenLoop(&small), 1.0).unwrap() else {
        panic!("one case")
    };
    assert_eq!(c.stability.characteristic.descending(), vec![1.0, 2.0]);
    assert!(!c.label.contains("divided"), "{}", c.label);
}

/// `disturb --delay 150s --t-final 150.2s` reported a recovery of 0.199 s (the time to the
/// horizon) for a pulse whose error was still outside the band at t_final. A horizon that
/// cuts the last pulse's period before it recovered is refused with the horizons that work;
/// a whole period, or a cut period in which the loop has recovered, is answered.
#[test]
fn disturb_horizon_cutting_an_unrecovered_pulse_is_refused() {
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let p = CylinderPlant::build(&Params::defaults().unwrap(), c, Variant::Paper).unwrap();
    let at = |delay: f64, t_final: f64| Scenario {
        delay,
        t_final,
        ..Scenario::default()
    };
    let e = fig19(&p, Contact::SpringDamper, None, &at(150.0, 150.5))
        .unwrap_err()
        .to_string();
    for n in ["recovery is not known", "at least 170 s", "pulse at 150 s"] {
        assert!(e.contains(n), "{e}");
    }
    // The whole period after the pulse: every recovery is inside the horizon.
    let ok = fig19(&p, Contact::SpringDamper, None, &at(150.0, 170.0)).unwrap();
    for case in ok.cases.iter().filter(|c| c.disturbed) {
        let r = case.outcome.recovery_times[0].unwrap();
        assert!(150.0 + r < 170.0 - 1e-3, "recovery {r} s");
    }
}

/// `--pid 1e308,1e308,1e308,1`: finite gains whose C(s) overflows (Kp·Tf + Kd = inf) were
/// refused as "polynomial coefficient 1 is inf"; the error names --pid now (every command
/// that takes it parses it the same way: bode, disturb, simulate).
#[test]
fn pid_whose_transfer_function_overflows_names_pid() {
    refused(
        &[
            "bode",
            "--num",
            "1",
            "--den",
            "1 2 1",
            "--pid",
            "1e308,1e308,1e308,1",
        ],
        &["--pid 1e308,1e308,1e308,1", "leaves the f64 range"],
    );
}

/// `bode --num 1e10 --den "1 1" --pid 1e300,0,0,0`: C·L overflows; it said "polynomial
/// coefficient 0 is inf".
#[test]
fn pid_times_loop_overflow_names_pid_and_num() {
    let e = refused(
        &[
            "bode",
            "--num",
            "1e10",
            "--den",
            "1 1",
            "--pid",
            "1e300,0,0,0",
        ],
        &["--pid 1e300,0,0,0 with --num/--den", "f64 range"],
    );
    assert!(!e.contains("polynomial coefficient"), "{e}");
}

/// `report --out -` wrote a folder named `-` (the class of "--csv - writes a file named -").
#[test]
fn report_out_dash_is_refused_before_work() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-probe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = pumpgrind()
        .current_dir(&dir)
        .args(["report", "--out", "-"])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        stderr.contains("--out -") && stderr.contains("folder"),
        "{stderr}"
    );
    assert!(!dir.join("-").exists(), "a folder named - was created");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bode --points 1e9` said "\"1e9\" is not a whole number"; it is one, out of range.
#[test]
fn points_in_exponent_form_get_the_range() {
    refused(
        &["bode", "--num", "1", "--den", "1 1", "--points", "1e9"],
        &["--points = 1000000000", "[2, 100000]"],
    );
}

/// `hurwitz --poly "1,,2"` was read as s + 2 (the empty field dropped).
#[test]
fn empty_coefficient_between_commas_is_refused() {
    refused(
        &["hurwitz", "--poly", "1,,2"],
        &["--poly", "missing between commas"],
    );
}

/// `step --num "1 1" --den "1 1e-3 1e6"` (ζ = 5e-7, stable) printed "does not settle"; its
/// metrics are not resolved, but it settles.
#[test]
fn unresolved_stable_step_is_not_called_unsettled() {
    let out = pumpgrind()
        .args(["step", "--num", "1 1", "--den", "1 1e-3 1e6"])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(!text.contains("does not settle"), "{text}");
    if text.contains("no metrics") {
        assert!(text.contains("stable: it settles"), "{text}");
    }
}

/// `tune --step-amplitude 1e300` (m, in a 100 mm stroke) printed "met (exceeds ±5 V)" with a
/// peak voltage of 9e300 V; `-1mm` was "invalid float literal". A position step takes a unit
/// and must stay inside the stroke.
#[test]
fn tune_step_amplitude_stays_inside_the_stroke() {
    refused(
        &[
            "tune",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--step-amplitude",
            "1e300",
        ],
        &["--step-amplitude = 1e300", "|step| < L/2 = 50 mm"],
    );
    refused(
        &["tune", "--all", "--step-amplitude", "20mm"],
        &["--step-amplitude = 20mm", "L/2 = 12.5 mm"],
    );
}

/// `valve --nominal-flow 1e7` (inside the flag's documented range) was refused as
/// "parameter `sonic_conductance_m3_per_s_pa` = 0.00033210865991686514": a key the user did
/// not give, in 19 digits. It names --nominal-flow and the flows that fit C's range.
#[test]
fn nominal_flow_outside_conductance_range_names_the_flag() {
    let e = refused(
        &["valve", "--nominal-flow", "1e7"],
        &[
            "--nominal-flow = 1e7",
            "accepted: [0.003014, 3.008e6] l/min",
        ],
    );
    assert!(!e.contains("sonic_conductance"), "{e}");
    refused(
        &["valve", "--nominal-flow", "0.001"],
        &["--nominal-flow = 0.001", "[1e-13, 0.0001]"],
    );
}

/// `disturb --at input --amplitude 50 --reference 373`: the PID case's error never came back
/// into the band before the next pulse, printed as a recovery of "19.999 s".
#[test]
fn disturb_pulse_not_recovered_within_its_period_is_said() {
    let out = pumpgrind()
        .args([
            "disturb",
            "--at",
            "input",
            "--amplitude",
            "50",
            "--reference",
            "373",
        ])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        text.contains("not back in the band before the next pulse (> 19.999 s)"),
        "{text}"
    );
    assert!(!text.contains(", 19.999 s"), "{text}");
}

/// `disturb --pid 1e-3,0,0,0` (settles in 304 s, beyond the default 200 s horizon) said
/// "parameter `t_final` = 200 s": a key the user never wrote.
#[test]
fn disturb_default_horizon_is_named_as_the_default_flag() {
    let e = refused(
        &["disturb", "--pid", "1e-3,0,0,0"],
        &["the default --t-final = 200 s", "304.4"],
    );
    assert!(!e.contains("parameter `t_final`"), "{e}");
}

/// `hurwitz --poly` of degree 2000 (2001 ones) ran for more than a minute (`step` and `bode`
/// with such a `--den` too): the degree is capped, and the cap is said.
#[test]
fn polynomial_degree_is_bounded() {
    let ones = vec!["1"; 2001].join(" ");
    refused(
        &["hurwitz", "--poly", &ones],
        &["--poly: degree 2000 is above 200"],
    );
    refused(
        &["bode", "--num", "1", "--den", &ones],
        &["--den: degree 2000 is above 200"],
    );
}

/// `tf --bore 63 --stroke 150 --params cyl.json` (a params file whose cylinder table is
/// D = 63/d = 20, L = 150) called it "a Table 2 cylinder".
#[test]
fn a_params_file_cylinder_is_not_labelled_table_2() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-probe-cyl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("cyl.json");
    std::fs::write(
        &file,
        r#"{"cylinders": {"bores": [{"bore_mm": 63, "rod_mm": 20}], "strokes_mm": [150]}}"#,
    )
    .unwrap();
    let out = pumpgrind()
        .args(["tf", "--bore", "63", "--stroke", "150", "--params"])
        .arg(&file)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(!text.contains("Table 2 cylinder"), "{text}");
    assert!(text.contains("a cylinder of the table of"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `size --depth-mm 10 --feed-m-min 100 --speed-m-min 10000` printed the Eq. 1 force as
/// "9.225883353152608e6".
#[test]
fn derived_sizing_force_is_readable() {
    let e = refused(
        &[
            "size",
            "--depth-mm",
            "10",
            "--feed-m-min",
            "100",
            "--speed-m-min",
            "10000",
        ],
        &["F_n = ratio·F_t = 9.225883e6", "accepted: (0, 3015.91] N"],
    );
    assert!(!e.contains("9.225883353"), "{e}");
}

/// A profile row outside the stroke was the one profile error without the file's name
/// ("--profile: setpoint 1e308 mm (data row 2) …"; every other starts "--profile FILE:").
#[test]
fn profile_stroke_error_names_the_file() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-probe-prof-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("far.csv");
    std::fs::write(&file, "time,setpoint\n0,1\n2,1e308\n").unwrap();
    let shown = file.display().to_string();
    refused(
        &[
            "simulate",
            "--no-sweep",
            "--model",
            "linear",
            "--profile",
            &shown,
        ],
        &[&format!("--profile {shown}: data row 2"), "L/2 = 50 mm"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `simulate --step 1mm --no-sweep --t-final 1e6s` ran for 12 s (release; over a minute in
/// debug) and then failed at the solver's step limit with a dump of the state. The horizon
/// is bounded (the nonlinear solver's time grows with it): refused before any
/// work, naming the flag and the range; the default horizon stays inside it.
#[test]
fn nonlinear_horizon_beyond_its_bound_is_refused_before_work() {
    refused(
        &[
            "simulate",
            "--step",
            "1mm",
            "--no-sweep",
            "--t-final",
            "1e6s",
        ],
        &["--t-final = 1e6 s", "[1e-6, 1000] s"],
    );
    refused(
        &[
            "simulate",
            "--step",
            "1mm",
            "--no-sweep",
            "--t-final",
            "1001s",
        ],
        &["--t-final = 1001 s", "[1e-6, 1000] s"],
    );
}

/// `--amplitude 1e-400` (a literal f64 rounds to 0) was refused as "--amplitude = 0", a
/// value the user never wrote; `size --force 1e-400` likewise. The literal is refused as
/// written, saying it underflows (or overflows, for 1e400).
#[test]
fn literals_beyond_f64_are_refused_as_written() {
    refused(
        &[
            "step",
            "--bore",
            "50",
            "--stroke",
            "100",
            "--amplitude",
            "1e-400",
        ],
        &["--amplitude", "1e-400", "read as 0"],
    );
    refused(
        &["bode", "--bore", "50", "--stroke", "1e400"],
        &["--stroke", "1e400", "beyond the largest f64"],
    );
    refused(&["size", "--force", "1e-400"], &["--force", "1e-400"]);
}
