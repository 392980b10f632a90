//! `codesign pipeline`: the whole co-design in one command (`codesign::workflow::pipeline`):
//! train, search the design with MTBO, export the blob, evaluate it, sweep the disturbance,
//! write the report; resumable stage by stage.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use crate::cli::search_size::SearchSize;
use crate::runs::pipeline::Summary;
use crate::workflow::pipeline::{Budget, Pipeline};

/// What `pipeline` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct PipelineArgs {
    /// The task.
    #[arg(long, default_value = "vpush", value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// How much search and evaluation the run spends.
    #[arg(long, value_enum, default_value_t = Budget::Quick)]
    pub budget: Budget,
    /// JSON file overriding the task's training defaults (as `codesign train --config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder: train/, mtbo/, policy.blob, sweep.csv, summary.json, report.md,
    /// report.html and figures/; with the paper budget also train-*/ (the ablations),
    /// policies/ (the other seeds), table/, table-mean/ and comparison.md.
    #[arg(long, default_value = "runs/pipeline")]
    pub out: PathBuf,
    /// The paper's figures, drawn beside ours in the report (default: the ones shipped with
    /// codesign, `codesign/data/paper_results.json`).
    #[arg(long)]
    pub paper: Option<PathBuf>,
    /// Seed of training and search.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also train the paper's ablations (w/o MEE, w/o disturbance, both; into train-nomee/,
    /// train-nodist/, train-nomee-nodist/) and sweep each at the chosen design (sweep-*.csv);
    /// on by default with `--budget paper`. Each costs another training run. Panda-UPush has
    /// train-nomee/ only: the paper has no sweep for it.
    #[arg(long)]
    pub ablations: bool,
    /// The policy seeds of the paper budget's comparison: each is trained in the paper's four
    /// conditions (w/ and w/o MEE, w/ and w/o disturbance) for the table and the figures;
    /// Panda-UPush, whose paper figures have no sweep, w/ and w/o MEE only.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5")]
    pub seeds: Vec<u64>,
    /// Run only shard I of N of the paper budget's work (`I/N`): its share of the trainings,
    /// then, once every shard's trainings are done, its share of the searches and sweeps. A run
    /// without --shard afterwards does what is left and writes the tables, figures and report.
    #[arg(long, value_parser = crate::shard::parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// The size of every search (the pipeline's MTBO and the paper budget's tables; the test
    /// episodes are the tables'), e.g. small for a quick check of the paper budget's whole path.
    #[command(flatten)]
    pub size: SearchSize,
    /// Episodes per sigma of every sweep instead of the budget's (the paper budget's policy
    /// sweeps: per seed).
    #[arg(long)]
    pub sweep_episodes: Option<usize>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// The pipeline the arguments ask for.
fn pipeline(a: PipelineArgs) -> Result<Pipeline, String> {
    let mut seeds = a.seeds.clone();
    seeds.sort_unstable();
    seeds.dedup();
    if seeds.len() != a.seeds.len() || seeds.is_empty() {
        return Err(format!(
            "--seeds: give distinct seeds, at least one (got {:?})",
            a.seeds
        ));
    }
    let mut spend = a.budget.spend(a.task);
    a.size.check()?;
    if a.sweep_episodes == Some(0) {
        return Err("--sweep-episodes: must be at least 1".into());
    }
    let size = a.size;
    spend.iterations = size.iterations.unwrap_or(spend.iterations);
    spend.query_episodes = size.episodes.unwrap_or(spend.query_episodes);
    spend.sweep_episodes = a.sweep_episodes.unwrap_or(spend.sweep_episodes);
    if let Some(c) = &mut spend.comparison {
        c.iterations = size.iterations.or(c.iterations);
        c.query_episodes = size.episodes.or(c.query_episodes);
        c.test_episodes = size.test_episodes.or(c.test_episodes);
        c.sweep_episodes = a.sweep_episodes.unwrap_or(c.sweep_episodes);
    }
    Ok(Pipeline {
        task: a.task,
        budget: a.budget,
        spend,
        seeds: a.seeds,
        config: a.config,
        out: a.out,
        paper: a.paper,
        seed: a.seed,
        ablations: a.ablations,
        quiet: a.quiet,
    })
}

/// Runs shard `--shard` of the paper budget's work and says what it did and what it waits for.
pub fn run_shard(a: PipelineArgs, out: &mut impl Write) -> Result<(), String> {
    let shard = a.shard.expect("called with --shard");
    let p = pipeline(a)?;
    let done = crate::workflow::pipeline::run_shard(&p, shard, out)?;
    let (i, n) = shard;
    if done.waiting_for.is_empty() {
        let _ = writeln!(
            out,
            "shard {i}/{n}: {} trainings and {} searches, sweeps or own stages done; `codesign pipeline` with the same arguments and no --shard writes the tables, figures and report once every shard is done",
            done.trainings, done.items
        );
    } else {
        let _ = writeln!(
            out,
            "shard {i}/{n}: {} trainings done; its searches and sweeps wait for {} unfinished trainings of other shards (first: {}); run it again once they are done",
            done.trainings,
            done.waiting_for.len(),
            done.waiting_for[0].display()
        );
    }
    Ok(())
}

/// Runs (or continues) the pipeline and prints its summary.
pub fn run(a: PipelineArgs, out: &mut impl Write) -> Result<Summary, String> {
    let summary = crate::workflow::pipeline::run(&pipeline(a)?, out)?;
    let design: Vec<String> = summary
        .names
        .iter()
        .zip(&summary.morphology)
        .map(|(n, v)| format!("{n}={v:.4}"))
        .collect();
    let (b, r) = (&summary.blob, &summary.random_policy);
    let _ = writeln!(
        out,
        "{}: chosen design {}; blob success {:.3} (95% CI {:.3}-{:.3}) over {} episodes vs a random policy's {:.3}; mean MEE {:.4} J; blob {}; report {}",
        summary.task,
        design.join(" "),
        b.success_rate,
        b.ci_low,
        b.ci_high,
        b.episodes,
        r.success_rate,
        b.mean_mee,
        summary.blob_path,
        summary.report_path
    );
    Ok(summary)
}
