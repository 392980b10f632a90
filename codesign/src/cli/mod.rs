//! The `codesign` command line: one file per subcommand.

mod args;
mod bench_gp;
pub mod evaluate;
pub mod export;
mod inspect;
pub mod mee;
pub mod merge;
pub mod optimize;
pub mod pipeline;
pub mod report;
pub mod sweep;
pub mod table;
mod tasks;
pub mod train;

use std::path::PathBuf;

use std::io::Write;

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
    Train {
        /// The task (catch, vpush, panda-upush, scoop).
        #[arg(long, value_parser = str::parse::<TaskId>)]
        task: TaskId,
        /// Environment steps (default: the task's, see `--config`).
        #[arg(long)]
        steps: Option<u64>,
        /// Seed of everything random in the run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Train one run per seed (comma-separated), each into `<out>/seed-S`, one after the
        /// other; with `--shard I/N`, only seeds I, I+N, I+2N, ... of the list (a cluster's job
        /// array: every shard trains its own seeds, the folders together are the whole set).
        #[arg(long, value_delimiter = ',', conflicts_with = "seed")]
        seeds: Option<Vec<u64>>,
        /// With `--seeds`: this shard's share of them, `I/N`.
        #[arg(long, value_parser = evaluate::parse_shard, requires = "seeds")]
        shard: Option<(usize, usize)>,
        /// Disturbance sigma (default: the task's training value).
        #[arg(long)]
        sigma: Option<f64>,
        /// Train without the MEE reward term (w_E = 0), the paper's ablation.
        #[arg(long)]
        no_mee: bool,
        /// JSON file overriding any of the task's training defaults (printed to
        /// `<out>/config.json` for every run).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Run folder: config.json, metrics.csv, checkpoint.bin.
        #[arg(long)]
        out: PathBuf,
        /// Continue the run in `--out` from its last checkpoint (bit-identical to never stopping).
        #[arg(long)]
        resume: bool,
        /// Environments stepped in parallel (default: the config's).
        #[arg(long)]
        envs: Option<usize>,
        /// Write a checkpoint about every this many steps (rounded to whole updates).
        #[arg(long)]
        checkpoint_every: Option<u64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Evaluate a trained policy or a policy blob: success rate with its 95% interval, and mean
    /// MEE.
    Evaluate(evaluate::EvaluateArgs),
    /// Quantise a trained policy to int8, verify it against the float policy, write the blob.
    Export {
        /// Checkpoint of a `train` run.
        #[arg(long)]
        policy: PathBuf,
        /// The design the blob runs with (values in schema order, comma-separated).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        morphology: Option<Vec<f64>>,
        /// Take the design from a `codesign optimize` folder (its best.json).
        #[arg(long)]
        from_optimize: Option<PathBuf>,
        /// The blob file to write.
        #[arg(long)]
        out: PathBuf,
        /// Rollout states for calibration, and as many again for verification.
        #[arg(long, default_value_t = 10_000)]
        states: usize,
        /// Episodes of the float-vs-int8 success comparison.
        #[arg(long, default_value_t = 200)]
        episodes: usize,
        /// Seed of the rollouts.
        #[arg(long, default_value_t = 7)]
        seed: u64,
    },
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
    /// The disturbance sweep: success rate and mean MEE of a policy or blob at a list of sigmas.
    Sweep(sweep::SweepArgs),
    /// The reference Minimum Escape Energy of one object pose (lattice and sampling escape-path
    /// search) beside the fast formula; optionally the escape path as CSV and a picture.
    Mee(mee::MeeArgs),
    /// Compare the fast MEE with the reference over states from rollouts: error statistics and a
    /// scatter plot.
    MeeValidate(mee::ValidateArgs),
    /// Time the reference MEE solvers on the U-cage escape problem (error against time).
    BenchMee(mee::BenchMeeArgs),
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
        Command::Export {
            policy,
            morphology,
            from_optimize,
            out: file,
            states,
            episodes,
            seed,
        } => export::run(
            export::ExportArgs {
                policy,
                morphology,
                from_optimize,
                out: file,
                states,
                episodes,
                seed,
            },
            &mut out,
        )
        .map_err(CliError::Message),
        Command::Optimize(a) if a.shard.is_some() => done(optimize::run_shard(a, &mut out)),
        Command::Optimize(a) => done(optimize::run(a, &mut out)),
        Command::Merge(a) => done(merge::run(a, &mut out)),
        Command::Pipeline(a) => done(pipeline::run(a, &mut out)),
        Command::Report(a) => done(report::run(a, &mut out)),
        Command::Sweep(a) => done(sweep::run(a, &mut out)),
        Command::Table(a) => done(table::run(a, &mut out)),
        Command::Train {
            task,
            steps,
            seed,
            seeds,
            shard,
            sigma,
            no_mee,
            config,
            out: dir,
            resume,
            envs,
            checkpoint_every,
            quiet,
        } => {
            let runs = match &seeds {
                None => vec![(seed, dir.clone())],
                Some(list) => train_seeds(list, shard)?
                    .into_iter()
                    .map(|s| (s, dir.join(format!("seed-{s}"))))
                    .collect(),
            };
            for (seed, dir) in runs {
                let c = train::run(train::TrainArgs {
                    task,
                    steps,
                    seed,
                    sigma,
                    no_mee,
                    config: config.clone(),
                    out: dir.clone(),
                    resume,
                    envs,
                    checkpoint_every,
                    quiet,
                })
                .map_err(CliError::Message)?;
                let m = c.state.recent.iter().filter(|r| r.success).count() as f64
                    / c.state.recent.len().max(1) as f64;
                let _ = writeln!(
                    out,
                    "{task}: {} steps, {} episodes, success over the last {} episodes {m:.3}; checkpoint {}",
                    c.state.global_step,
                    c.state.episodes,
                    c.state.recent.len(),
                    dir.join(train::CHECKPOINT).display()
                );
            }
            Ok(())
        }
        Command::Evaluate(a) => done(evaluate::run(a, &mut out)),
        Command::Mee(a) => done(mee::run(a, &mut out)),
        Command::MeeValidate(a) => done(mee::validate(a, &mut out)),
        Command::BenchMee(a) => done(mee::bench(a, &mut out)),
    }
}

/// The seeds of `train --seeds LIST [--shard I/N]`: the list's entries I, I+N, ...
fn train_seeds(list: &[u64], shard: Option<(usize, usize)>) -> Result<Vec<u64>, CliError> {
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = list.iter().find(|s| !seen.insert(**s)) {
        return Err(CliError::Message(format!(
            "--seeds: seed {dup} is given twice"
        )));
    }
    let (i, n) = shard.unwrap_or((0, 1));
    if list.is_empty() || n > list.len() {
        return Err(CliError::Message(format!(
            "--shard {i}/{n}: more shards than the {} seeds of --seeds",
            list.len()
        )));
    }
    Ok(list.iter().skip(i).step_by(n).copied().collect())
}

/// A progress bar on stderr for `total` items of `what`.
fn progress(total: u64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {what} eta {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
