//! `codesign optimize`: the upper level (`codesign::optimize`) from the command line. Searches
//! the morphology for a trained universal policy with MTBO, BO, GA or random search; saves
//! `state.json` (everything needed to resume) and `history.csv` (every query) atomically after
//! every iteration; at the end re-evaluates the recommended design and writes `best.json`,
//! which `codesign export --from-optimize` reads.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use crate::bo::Method;
use crate::cli::search_size::SearchSize;
use crate::eval::Sampling;
use crate::runs::optimize::{Best, GaShard};
use crate::workflow::optimize::Search;

/// What `optimize` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct OptimizeArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Checkpoint of a `train` run, or the run's folder for the policy that stands for it
    /// (its task's choice of `best.bin` or `checkpoint.bin`, `docs/tasks.md`).
    #[arg(long)]
    pub policy: PathBuf,
    /// mtbo (one (design, shape) pair per iteration), bo or random (one design, every shape),
    /// ga (a population of 4 designs, every shape).
    #[arg(long, value_enum, ignore_case = true, default_value_t = Method::Mtbo)]
    pub method: Method,
    #[command(flatten)]
    pub size: SearchSize,
    /// Disturbance sigma of the rollouts (default: the one the policy trained with).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Seed of the search and its rollouts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Score designs by success alone (the w/o-MEE ablation; pair it with a policy trained
    /// with --no-mee).
    #[arg(long)]
    pub no_mee: bool,
    /// Output folder: state.json, history.csv, best.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the search saved in `--out` (bit-identical to never stopping).
    #[arg(long)]
    pub resume: bool,
    /// Sample the policy's actions from its Gaussian (seeded per episode, as the authors'
    /// rollouts do) instead of taking its mean.
    #[arg(long)]
    pub stochastic: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// GA on a cluster: evaluate only shard I of N of the current generation's population
    /// (designs I, I+N, ...) and print them as one JSON line; `codesign merge --optimize DIR`
    /// then completes the generation from all N shard lines, bit for bit as an unsharded run.
    /// Creates `--out`'s state.json when absent (every shard of the first generation writes
    /// the same bytes) and continues it when present (as --resume). docs/slurm-optimize-ga.sh
    /// runs the whole loop.
    #[arg(long, value_parser = crate::shard::parse_shard)]
    pub shard: Option<(usize, usize)>,
}

impl OptimizeArgs {
    /// The search these arguments ask for.
    pub fn search(&self) -> Search {
        Search {
            task: self.task,
            policy: self.policy.clone(),
            method: self.method,
            iterations: self.size.iterations,
            episodes: self.size.query_episodes(self.method),
            sigma: self.sigma,
            seed: self.seed,
            no_mee: self.no_mee,
            out: self.out.clone(),
            resume: self.resume,
            test_episodes: self.size.test_episodes(self.method),
            sampling: Sampling::from_flag(self.stochastic),
            quiet: self.quiet,
            shard: self.shard,
        }
    }
}

/// `optimize --shard I/N`: evaluates one shard of the current GA generation and prints it as
/// one JSON line.
pub fn run_shard(a: OptimizeArgs, out: &mut impl Write) -> Result<GaShard, String> {
    let line = crate::workflow::optimize::run_shard(&a.search())?;
    let json = serde_json::to_string(&line).map_err(|e| e.to_string())?;
    let _ = writeln!(out, "{json}");
    Ok(line)
}

/// Runs (or resumes) `optimize`, prints a summary, and returns the result.
pub fn run(a: OptimizeArgs, out: &mut impl Write) -> Result<Best, String> {
    let best = crate::workflow::optimize::run(&a.search())?;
    let _ = writeln!(out, "{}", best.describe(&a.out));
    Ok(best)
}
