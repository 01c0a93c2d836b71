//! The `pumpgrind` command: parse, run, report errors with exit codes
//! (0 success, 1 a computation failed, 2 bad input).

mod app;

use std::process::ExitCode;

fn main() -> ExitCode {
    app::main()
}
