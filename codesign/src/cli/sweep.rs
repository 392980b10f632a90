//! `codesign sweep`: the paper's disturbance sweep (`codesign::workflow::sweep`), success rate
//! (and mean MEE) of a policy or a blob at a list of disturbance sigmas, as a table and a CSV.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use crate::io::write_atomically;
use crate::runs::sweep::{SweepPoint, csv};
use crate::workflow::sweep::{Sweep, points};
use firmware_sim::Fidelity;

/// What `sweep` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct SweepArgs {
    /// Checkpoint of a `train` run, or the run's folder for the policy that stands for it
    /// (its task's choice of `best.bin` or `checkpoint.bin`, `docs/tasks.md`): the float policy.
    #[arg(long, conflicts_with = "blob", required_unless_present = "blob")]
    pub policy: Option<PathBuf>,
    /// A policy blob: the int8 policy with its design.
    #[arg(long)]
    pub blob: Option<PathBuf>,
    /// The task.
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Pin the design (values in schema order); random per episode otherwise (a blob: its own).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub morphology: Option<Vec<f64>>,
    /// Disturbance sigmas (comma-separated); default the paper's grid for the task (`codesign
    /// tasks`: 0 to the sweep maximum).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub sigmas: Option<Vec<f64>>,
    /// Episodes per sigma.
    #[arg(long, default_value_t = 250)]
    pub episodes: usize,
    /// Episode length in actions (default: the policy's training horizon; a blob: the task's).
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Seed of the episodes (the same episodes at every sigma).
    #[arg(long, default_value_t = crate::workflow::sweep::SEED)]
    pub seed: u64,
    /// Run the episodes the paper comparison sweeps the policy trained on seed N with (seed
    /// 12345 + N, so every policy seed has starts of its own), in place of --seed.
    #[arg(long, value_name = "N", conflicts_with = "seed")]
    pub policy_seed: Option<u64>,
    /// World fidelity: kinematic (training world), kinematic-fine (its tool at the 1 ms step) or
    /// arm (with --blob: the HIL control path).
    #[arg(long, value_enum, default_value_t = Fidelity::Kinematic)]
    pub fidelity: Fidelity,
    /// Also write the sweep to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Run episodes I, I+N, I+2N, ... of every sigma and print them as shards (one JSON line
    /// per sigma) for `codesign merge`, which gives the unsharded sweep bit for bit.
    #[arg(long, value_parser = crate::shard::parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Sample the trained policy's actions from its Gaussian (seeded per episode, as the
    /// authors' rollouts do) instead of taking its mean; a blob always runs its mean.
    #[arg(long)]
    pub stochastic: bool,
    /// No progress lines or bar (on stderr).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the sweep, prints it, writes the CSV if asked, and returns the points.
pub fn run(a: SweepArgs, out: &mut impl Write) -> Result<Vec<SweepPoint>, String> {
    if a.shard.is_some() && a.csv.is_some() {
        return Err("--csv is written by `codesign merge --csv` from the shards".into());
    }
    let evaluated = crate::workflow::sweep::run(&Sweep {
        policy: a.policy.clone(),
        blob: a.blob.clone(),
        task: a.task,
        morphology: a.morphology.clone(),
        sigmas: a.sigmas.clone(),
        episodes: a.episodes,
        horizon: a.horizon,
        seed: a
            .policy_seed
            .map_or(a.seed, crate::workflow::sweep::policy_seed_sweep),
        fidelity: a.fidelity,
        shard: a.shard,
        sampling: crate::eval::Sampling::from_flag(a.stochastic),
        quiet: a.quiet,
    })?;
    if let Some(shard) = a.shard {
        // One shard line per sigma.
        for (_, e) in &evaluated {
            let json =
                serde_json::to_string(&e.shard(a.episodes, shard)).map_err(|e| e.to_string())?;
            let _ = writeln!(out, "{json}");
        }
        return Ok(points(&evaluated));
    }
    let points = points(&evaluated);
    print(
        a.task.name(),
        a.episodes,
        &points,
        a.json,
        a.csv.as_deref(),
        out,
    )?;
    Ok(points)
}

/// Prints a sweep (JSON or a table), writes its CSV if asked, and returns its JSON.
pub fn print(
    task: &str,
    episodes: usize,
    points: &[SweepPoint],
    json: bool,
    csv_path: Option<&std::path::Path>,
    out: &mut impl Write,
) -> Result<serde_json::Value, String> {
    if let Some(path) = csv_path {
        write_atomically(path, csv(points).as_bytes()).map_err(|e| e.to_string())?;
    }
    let value = serde_json::json!({ "task": task, "points": points });
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if json {
        writeln!(out, "{value}")
    } else {
        let mut text = format!(
            "{task}: success vs disturbance sigma ({episodes} episodes each)\n  sigma  success  (95% CI)       mean MEE (J)\n"
        );
        for p in points {
            let r = &p.result;
            text.push_str(&format!(
                "  {:<5}  {:.3}    ({:.3}-{:.3})  {:.4}\n",
                p.sigma, r.success_rate, r.ci_low, r.ci_high, r.mean_mee
            ));
        }
        write!(out, "{text}")
    };
    Ok(value)
}
