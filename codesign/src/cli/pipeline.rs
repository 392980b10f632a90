//! `codesign pipeline`: the whole co-design in one command (`codesign::workflow::pipeline`):
//! train, search the design with MTBO, export the blob, evaluate it, sweep the disturbance,
//! write the report; resumable stage by stage.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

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
    /// report.html and figures/.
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
    /// on by default with `--budget paper`. Each costs another training run.
    #[arg(long)]
    pub ablations: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs (or continues) the pipeline and prints its summary.
pub fn run(a: PipelineArgs, out: &mut impl Write) -> Result<Summary, String> {
    let summary = crate::workflow::pipeline::run(
        &Pipeline {
            task: a.task,
            budget: a.budget,
            config: a.config,
            out: a.out,
            paper: a.paper,
            seed: a.seed,
            ablations: a.ablations,
            quiet: a.quiet,
        },
        out,
    )?;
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
