//! The app's side of "errors by cause": every typed key of the core and of the domain maps to
//! the flag a user types (or to none), a message names the flag only when the user gave it,
//! and each cause has its exit code.

use super::{
    CoreParam, DomainParam, InputError, WriteError, core_flag, domain_flag, error_line, exit_code,
    parse_pid, pid_part,
};
use pumpgrind::ParamKey;
use pumpgrind::error::{
    CatalogueField as C, CoreInputError, Dimension, GrindingField as G, Matrix, NumericalError,
    ScenarioField as S, SignalField as F, SignalName, SizingField as Z,
};

fn argv(words: &[&str]) -> Vec<String> {
    words.iter().map(|w| w.to_string()).collect()
}

/// Every core key, with the flag that sets it (by hand, from `pumpgrind --help`: the CLI has
/// no flag for a matrix, a loop part, an index, a tolerance or a signal's slope or sample).
#[test]
fn every_core_key_maps_to_its_flag() {
    let sig = |field| CoreParam::Signal {
        signal: SignalName::Named("disturbance"),
        field,
    };
    let cases: Vec<(CoreParam, Option<&str>)> = vec![
        (CoreParam::Kp, None),
        (CoreParam::Ki, None),
        (CoreParam::Kd, None),
        (CoreParam::Tf, None),
        (CoreParam::TargetSettle, Some("--target-settle")),
        (CoreParam::Overshoot, Some("--overshoot")),
        (CoreParam::PhaseMargin, Some("--phase-margin")),
        (CoreParam::GainMargin, Some("--gain-margin")),
        (CoreParam::SettleBand, Some("--settle-band")),
        (CoreParam::Plant, None),
        (CoreParam::Controller, None),
        (CoreParam::Feedback, None),
        (CoreParam::Points, Some("--points")),
        (sig(F::Amplitude), Some("--amplitude")),
        (sig(F::Delay), Some("--delay")),
        (sig(F::Slope), None),
        (sig(F::Period), Some("--period")),
        (sig(F::Width), Some("--width")),
        (sig(F::Sample(3)), None),
        (
            CoreParam::Signal {
                signal: SignalName::Input(0),
                field: F::Delay,
            },
            Some("--delay"),
        ),
        (CoreParam::Period, Some("--period")),
        (CoreParam::Width, Some("--width")),
        (CoreParam::Matrix(Matrix::A), None),
        (CoreParam::Matrix(Matrix::B), None),
        (CoreParam::Matrix(Matrix::C), None),
        (CoreParam::Matrix(Matrix::D), None),
        (CoreParam::Channel, None),
        (CoreParam::TransferFunction, None),
        (CoreParam::Input, None),
        (CoreParam::Inputs, None),
        (CoreParam::Output, Some("--output")),
        (CoreParam::Amplitude, Some("--amplitude")),
        (CoreParam::TFinal, Some("--t-final")),
        (CoreParam::Samples, Some("--samples")),
        (CoreParam::RelTol, None),
        (CoreParam::Degree, None),
        (CoreParam::OutputRange, None),
        (CoreParam::TrackingTime, None),
        (CoreParam::SamplePeriod, None),
        (CoreParam::InitialState, None),
        (CoreParam::State, None),
        (CoreParam::RecordedOutput, None),
    ];
    for (p, flag) in &cases {
        assert_eq!(core_flag(*p), *flag, "{p}");
    }
    // The PID gains are the four parts of --pid KP,KI,KD,TF.
    for (p, part) in [
        (CoreParam::Kp, "KP"),
        (CoreParam::Ki, "KI"),
        (CoreParam::Kd, "KD"),
        (CoreParam::Tf, "TF"),
    ] {
        assert_eq!(pid_part(p), Some(part));
    }
    assert_eq!(pid_part(CoreParam::Amplitude), None);
}

