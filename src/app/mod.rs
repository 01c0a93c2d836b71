//! The only code that touches files, the terminal and JSON. Each subcommand lives in its own
//! module and turns core results into text or JSON.

mod accepted;
mod cli;
mod cmd_bode;
mod cmd_disturb;
mod cmd_force;
mod cmd_hurwitz;
mod cmd_linearize;
mod cmd_params;
mod cmd_simulate;
mod cmd_size;
#[cfg(test)]
use cmd_size::check as check_size;
// The input property tests check `simulate`'s flags without running it.
#[cfg(test)]
use cmd_simulate::check as check_simulate;
mod cmd_step;
mod cmd_tf;
mod cmd_tune;
mod cmd_valve;
#[cfg(test)]
use cmd_valve::check as check_valve;
#[cfg(test)]
mod error_tests;
mod fmt;
mod input;
#[cfg(test)]
mod input_props;
mod output;
mod params_file;
// The figure model and its rendering live in the core (feature `plot`); `super::plot` in the
// commands names it.
use ctrlkit::plot;
mod polyarg;
mod render;
mod report;
mod size_table;
mod units;
mod valve_figure;

use std::process::ExitCode;

use cli::{Cli, Command, ContactArg, LoopArg, ModelArgs, VariantArg};

/// A complete output whose targets were not all met: printed on stdout, exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{summary}")]
pub struct Unmet {
    /// The full output.
    pub output: String,
    /// One line for stderr.
    pub summary: String,
}

/// An error caused by the user's input: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// A write that failed after the work was done (a full disk, a target that changed during
/// the run): not bad input, exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct WriteError(pub String);

use pumpgrind::Param as DomainParam;
use pumpgrind::error::CoreParam;

