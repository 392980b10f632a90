//! The `codesign` command line: one file per subcommand.

mod bench_gp;
mod bench_mee;
pub mod curves;
pub mod evaluate;
pub mod export;
mod inspect;
pub mod mee;
mod mee_solver;
pub mod mee_validate;
pub mod merge;
pub mod optimize;
pub mod pipeline;
pub mod report;
pub mod search_size;
pub mod sweep;
pub mod table;
mod tasks;
pub mod trace;
pub mod train;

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
        #[arg(long, value_parser = str::parse::<TaskId>)]
        task: Option<TaskId>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Train one universal (morphology- and shape-conditioned) policy for a task with PPO.
    Train(train::TrainArgs),
    /// Evaluate a trained policy or a policy blob: success rate with its 95% interval, and mean
    /// MEE.
    Evaluate(evaluate::EvaluateArgs),
    /// One of an evaluation's episodes, action by action, as CSV: the action, the tool's and the
    /// object's pose and twist, the MEE, the reward and the verdict; and how it ended.
    Trace(trace::TraceArgs),
    /// Quantise a trained policy to int8, verify it against the float policy, write the blob.
    Export(export::ExportArgs),
    /// Search the tool morphology for a trained policy (MTBO, BO, GA or random search).
    Optimize(optimize::OptimizeArgs),
    /// The paper's comparison: MTBO, BO and GA with policies trained with and without MEE, over
    /// policy seeds; prints Q (mean +- std) and N_roll, and writes table.md and table.json.
    Table(table::TableArgs),
    /// Time one MTBO iteration (GP fit, recommendation, acquisition) at given numbers of
    /// observations, on a synthetic objective.
    BenchGp {
        /// Observations to time at (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "50,100,200")]
        observations: Vec<usize>,
        /// Design dimensions (Catch has 5).
        #[arg(long, default_value_t = 5)]
        dims: usize,
        /// Shapes (GP tasks).
        #[arg(long, default_value_t = 2)]
        shapes: usize,
        /// Timed repetitions per size.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
    /// Combine the shards of `evaluate`, `sweep` or `optimize --method ga` with `--shard I/N`
    /// into the unsharded result, bit for bit.
    Merge(merge::MergeArgs),
    /// The whole co-design: train, search the design with MTBO, export the blob, evaluate it,
    /// sweep the disturbance, write the report. Resumable stage by stage.
    Pipeline(pipeline::PipelineArgs),
    /// Plots (SVG, PNG) and report.html for a pipeline folder.
    Report(report::ReportArgs),
    /// Training curves over seeds: runs grouped by condition, mean success against steps with
    /// the seeds' spread shaded, as SVG, PNG and CSV.
    Curves(curves::CurvesArgs),
    /// The disturbance sweeps of trained policies (`codesign sweep --csv`) in one figure, each
    /// labelled by what its run was trained with, beside the paper's curves.
    SweepFigure(report::SweepFigureArgs),
    /// The disturbance sweep: success rate and mean MEE of a policy or blob at a list of sigmas.
    Sweep(sweep::SweepArgs),
    /// The reference Minimum Escape Energy of one object pose (lattice and sampling escape-path
    /// search) beside the fast formula; optionally the escape path as CSV and a picture.
    Mee(mee::MeeArgs),
    /// Compare the fast MEE with the reference over states from rollouts: error statistics and a
    /// scatter plot.
    MeeValidate(mee_validate::ValidateArgs),
    /// Time the reference MEE solvers on the U-cage escape problem (error against time).
    BenchMee(bench_mee::BenchMeeArgs),
    /// Read a policy blob, check it completely, and print its header.
    Inspect {
        /// The blob file.
        blob: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// What a subcommand can fail with.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// A subcommand's own error, already worded for the user.
    #[error("{0}")]
    Message(String),
    /// A blob is malformed.
    #[error("{path}: {source}")]
    Blob {
        /// The file.
        path: PathBuf,
        /// Why.
        source: shared::blob::BlobError,
    },
}

/// A subcommand's result, its value dropped (it has printed what it had to say).
fn done<T>(r: Result<T, String>) -> Result<(), CliError> {
    r.map(|_| ()).map_err(CliError::Message)
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match cli.command {
        Command::Tasks { task, json } => tasks::run(task, json, &mut out),
        Command::BenchGp {
            observations,
            dims,
            shapes,
            repeats,
        } => {
            bench_gp::run(&observations, dims, shapes, repeats, &mut out).map_err(CliError::Message)
        }
        Command::Inspect { blob, json } => inspect::run(&blob, json, &mut out),
        Command::Export(a) => export::run(a, &mut out).map_err(CliError::Message),
        Command::Optimize(a) if a.shard.is_some() => done(optimize::run_shard(a, &mut out)),
        Command::Optimize(a) => done(optimize::run(a, &mut out)),
        Command::Merge(a) => done(merge::run(a, &mut out)),
        Command::Pipeline(a) if a.shard.is_some() => done(pipeline::run_shard(a, &mut out)),
        Command::Pipeline(a) => done(pipeline::run(a, &mut out)),
        Command::Report(a) => done(report::run(a, &mut out)),
        Command::Curves(a) => done(curves::run(a, &mut out)),
        Command::SweepFigure(a) => done(report::sweep_figure(a, &mut out)),
        Command::Sweep(a) => done(sweep::run(a, &mut out)),
        Command::Table(a) => done(table::run(a, &mut out)),
        Command::Train(a) => train::run(a, &mut out).map_err(CliError::Message),
        Command::Evaluate(a) => done(evaluate::run(a, &mut out)),
        Command::Trace(a) => done(trace::run(a, &mut out)),
        Command::Mee(a) => done(mee::run(a, &mut out)),
        Command::MeeValidate(a) => done(mee_validate::validate(a, &mut out)),
        Command::BenchMee(a) => done(bench_mee::bench(a, &mut out)),
    }
}