/// Every domain key, with the flag that sets it; params-file keys have none.
#[test]
fn every_domain_key_maps_to_its_flag() {
    // Every params-file key, plain or derived: set in a params file, not by a flag.
    // The ISO 6358 keys also have the flags of `valve`.
    let flag_of = |key| match key {
        ParamKey::SonicConductance => Some("--conductance"),
        ParamKey::CriticalPressureRatio => Some("--critical-ratio"),
        ParamKey::SubsonicIndex => Some("--subsonic-index"),
        _ => None,
    };
    let keys = ParamKey::ALL.iter().flat_map(|&key| {
        [
            (DomainParam::Scalar(key), flag_of(key)),
            (DomainParam::Derived { key, from: "x" }, None),
        ]
    });
    let cases: Vec<(DomainParam, Option<&str>)> = keys
        .chain([
            (DomainParam::Cylinder(Dimension::Bore), Some("--bore")),
            (DomainParam::Cylinder(Dimension::Rod), Some("--rod")),
            (DomainParam::Cylinder(Dimension::Stroke), Some("--stroke")),
            (DomainParam::Bores, None),
            (DomainParam::Strokes, None),
            (DomainParam::TableBore(0), None),
            (DomainParam::TableRod(0), None),
            (DomainParam::TableStroke(0), None),
            (DomainParam::Valve, None),
            (DomainParam::CylinderAndSet, None),
            (DomainParam::Scenario(S::Reference), Some("--reference")),
            (DomainParam::Scenario(S::TFinal), Some("--t-final")),
            (DomainParam::Scenario(S::Step), None),
            (DomainParam::Scenario(S::Band), None),
            (DomainParam::Scenario(S::Delay), Some("--delay")),
            (DomainParam::Grinding(G::Depth), Some("--depth-mm")),
            (DomainParam::Grinding(G::Feed), Some("--feed-m-min")),
            (DomainParam::Grinding(G::Speed), Some("--speed-m-min")),
            (DomainParam::Grinding(G::TangentialForce), None),
            (DomainParam::Grinding(G::Ratio), Some("--ratio")),
            (DomainParam::Load, Some("--load")),
            (DomainParam::Catalogue, None),
            (DomainParam::CatalogueEntry(2, C::NominalFlow), None),
            (DomainParam::CatalogueEntry(0, C::Name), None),
            (DomainParam::NominalFlow, Some("--nominal-flow")),
            (DomainParam::Sizing(Z::Force), Some("--force")),
            (DomainParam::Sizing(Z::LoadFactor), Some("--load-factor")),
            (DomainParam::Sizing(Z::CycleRate), Some("--cycles-per-min")),
            (DomainParam::Sizing(Z::Speed), Some("--speed-mm-s")),
        ])
        .collect();
    for (p, flag) in &cases {
        assert_eq!(domain_flag(*p), *flag, "{p}");
    }
}

/// Every flag of the mapping is a flag of the CLI (a typo would silently never rename).
#[test]
fn mapped_flags_exist() {
    let cmd = <super::cli::Cli as clap::CommandFactory>::command();
    let mut longs: Vec<String> = Vec::new();
    for sub in cmd.get_subcommands() {
        for a in sub.get_arguments() {
            if let Some(l) = a.get_long() {
                longs.push(format!("--{l}"));
            }
        }
    }
    let flags = [
        "--target-settle",
        "--overshoot",
        "--phase-margin",
        "--gain-margin",
        "--settle-band",
        "--points",
        "--period",
        "--width",
        "--amplitude",
        "--delay",
        "--output",
        "--t-final",
        "--samples",
        "--bore",
        "--rod",
        "--stroke",
        "--reference",
        "--depth-mm",
        "--feed-m-min",
        "--speed-m-min",
        "--ratio",
        "--pid",
        "--conductance",
        "--critical-ratio",
        "--subsonic-index",
        "--nominal-flow",
        "--valve-model",
        "--force",
        "--load-factor",
        "--cycles-per-min",
        "--speed-mm-s",
        "--catalogue",
    ];
    for f in flags {
        assert!(longs.iter().any(|l| l == f), "{f} is not a flag");
    }
}

/// `size`: a sizing input is named by its flag when given; the force derived from the
/// grinding conditions by what it is; without either, by its key.
#[test]
fn size_names_the_force_by_where_it_came_from() {
    let force = || -> anyhow::Error {
        pumpgrind::Error::invalid(DomainParam::Sizing(Z::Force), "5000", "too large").into()
    };
    assert_eq!(
        error_line(&force(), &argv(&["pumpgrind", "size", "--force", "5kN"])),
        "--force = 5000: too large"
    );
    assert_eq!(
        error_line(&force(), &argv(&["pumpgrind", "size", "--depth-mm", "3"])),
        "the Eq. 1 force F_n = ratio·F_t = 5000: too large"
    );
    assert_eq!(
        error_line(&force(), &argv(&["pumpgrind", "tune"])),
        "parameter `required force (N)` = 5000: too large"
    );
    let lf: anyhow::Error =
        pumpgrind::Error::invalid(DomainParam::Sizing(Z::LoadFactor), "2", "(0, 1]").into();
    assert_eq!(
        error_line(&lf, &argv(&["pumpgrind", "size", "--load-factor", "2"])),
        "--load-factor = 2: (0, 1]"
    );
    assert_eq!(exit_code(&lf), 2);
}