/// Print a command's output: the one path by which the command's text reaches the terminal.
/// With `-` as an output target stdout carries that file, so the text goes to stderr. The
/// write is flushed and checked: a full disk is an error (exit 1). A reader that went away
/// (`pumpgrind report | head -0`) is not an error of ours, so a broken pipe is ignored.
fn emit(text: &str) -> std::io::Result<()> {
    use std::io::Write as _;
    let written = if output::stdout_taken() {
        let mut e = std::io::stderr().lock();
        e.write_all(text.as_bytes()).and_then(|()| e.flush())
    } else {
        let mut o = std::io::stdout().lock();
        o.write_all(text.as_bytes()).and_then(|()| o.flush())
    };
    match written {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// [`emit`] (help and version text as clap renders it, a command's output through
/// [`fmt::readable_numbers`] first), and on a failed write the one line on stderr; `Err` carries the exit code.
fn emit_checked(text: &str) -> Result<(), ExitCode> {
    emit(text).map_err(|e| {
        let stream = if output::stdout_taken() {
            "standard error"
        } else {
            "standard output"
        };
        eprintln!("error: writing to {stream}: {e}");
        ExitCode::from(1)
    })
}

/// Parse the command line, run, print any error as one line on stderr, map it to an exit code.
pub fn main() -> ExitCode {
    let argv: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let words: Vec<String> = argv
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let cli = match parse(&argv) {
        Ok(cli) => cli,
        // Help and version print as clap formats them, on stdout, exit 0.
        Err(Parsed::Help(e)) => {
            let text = e.render().to_string();
            return match emit_checked(&text) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            };
        }
        Err(Parsed::Error(line)) => {
            eprintln!("error: {}", fmt::readable_numbers(&line));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(out) => match emit_checked(&fmt::readable_numbers(&out)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        },
        Err(e) => {
            if let Some(u) = e.downcast_ref::<Unmet>() {
                if let Err(code) = emit_checked(&fmt::readable_numbers(&u.output)) {
                    return code;
                }
                eprintln!("not met: {}", fmt::readable_numbers(&one_line(&u.summary)));
                return ExitCode::from(1);
            }
            eprintln!("error: {}", fmt::readable_numbers(&error_line(&e, &words)));
            ExitCode::from(exit_code(&e))
        }
    }
}

/// Why the command line did not give a [`Cli`].
#[derive(Debug)]
pub(crate) enum Parsed {
    /// `--help` or `--version`: print it, exit 0.
    Help(clap::Error),
    /// A usage error, as one line (exit 2).
    Error(String),
}

/// Parse the command line. Value options accept values that start with a hyphen (`--amplitude
/// -inf`, `--pid -1,0,0,0`), so the validators see them; a value option followed directly by
/// another option of the subcommand (`--bore --stroke 100`) is refused as a missing value
/// rather than taking the option's name as its value.
pub(crate) fn parse<I, T>(argv: I) -> Result<Cli, Parsed>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv: Vec<std::ffi::OsString> = argv.into_iter().map(Into::into).collect();
    // The command definition is built once per thread and reused: building it is most of
    // the cost of a parse (it matters to the property test, which parses 50,000 times).
    thread_local! {
        static COMMAND: std::cell::RefCell<clap::Command> =
            std::cell::RefCell::new(<Cli as clap::CommandFactory>::command());
    }
    COMMAND.with(|cmd| {
        let mut cmd = cmd.borrow_mut();
        if let Some(line) = missing_value(&cmd, &argv) {
            return Err(Parsed::Error(fmt::readable_numbers(&one_line(&line))));
        }
        let parsed = cmd
            .try_get_matches_from_mut(&argv)
            .and_then(|m| <Cli as clap::FromArgMatches>::from_arg_matches(&m));
        let sub = argv.get(1).map(|a| a.to_string_lossy().into_owned());
        parsed.map_err(|e| match clap_error_line(&e) {
            None => Parsed::Help(e),
            Some(line) => {
                Parsed::Error(line + &not_a_number(&e, sub.as_deref().unwrap_or_default()))
            }
        })
    })
}

/// `--bore --stroke 100`: the value of `--bore` is missing, `--stroke` is the next option.
fn missing_value(cmd: &clap::Command, argv: &[std::ffi::OsString]) -> Option<String> {
    let words: Vec<String> = argv
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let sub = cmd.find_subcommand(words.get(1)?)?;
    let longs: Vec<(&str, bool, String)> = sub
        .get_arguments()
        .filter_map(|a| {
            let long = a.get_long()?;
            let value = a
                .get_value_names()
                .and_then(|v| v.first())
                .map_or_else(|| a.get_id().as_str().to_uppercase(), |v| v.to_string());
            Some((long, a.get_action().takes_values(), value))
        })
        .collect();
    let is_option = |w: &str| {
        let name = w
            .strip_prefix("--")
            .map(|n| n.split('=').next().unwrap_or(n));
        matches!(name, Some(n) if n == "help" || longs.iter().any(|(l, _, _)| *l == n)) || w == "-h"
    };
    for pair in words[2..].windows(2) {
        if pair[0] == "--" {
            break;
        }
        let Some(name) = pair[0].strip_prefix("--") else {
            continue;
        };
        if let Some((long, true, value)) = longs.iter().find(|(l, _, _)| *l == name)
            && is_option(&pair[1])
        {
            return Some(format!(
                "a value is required for '--{long} <{value}>' but none was supplied (the next word, '{}', is an option)",
                pair[1]
            ));
        }
    }
    None
}

/// A clap parse error as one line (`None` for `--help` / `--version`, which print as usual).
/// clap's own rendering spreads an error over several lines (the message, the usage, a tip,
/// "For more information"); the message and the tip are kept, joined on one line.
pub(crate) fn clap_error_line(e: &clap::Error) -> Option<String> {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => return None,
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand | ErrorKind::MissingSubcommand => {
            use clap::CommandFactory;
            let cmd = Cli::command();
            let subs: Vec<&str> = cmd.get_subcommands().map(|c| c.get_name()).collect();
            return Some(format!(
                "a subcommand is required: one of {} (see pumpgrind --help)",
                subs.join(", ")
            ));
        }
        _ => {}
    }
    let text = e.render().to_string();
    let mut parts: Vec<String> = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        if l.is_empty() || l.starts_with("Usage:") || l.starts_with("For more information") {
            continue;
        }
        // Continuation lines of the usage block are indented under "Usage:".
        if line.starts_with("       ") && parts.is_empty() {
            continue;
        }
        let l = l.strip_prefix("error: ").unwrap_or(l);
        parts.push(l.to_string());
    }
    let mut line = String::new();
    for p in parts {
        if line.is_empty() {
            line = p;
        } else if line.ends_with(':') {
            line = format!("{line} {p}");
        } else if p.starts_with("tip:") || p.starts_with('[') {
            line = format!("{line} ({p})");
        } else {
            line = format!("{line}, {p}");
        }
    }
    Some(fmt::readable_numbers(&one_line(&line)))
}

