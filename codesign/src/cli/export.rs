//! `codesign export`: quantise a trained policy to int8, verify it against the float policy, and
//! write the policy blob with the chosen design (`codesign::workflow::export`).

use std::io::Write;
use std::path::PathBuf;

use crate::export::ActionError;
use crate::workflow::export::{ERROR_BOUND, Export};

/// What `export` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct ExportArgs {
    /// Checkpoint of a `train` run, or the run's folder for the policy that stands for it
    /// (its task's choice of `best.bin` or `checkpoint.bin`, `docs/tasks.md`).
    #[arg(long)]
    pub policy: PathBuf,
    /// The design the blob runs with (values in schema order, comma-separated).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub morphology: Option<Vec<f64>>,
    /// Take the design from a `codesign optimize` folder (its best.json).
    #[arg(long)]
    pub from_optimize: Option<PathBuf>,
    /// The blob file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Rollout states for calibration, and as many again for verification.
    #[arg(long, default_value_t = 10_000)]
    pub states: usize,
    /// Episodes of the float-vs-int8 success comparison.
    #[arg(long, default_value_t = 200)]
    pub episodes: usize,
    /// Seed of the rollouts.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// The largest 99th-percentile int8-vs-float action error written, % of the action range.
    #[arg(long, default_value_t = ERROR_BOUND.p99)]
    pub max_error_p99: f64,
    /// The largest int8-vs-float action error written, % of the action range.
    #[arg(long, default_value_t = ERROR_BOUND.max)]
    pub max_error: f64,
    /// Write the blob even if its action error exceeds the bound.
    #[arg(long)]
    pub accept_error: bool,
    /// No progress lines or bar (on stderr).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `export` and prints what it verified.
pub fn run(a: ExportArgs, out: &mut impl Write) -> Result<(), String> {
    let done = crate::workflow::export::run(&Export {
        policy: a.policy,
        morphology: a.morphology,
        from_optimize: a.from_optimize,
        out: a.out,
        states: a.states,
        episodes: a.episodes,
        seed: a.seed,
        bound: ActionError {
            max: a.max_error,
            p99: a.max_error_p99,
        },
        accept_error: a.accept_error,
        quiet: a.quiet,
    })?;
    let _ = writeln!(out, "{}", done.describe(a.episodes));
    Ok(())
}
