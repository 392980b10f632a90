//! `codesign train`: PPO for one universal policy of a task (`codesign::workflow::train`), one
//! run or one per seed, with a progress bar, `metrics.csv`, atomic checkpoints and `--resume`.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use crate::runs::train::CHECKPOINT;
use crate::workflow::train::Training;

/// What `train` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct TrainArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Environment steps (default: the task's, see `--config`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Seed of everything random in the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Train one run per seed (comma-separated), each into `<out>/seed-S`, one after the
    /// other; with `--shard I/N`, only seeds I, I+N, I+2N, ... of the list (a cluster's job
    /// array: every shard trains its own seeds, the folders together are the whole set).
    #[arg(long, value_delimiter = ',', conflicts_with = "seed")]
    pub seeds: Option<Vec<u64>>,
    /// With `--seeds`: this shard's share of them, `I/N`.
    #[arg(long, value_parser = crate::shard::parse_shard, requires = "seeds")]
    pub shard: Option<(usize, usize)>,
    /// Disturbance sigma (default: the task's training value).
    #[arg(long)]
    pub sigma: Option<f64>,
    /// Train without the MEE reward term (w_E = 0), the paper's ablation.
    #[arg(long)]
    pub no_mee: bool,
    /// JSON file overriding any of the task's training defaults (printed to
    /// `<out>/config.json` for every run).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Run folder: config.json, metrics.csv, checkpoint.bin (the final policy) and best.bin (the
    /// policy at the best success over 100 training episodes).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the run in `--out` from its last checkpoint (bit-identical to never stopping).
    /// With `--seeds`: every seed's run that has a checkpoint continues, the others start (a
    /// cluster task that was killed part way through its seeds, resubmitted).
    #[arg(long)]
    pub resume: bool,
    /// Environments stepped in parallel (default: the config's).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Write a checkpoint about every this many steps (rounded to whole updates).
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `train` (once, or once per seed of `--seeds`) and prints each run's end.
pub fn run(a: TrainArgs, out: &mut impl Write) -> Result<(), String> {
    let runs = match &a.seeds {
        None => vec![(a.seed, a.out.clone())],
        Some(list) => train_seeds(list, a.shard)?
            .into_iter()
            .map(|s| (s, a.out.join(format!("seed-{s}"))))
            .collect(),
    };
    for (seed, dir) in runs {
        let c = crate::workflow::train::run(&Training {
            out: dir.clone(),
            task: a.task,
            steps: a.steps,
            seed,
            sigma: a.sigma,
            no_mee: a.no_mee,
            config: a.config.clone(),
            // A seed a killed `--seeds` run never reached has nothing to continue: it starts.
            resume: a.resume && (a.seeds.is_none() || dir.join(CHECKPOINT).exists()),
            envs: a.envs,
            checkpoint_every: a.checkpoint_every,
            quiet: a.quiet,
        })?;
        let m = c.state.recent.iter().filter(|r| r.success).count() as f64
            / c.state.recent.len().max(1) as f64;
        let _ = writeln!(
            out,
            "{}: {} steps, {} episodes, success over the last {} episodes {m:.3}; checkpoint {}",
            a.task,
            c.state.global_step,
            c.state.episodes,
            c.state.recent.len(),
            dir.join(CHECKPOINT).display()
        );
    }
    Ok(())
}

/// The seeds of `train --seeds LIST [--shard I/N]`: the list's entries I, I+N, ...
fn train_seeds(list: &[u64], shard: Option<(usize, usize)>) -> Result<Vec<u64>, String> {
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = list.iter().find(|s| !seen.insert(**s)) {
        return Err(format!("--seeds: seed {dup} is given twice"));
    }
    let (i, n) = shard.unwrap_or((0, 1));
    if list.is_empty() || n > list.len() {
        return Err(format!(
            "--shard {i}/{n}: more shards than the {} seeds of --seeds",
            list.len()
        ));
    }
    Ok(list.iter().skip(i).step_by(n).copied().collect())
}