/// For a value that is not a number: what its flag accepts ([`accepted::accepted`]), e.g.
/// "; --bore takes a plain number (no units, commas or hex) in [1, 1000] mm".
/// Empty for any other error.
fn not_a_number(e: &clap::Error, sub: &str) -> String {
    use clap::error::{ContextKind, ContextValue};
    if e.kind() != clap::error::ErrorKind::ValueValidation
        || !e.to_string().contains("is not a number")
    {
        return String::new();
    }
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return String::new();
    };
    let flag = arg.split(' ').next().unwrap_or(arg);
    match accepted::accepted(sub, flag) {
        Some(what) => {
            format!("; {flag} takes a plain number (no units, commas or hex), {what}")
        }
        None => format!("; {flag} takes a plain number (no units, commas or hex)"),
    }
}

/// Any text as one line: line breaks and the indentation after them become one space.
fn one_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, l) in text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .enumerate()
    {
        if i > 0 {
            out.push(' ');
        }
        out.push_str(l);
    }
    out
}

/// The flag that sets a core parameter, for the commands that have one: `None` for a
/// quantity no flag sets (a matrix, a loop part, ...). PID gains are parts of `--pid`.
pub(crate) fn core_flag(p: CoreParam) -> Option<&'static str> {
    use pumpgrind::error::SignalField as F;
    match p {
        CoreParam::TargetSettle => Some("--target-settle"),
        CoreParam::Overshoot => Some("--overshoot"),
        CoreParam::PhaseMargin => Some("--phase-margin"),
        CoreParam::GainMargin => Some("--gain-margin"),
        CoreParam::SettleBand => Some("--settle-band"),
        CoreParam::Points => Some("--points"),
        CoreParam::Period
        | CoreParam::Signal {
            field: F::Period, ..
        } => Some("--period"),
        CoreParam::Width
        | CoreParam::Signal {
            field: F::Width, ..
        } => Some("--width"),
        CoreParam::Amplitude
        | CoreParam::Signal {
            field: F::Amplitude,
            ..
        } => Some("--amplitude"),
        CoreParam::Signal {
            field: F::Delay, ..
        } => Some("--delay"),
        CoreParam::Output => Some("--output"),
        CoreParam::TFinal => Some("--t-final"),
        CoreParam::Samples => Some("--samples"),
        CoreParam::Kp
        | CoreParam::Ki
        | CoreParam::Kd
        | CoreParam::Tf
        | CoreParam::Plant
        | CoreParam::Controller
        | CoreParam::Feedback
        | CoreParam::Signal {
            field: F::Slope | F::Sample(_),
            ..
        }
        | CoreParam::Matrix(_)
        | CoreParam::Channel
        | CoreParam::TransferFunction
        | CoreParam::Input
        | CoreParam::Inputs
        | CoreParam::RelTol
        | CoreParam::Degree
        | CoreParam::OutputRange
        | CoreParam::TrackingTime
        | CoreParam::SamplePeriod
        | CoreParam::InitialState
        | CoreParam::State
        | CoreParam::RecordedOutput
        | CoreParam::Ode(_) => None,
    }
}

/// The part of `--pid KP,KI,KD,TF` that sets a PID gain (`KP`, ...).
pub(crate) fn pid_part(p: CoreParam) -> Option<&'static str> {
    match p {
        CoreParam::Kp => Some("KP"),
        CoreParam::Ki => Some("KI"),
        CoreParam::Kd => Some("KD"),
        CoreParam::Tf => Some("TF"),
        _ => None,
    }
}

