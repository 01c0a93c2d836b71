//! The only code that touches files, the terminal and JSON. Each subcommand lives in its own
//! module and turns core results into text or JSON.

mod cli;
mod cmd_bode;
mod cmd_disturb;
mod cmd_force;
mod cmd_hurwitz;
mod cmd_linearize;
mod cmd_params;
mod cmd_step;
mod cmd_tf;
mod cmd_tune;
mod fmt;
mod json;
mod output;
mod params_file;
mod plot;
mod polyarg;
mod report;
mod units;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command, LoopArg, VariantArg};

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

/// Parse the command line, run, print any error as one line on stderr, map it to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version to stdout (code 0) and usage errors to stderr (code 2).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match run(cli) {
        Ok(out) => {
            // With `-` as an output target stdout carries that file; the summary goes aside.
            if output::stdout_taken() {
                eprint!("{out}");
            } else {
                print!("{out}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            if let Some(u) = e.downcast_ref::<Unmet>() {
                if output::stdout_taken() {
                    eprint!("{}", u.output);
                } else {
                    print!("{}", u.output);
                }
                eprintln!("not met: {}", u.summary);
                return ExitCode::from(1);
            }
            eprintln!("error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// Run one command and return what it prints on stdout. Nothing is printed until the whole
/// output exists, so a failure never leaves half a table on the terminal.
fn run(cli: Cli) -> anyhow::Result<String> {
    match cli.command {
        Command::Params(a) => cmd_params::run(&a),
        Command::Tf(a) => cmd_tf::run(&a),
        Command::Linearize(a) => cmd_linearize::run(&a),
        Command::Force(a) => cmd_force::run(&a),
        Command::Hurwitz(a) => cmd_hurwitz::run(&a),
        Command::Step(a) => cmd_step::run(&a),
        Command::Bode(a) => cmd_bode::run(&a),
        Command::Tune(a) => cmd_tune::run(&a),
        Command::Disturb(a) => cmd_disturb::run(&a),
        Command::Report(a) => report::run(&a),
    }
}

fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(core) = cause.downcast_ref::<pumpgrind::Error>() {
            return if core.is_bad_input() { 2 } else { 1 };
        }
        if cause.is::<InputError>()
            || cause.is::<serde_json::Error>()
            || cause.is::<std::io::Error>()
        {
            return 2;
        }
    }
    1
}

fn loop_kind(l: LoopArg) -> pumpgrind::pneumatic::loops::Loop {
    match l {
        LoopArg::Position => pumpgrind::pneumatic::loops::Loop::Position,
        LoopArg::Force => pumpgrind::pneumatic::loops::Loop::Force,
    }
}

fn variant(v: VariantArg) -> pumpgrind::Variant {
    match v {
        VariantArg::Paper => pumpgrind::Variant::Paper,
        VariantArg::Corrected => pumpgrind::Variant::Corrected,
    }
}

/// The cylinder named by `--bore/--stroke[/--rod]`, or `None` when no bore was given. The
/// rod comes from Table 2 for a standard bore; any other bore needs `--rod`.
fn cylinder(
    args: &cli::CylinderArgs,
    set: &pumpgrind::ParamSet,
) -> anyhow::Result<Option<pumpgrind::Cylinder>> {
    cylinder_mm(args.bore, args.stroke, args.rod, set)
}

/// [`cylinder`] from the values themselves.
fn cylinder_mm(
    bore: Option<f64>,
    stroke: Option<f64>,
    rod: Option<f64>,
    set: &pumpgrind::ParamSet,
) -> anyhow::Result<Option<pumpgrind::Cylinder>> {
    let (Some(bore), Some(stroke)) = (bore, stroke) else {
        return Ok(None);
    };
    let rod = match rod.or_else(|| set.rod_for_bore(bore)) {
        Some(r) => r,
        None => {
            let std: Vec<String> = set.bores.iter().map(|b| b.bore_mm.to_string()).collect();
            return Err(InputError(format!(
                "bore_mm = {bore} is not a Table 2 bore ({} mm): give its rod with --rod MM",
                std.join(", ")
            ))
            .into());
        }
    };
    Ok(Some(pumpgrind::Cylinder::from_mm(bore, rod, stroke)?))
}

/// Parse `--pid KP,KI,KD,TF`.
fn parse_pid(text: &str) -> Result<pumpgrind::control::Pid, InputError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(InputError(format!(
            "--pid {text:?}: give four numbers KP,KI,KD,TF (e.g. 10,0,0,0 for a P controller)"
        )));
    }
    let mut v = [0.0; 4];
    for (i, (p, name)) in parts.iter().zip(["KP", "KI", "KD", "TF"]).enumerate() {
        v[i] = p
            .parse()
            .map_err(|_| InputError(format!("--pid: {name} = {p:?} is not a number")))?;
    }
    let pid = pumpgrind::control::Pid {
        kp: v[0],
        ki: v[1],
        kd: v[2],
        tf: v[3],
    };
    pid.validate()
        .map_err(|e| InputError(format!("--pid: {e}")))?;
    Ok(pid)
}
