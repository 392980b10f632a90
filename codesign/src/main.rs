use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = codesign::cli::Cli::parse();
    match codesign::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