/// The flag that sets a domain parameter: a cylinder dimension, a field of the disturbance
/// scenario or of the grinding conditions. Params-file keys have no flag.
pub(crate) fn domain_flag(p: DomainParam) -> Option<&'static str> {
    use pumpgrind::ParamKey;
    use pumpgrind::error::{Dimension, GrindingField as G, ScenarioField as S, SizingField};
    match p {
        DomainParam::Cylinder(Dimension::Bore) => Some("--bore"),
        DomainParam::Cylinder(Dimension::Rod) => Some("--rod"),
        DomainParam::Cylinder(Dimension::Stroke) => Some("--stroke"),
        DomainParam::Scenario(S::Reference) => Some("--reference"),
        DomainParam::Scenario(S::TFinal) => Some("--t-final"),
        DomainParam::Scenario(S::Delay) => Some("--delay"),
        DomainParam::Grinding(G::Depth) => Some("--depth-mm"),
        DomainParam::Grinding(G::Feed) => Some("--feed-m-min"),
        DomainParam::Grinding(G::Speed) => Some("--speed-m-min"),
        DomainParam::Grinding(G::Ratio) => Some("--ratio"),
        // `valve` sets the ISO 6358 keys by flags too (elsewhere they come from --params).
        DomainParam::Scalar(ParamKey::SonicConductance) => Some("--conductance"),
        DomainParam::Scalar(ParamKey::CriticalPressureRatio) => Some("--critical-ratio"),
        DomainParam::Scalar(ParamKey::SubsonicIndex) => Some("--subsonic-index"),
        DomainParam::NominalFlow => Some("--nominal-flow"),
        DomainParam::Scenario(S::Step | S::Band)
        | DomainParam::Grinding(G::TangentialForce)
        | DomainParam::Scalar(_)
        | DomainParam::Derived { .. }
        | DomainParam::Bores
        | DomainParam::Strokes
        | DomainParam::TableBore(_)
        | DomainParam::TableRod(_)
        | DomainParam::TableStroke(_)
        | DomainParam::Valve
        | DomainParam::CylinderAndSet
        | DomainParam::PlantState(_)
        | DomainParam::Catalogue
        | DomainParam::CatalogueEntry(..) => None,
        DomainParam::Load => Some("--load"),
        DomainParam::Sizing(z) => Some(match z {
            SizingField::Force => "--force",
            SizingField::LoadFactor => "--load-factor",
            SizingField::CycleRate => "--cycles-per-min",
            SizingField::Speed => "--speed-mm-s",
        }),
    }
}

/// Domain quantities the user did not give directly, per subcommand, in the user's words.
fn internal_name(sub: &str, p: DomainParam) -> Option<&'static str> {
    use pumpgrind::error::ScenarioField as S;
    match (sub, p) {
        ("disturb", DomainParam::Scenario(S::Step)) => {
            Some("the sample step that --t-final and the pulse width imply")
        }
        ("disturb", DomainParam::Scenario(S::Band)) => Some("the settling band"),
        // The default horizon, which the user did not write (it said "parameter `t_final`").
        ("disturb" | "simulate", DomainParam::Scenario(S::TFinal)) => Some("the default --t-final"),
        ("size", DomainParam::Sizing(pumpgrind::error::SizingField::Force)) => {
            Some("the Eq. 1 force F_n = ratio·F_t")
        }
        _ => None,
    }
}

