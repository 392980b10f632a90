//! The `codesign` command line: one file per subcommand.

mod inspect;
mod tasks;

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use shared::task::TaskId;

/// Caging-guided co-design of a manipulator's tool shape and its control policy (CageCoOpt).
#[derive(Debug, Parser)]
#[command(name = "codesign", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the tasks: morphology schemas, shape sets, observation and action layouts, timing.
    Tasks {
        /// Only this task (catch, vpush, panda-upush, scoop).
        #[arg(long, value_parser = parse_task)]
        task: Option<TaskId>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Read a policy blob, check it completely, and print its header.
    Inspect {
        /// The blob file.
        blob: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Parses a task name for clap.
pub fn parse_task(s: &str) -> Result<TaskId, String> {
    s.parse::<TaskId>().map_err(|e| e.to_string())
}

/// What a subcommand can fail with.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file is larger than anything it could validly be.
    #[error("{path}: {len} bytes is larger than any valid {what} ({max} bytes at most)")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        len: u64,
        /// What it should be.
        what: &'static str,
        /// The limit.
        max: usize,
    },
    /// A blob is malformed.
    #[error("{path}: {source}")]
    Blob {
        /// The file.
        path: PathBuf,
        /// Why.
        source: shared::blob::BlobError,
    },
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match cli.command {
        Command::Tasks { task, json } => tasks::run(task, json, &mut out),
        Command::Inspect { blob, json } => inspect::run(&blob, json, &mut out),
    }
}
