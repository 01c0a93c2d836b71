//! The only code that touches files, the terminal and JSON. Each subcommand lives in its own
//! module and turns core results into text or JSON.

mod cli;
mod cmd_force;
mod cmd_linearize;
mod cmd_params;
mod cmd_tf;
mod fmt;
mod json;
mod params_file;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command, VariantArg};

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
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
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

fn variant(v: VariantArg) -> pumpgrind::Variant {
    match v {
        VariantArg::Paper => pumpgrind::Variant::Paper,
        VariantArg::Corrected => pumpgrind::Variant::Corrected,
    }
}