/// The error as the one line printed after `error: `, in the user's words: a parameter the
/// user gave as a flag (`--settle-band`, `--t-final`, `--pid KP`, `--bore`) is named by that
/// flag, a quantity derived from flags by what it is, and every number is readable.
pub(crate) fn error_line(e: &anyhow::Error, argv: &[String]) -> String {
    let given = |flag: &str| {
        argv.iter()
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    let sub = argv.get(1).map_or("", String::as_str);
    let core = |p: CoreParam| {
        if let Some(part) = pid_part(p)
            && given("--pid")
        {
            return Some(format!("--pid {part}"));
        }
        core_flag(p).filter(|f| given(f)).map(str::to_string)
    };
    let domain = |p: DomainParam| {
        domain_flag(p)
            .filter(|f| given(f))
            .or_else(|| internal_name(sub, p))
            .map(str::to_string)
    };
    let names = pumpgrind::error::Names {
        core: &core,
        domain: &domain,
    };
    let mut text = format!("{e:#}");
    for cause in e.chain() {
        let (plain, named) = if let Some(d) = cause.downcast_ref::<pumpgrind::Error>() {
            (d.to_string(), d.message_with(&names))
        } else if let Some(c) = cause.downcast_ref::<ctrlkit::Error>() {
            (c.to_string(), c.message_with(&core))
        } else {
            continue;
        };
        text = text.replacen(&plain, &named, 1);
    }
    // A flag quoted in a message (`--x`) reads as the flag itself.
    while let Some(i) = text.find("`--") {
        let Some(len) = text[i + 1..].find('`') else {
            break;
        };
        let flag = text[i + 1..i + 1 + len].to_string();
        text.replace_range(i..i + len + 2, &flag);
    }
    fmt::readable_numbers(&one_line(&text))
}

/// Run one command and return what it prints on stdout. Nothing is printed until the whole
/// output exists, so a failure never leaves half a table on the terminal.
fn run(cli: Cli) -> anyhow::Result<String> {
    match cli.command {
        Command::Params(a) => cmd_params::run(&a),
        Command::Tf(a) => cmd_tf::run(&a),
        Command::Linearize(a) => cmd_linearize::run(&a),
        Command::Valve(a) => cmd_valve::run(&a),
        Command::Force(a) => cmd_force::run(&a),
        Command::Hurwitz(a) => cmd_hurwitz::run(&a),
        Command::Step(a) => cmd_step::run(&a),
        Command::Bode(a) => cmd_bode::run(&a),
        Command::Tune(a) => cmd_tune::run(&a),
        Command::Disturb(a) => cmd_disturb::run(&a),
        Command::Simulate(a) => cmd_simulate::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Size(a) => cmd_size::run(&a),
    }
}

/// The exit code of a failed command, by cause: 2 for bad input (a refused argument,
/// parameter or params file, an output target refused before any work), 1 for everything
/// else: a numerical failure on valid input, a failed write ([`WriteError`]: a full disk, a
/// target that changed during the run) or any other I/O failure.
fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(d) = cause.downcast_ref::<pumpgrind::Error>() {
            return if d.is_bad_input() { 2 } else { 1 };
        }
        if let Some(c) = cause.downcast_ref::<ctrlkit::Error>() {
            return if c.is_bad_input() { 2 } else { 1 };
        }
        if cause.is::<InputError>() {
            return 2;
        }
        if cause.is::<WriteError>() || cause.is::<std::io::Error>() {
            return 1;
        }
    }
    1
}

/// The loop of `--loop`, a force loop through the contact model of `--contact`.
fn loop_kind(l: LoopArg, m: &ModelArgs) -> pumpgrind::pneumatic::loops::Loop {
    use pumpgrind::pneumatic::loops::Loop;
    match l {
        LoopArg::Position => Loop::Position,
        LoopArg::Force => Loop::Force(contact(m.contact)),
    }
}

/// The contact model of `--contact`.
fn contact(c: ContactArg) -> pumpgrind::pneumatic::loops::Contact {
    use pumpgrind::pneumatic::loops::Contact;
    match c {
        ContactArg::SpringDamper => Contact::SpringDamper,
        ContactArg::None => Contact::None,
    }
}

fn variant(v: VariantArg) -> pumpgrind::Variant {
    match v {
        VariantArg::Paper => pumpgrind::Variant::Paper,
        VariantArg::Corrected => pumpgrind::Variant::Corrected,
    }
}

/// The operating point `--load` asks for; the parameter set's own balance without it.
fn operating(
    a: &cli::OperatingArgs,
) -> anyhow::Result<pumpgrind::pneumatic::operating::OperatingPoint> {
    use pumpgrind::pneumatic::operating::OperatingPoint;
    match &a.load {
        None => Ok(OperatingPoint::Balance),
        Some(t) => Ok(OperatingPoint::Load(
            units::force("--load", t).map_err(InputError)?,
        )),
    }
}

/// The parameter set of `--params` under the flow law of `--valve-model`: the law is carried
/// by the set too, so a set moved to a load (`--load`) keeps it.
fn load_params(
    path: Option<&std::path::Path>,
    valve: &cli::ValveArgs,
) -> anyhow::Result<(pumpgrind::ParamSet, pumpgrind::Params)> {
    use pumpgrind::pneumatic::valve::ValveModel;
    let (mut set, params) = params_file::load(path)?;
    set.valve_model = match valve.valve_model {
        cli::ValveModelArg::Sanville => ValveModel::Sanville,
        cli::ValveModelArg::Iso6358 => ValveModel::Iso6358,
    };
    let params = params.with_valve_model(set.valve_model);
    Ok((set, params))
}

/// The parameters cylinder `c`'s plant is built with at `op` (`params` is `set` resolved).
fn plant_params(
    set: &pumpgrind::ParamSet,
    params: &pumpgrind::Params,
    c: &pumpgrind::Cylinder,
    op: pumpgrind::pneumatic::operating::OperatingPoint,
) -> anyhow::Result<pumpgrind::Params> {
    Ok(op.params(set, params, c, "--load")?)
}