/// A refused parameter is named by its flag when the user gave it, by its key otherwise,
/// and a derived quantity by what it is.
#[test]
fn messages_name_the_flag_the_user_gave() {
    let band = || -> anyhow::Error {
        pumpgrind::Error::from(ctrlkit::Error::invalid(
            CoreParam::SettleBand,
            0.7,
            "must be in (0, 0.5)",
        ))
        .into()
    };
    assert_eq!(
        error_line(
            &band(),
            &argv(&["pumpgrind", "step", "--settle-band", "70%"])
        ),
        "--settle-band = 0.7: must be in (0, 0.5)"
    );
    assert_eq!(
        error_line(&band(), &argv(&["pumpgrind", "step", "--settle-band=70%"])),
        "--settle-band = 0.7: must be in (0, 0.5)"
    );
    assert_eq!(
        error_line(&band(), &argv(&["pumpgrind", "step"])),
        "parameter `settle_band` = 0.7: must be in (0, 0.5)"
    );
    // A core error that reached the app without the domain, under a context.
    let e = anyhow::Error::from(ctrlkit::Error::invalid(CoreParam::Tf, -1, "must be >= 0"))
        .context("loop 1");
    assert_eq!(
        error_line(&e, &argv(&["pumpgrind", "disturb", "--pid", "1,0,0,-1"])),
        "loop 1: --pid TF = -1: must be >= 0"
    );
    let step: anyhow::Error =
        pumpgrind::Error::invalid(DomainParam::Scenario(S::Step), 0.0, "must be > 0").into();
    assert_eq!(
        error_line(&step, &argv(&["pumpgrind", "disturb"])),
        "the sample step that --t-final and the pulse width imply = 0: must be > 0"
    );
    assert_eq!(
        error_line(&step, &argv(&["pumpgrind", "tune"])),
        "parameter `step` = 0: must be > 0"
    );
    // The rod names the bore too, both by flag; 80·√0.99 = 79.59899 mm, cut to 4 decimals.
    let rod: anyhow::Error = pumpgrind::Cylinder::from_mm(80.0, 90.0, 100.0)
        .unwrap_err()
        .into();
    assert_eq!(
        error_line(
            &rod,
            &argv(&[
                "pumpgrind",
                "tf",
                "--bore",
                "80",
                "--rod",
                "90",
                "--stroke",
                "100"
            ])
        ),
        "--rod = 90: out of range: must be in [0.1, 79.5989] mm, smaller than the bore --bore = 80 mm (the rod chamber keeps at least 1 % of the piston area)"
    );
}

#[test]
fn pid_errors_name_the_part_of_pid() {
    let e = parse_pid("1,0,1,0").unwrap_err();
    assert_eq!(
        e.0,
        "--pid TF = 0: the derivative filter time constant must be > 0 when kd ≠ 0"
    );
    assert_eq!(
        parse_pid("1,0,0,-2").unwrap_err().0,
        "--pid TF = -2: must be >= 0"
    );
}

/// Bad input is 2; a numerical failure, a failed write and any other I/O failure are 1.
#[test]
fn exit_codes_follow_the_cause() {
    let code = |e: anyhow::Error| exit_code(&e);
    assert_eq!(code(InputError("x".into()).into()), 2);
    assert_eq!(
        code(anyhow::Error::from(InputError("x".into())).context("c")),
        2
    );
    assert_eq!(code(WriteError("--csv -: cannot write".into()).into()), 1);
    assert_eq!(code(std::io::Error::other("disk").into()), 1);
    let bad = ctrlkit::Error::invalid(CoreParam::Points, 1, "x");
    assert_eq!(code(bad.clone().into()), 2);
    assert_eq!(code(pumpgrind::Error::from(bad).into()), 2);
    assert_eq!(
        code(ctrlkit::Error::from(CoreInputError::ZeroDenominator).into()),
        2
    );
    let domain = pumpgrind::Error::invalid(DomainParam::Valve, "b0 = 0", "x");
    assert_eq!(code(domain.into()), 2);
    for n in [
        NumericalError::RootsDidNotConverge { degree: 4 },
        NumericalError::RealisationOverflow { tf: "1/s".into() },
        NumericalError::LoopRealisationOverflow,
        NumericalError::Unresolved { what: "x".into() },
    ] {
        assert_eq!(code(ctrlkit::Error::from(n.clone()).into()), 1);
        assert_eq!(code(pumpgrind::Error::from(n).into()), 1);
    }
    assert_eq!(code(anyhow::anyhow!("internal")), 1);
}

/// The ISO 6358 parameters are named by the flag of `valve` when given, by key otherwise;
/// a catalogue entry by its place in the file.
#[test]
fn iso_parameters_name_flag_or_key() {
    let b = || -> anyhow::Error {
        let mut set = pumpgrind::ParamSet::defaults();
        set.set(
            "critical_pressure_ratio",
            Some(1.0),
            pumpgrind::pneumatic::params::Origin::Default,
        )
        .unwrap_err()
        .into()
    };
    assert_eq!(
        error_line(
            &b(),
            &argv(&["pumpgrind", "valve", "--critical-ratio", "1"])
        ),
        "--critical-ratio = 1: out of range: must be in (0, 1)"
    );
    assert_eq!(
        error_line(&b(), &argv(&["pumpgrind", "tf", "--params", "p.json"])),
        "parameter `critical_pressure_ratio` = 1: out of range: must be in (0, 1)"
    );
    assert_eq!(exit_code(&b()), 2);
    let e: anyhow::Error = pumpgrind::pneumatic::catalogue::parse("[1]")
        .unwrap_err()
        .into();
    assert_eq!(exit_code(&e), 2);
    assert!(
        error_line(&e, &argv(&["pumpgrind", "size"])).starts_with("parameter `valve catalogue`")
    );
}
