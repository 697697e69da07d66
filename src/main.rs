//! The `lightbench` command: parse, dispatch, exit status. Each command's
//! arguments and logic live in `cli/`; everything they call is the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use lightbench::error::EXIT_FAILED;
use lightbench::Error;

fn main() -> ExitCode {
    match cli::Cli::parse().run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e
                .downcast_ref::<Error>()
                .map_or(EXIT_FAILED, Error::exit_code);
            ExitCode::from(code)
        }
    }
}