/// The cylinder named by `--bore/--stroke[/--rod]`, or `None` when no bore was given. The
/// rod comes from Table 2 for a standard bore; any other bore needs `--rod`.
fn cylinder(
    args: &cli::CylinderArgs,
    set: &pumpgrind::ParamSet,
) -> anyhow::Result<Option<pumpgrind::Cylinder>> {
    cylinder_mm(args.bore, args.stroke, args.rod, set)
}

/// [`cylinder`] from the values themselves. Errors name the flags (`--bore`, `--rod`,
/// `--stroke`) with the accepted range.
fn cylinder_mm(
    bore: Option<f64>,
    stroke: Option<f64>,
    rod: Option<f64>,
    set: &pumpgrind::ParamSet,
) -> anyhow::Result<Option<pumpgrind::Cylinder>> {
    let (Some(bore), Some(stroke)) = (bore, stroke) else {
        return Ok(None);
    };
    use pumpgrind::pneumatic::{BORE_RANGE_MM, check_dimension};
    check_dimension(
        DomainParam::Cylinder(pumpgrind::error::Dimension::Bore),
        bore,
        BORE_RANGE_MM,
    )?;
    let rod = match rod.or_else(|| set.rod_for_bore(bore)) {
        Some(r) => r,
        None => {
            let std: Vec<String> = set.bores.iter().map(|b| fmt::num(b.bore_mm)).collect();
            return Err(InputError(format!(
                "--bore {} is not a bore of the cylinder table ({} mm): give its rod with --rod MM",
                fmt::num(bore),
                std.join(", ")
            ))
            .into());
        }
    };
    Ok(Some(pumpgrind::Cylinder::from_mm(bore, rod, stroke)?))
}

/// `true` when the cylinder is one of the parameter set's cylinder table (Table 2 by
/// default): its bore with the table's rod, and one of the table's strokes.
fn in_table(c: &pumpgrind::Cylinder, set: &pumpgrind::ParamSet) -> bool {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    set.bores
        .iter()
        .any(|b| close(fmt::mm(c.bore()), b.bore_mm) && close(fmt::mm(c.rod()), b.rod_mm))
        && set
            .strokes_mm
            .iter()
            .any(|&l| close(fmt::mm(c.stroke()), l))
}

/// Parse `--pid KP,KI,KD,TF`.
fn parse_pid(text: &str) -> Result<pumpgrind::control::Pid, InputError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(InputError(format!(
            "--pid {text:?}: give four numbers KP,KI,KD,TF (e.g. 10,0,0,0 for a P controller)"
        )));
    }
    let mut v = [0.0_f64; 4];
    for (i, (p, name)) in parts.iter().zip(["KP", "KI", "KD", "TF"]).enumerate() {
        v[i] = p
            .parse()
            .map_err(|_| {
                InputError(format!(
                    "--pid: {name} = {p:?} is not a number; KP, KI, KD are finite numbers, TF a finite time constant >= 0 s (> 0 when KD != 0)"
                ))
            })?;
        if !v[i].is_finite() {
            return Err(InputError(format!(
                "--pid: {name} = {}: must be finite",
                fmt::num(v[i])
            )));
        }
    }
    let pid = pumpgrind::control::Pid {
        kp: v[0],
        ki: v[1],
        kd: v[2],
        tf: v[3],
    };
    pid.validate().map_err(|e| {
        let part = |p| pid_part(p).map(|part| format!("--pid {part}"));
        match e.param().and_then(pid_part) {
            Some(_) => InputError(e.message_with(&part)),
            None => InputError(format!("--pid: {e}")),
        }
    })?;
    // Finite gains whose transfer function (Kp·Tf + Kd, Kp + Ki·Tf over Tf·s² + s) leaves f64
    // are refused here, naming --pid, not later as "polynomial coefficient 1 is inf".
    if pid.tf().is_err() {
        return Err(InputError(format!(
            "--pid {text}: the controller's transfer function leaves the f64 range (Kp·Tf + Kd = {}, Kp + Ki·Tf = {}): give smaller gains",
            fmt::num(pid.kp * pid.tf + pid.kd),
            fmt::num(pid.kp + pid.ki * pid.tf)
        )));
    }
    Ok(pid)
}
