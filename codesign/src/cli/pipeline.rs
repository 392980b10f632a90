//! `codesign pipeline`: the whole co-design in one command. Trains the universal policy, searches
//! the morphology with MTBO, exports the blob with the chosen design, evaluates it (beside a
//! random policy on the same design) and sweeps the disturbance, then writes `summary.json`,
//! `report.md` and the plotted `report.html` (`codesign report`). With `--ablations` (the default
//! of `--budget paper`) it also trains the paper's ablations (w/o MEE, w/o disturbance, both) and
//! sweeps each at the chosen design, so the report draws all four curves of the paper's figure.
//!
//! Every stage lives in its own file or folder under `--out`; a rerun resumes an unfinished
//! stage, skips a finished one after checking it, and recomputes the (deterministic)
//! evaluations, so a pipeline killed anywhere and rerun ends with the same outputs.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use shared::blob::{MAX_BLOB_LEN, decode};
use shared::task::{Morphology, TaskId};

use super::evaluate;
use super::export::{self, ExportArgs};
use super::optimize::{self, OptimizeArgs};
use super::sweep::{self, SweepArgs, SweepPoint};
use super::train::{self, TrainArgs};

use crate::bo::Method;
use crate::bo::rollouts::EPISODES_PER_QUERY;
use crate::env::task::TaskEnvConfig;
use crate::eval::{EvalResult, RandomPolicy, evaluate as evaluate_policy};
use crate::io::{read_bounded, write_atomically};
use firmware_sim::Fidelity;

/// How much search and evaluation a pipeline run spends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Budget {
    /// The task's training defaults, 30 MTBO iterations, 100 episodes per sweep point.
    Quick,
    /// The task's search length (50, Scoop 30), 250 episodes per sweep point, the ablations.
    Paper,
}

impl Budget {
    /// The command-line name, as `summary.json` records it.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Quick => "quick",
            Budget::Paper => "paper",
        }
    }
}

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

/// One of the paper's ablations: trained like the main policy but without the MEE term or
/// without the disturbance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ablation {
    /// Its folder under the pipeline's (`sweep-<name>.csv` beside it).
    pub dir: &'static str,
    /// Trained with `w_E = 0`.
    pub no_mee: bool,
    /// Trained with sigma 0.
    pub no_disturbance: bool,
}

impl Ablation {
    /// The sweep CSV of the ablation's float policy at the chosen design.
    pub fn sweep_csv(&self) -> String {
        format!("sweep-{}.csv", self.dir.trim_start_matches("train-"))
    }
}

/// The paper's ablations, in the order its figure lists them after the full method.
pub const ABLATIONS: [Ablation; 3] = [
    Ablation {
        dir: "train-nomee",
        no_mee: true,
        no_disturbance: false,
    },
    Ablation {
        dir: "train-nodist",
        no_mee: false,
        no_disturbance: true,
    },
    Ablation {
        dir: "train-nomee-nodist",
        no_mee: true,
        no_disturbance: true,
    },
];

/// Episodes of the final evaluations (the blob, and the random baseline).
pub const TEST_EPISODES: usize = 250;

/// What the pipeline produced.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Task name.
    pub task: String,
    /// Budget name.
    pub budget: String,
    /// Parameter names and the chosen design.
    pub names: Vec<String>,
    /// The chosen design, physical units.
    pub morphology: Vec<f64>,
    /// The blob at the training fidelity, under the training disturbance, random shapes.
    pub blob: EvalResult,
    /// Uniform random actions on the same design and episodes.
    pub random_policy: EvalResult,
    /// The disturbance sweep of the blob.
    pub sweep: Vec<SweepPoint>,
    /// Rollouts MTBO used.
    pub search_rollouts: u64,
    /// Training steps.
    pub training_steps: u64,
    /// Files.
    pub blob_path: String,
    /// The report.
    pub report_path: String,
}

fn stage(out: &mut impl Write, quiet: bool, text: &str) {
    if !quiet {
        let _ = writeln!(out, "== {text}");
    }
}

/// Whether `path` holds a valid blob of `task` with `design`.
fn blob_is(path: &Path, task: TaskId, design: &[f64]) -> bool {
    let Ok(bytes) = read_bounded(path, MAX_BLOB_LEN, "policy blob") else {
        return false;
    };
    decode(&bytes).is_ok_and(|b| b.task() == task && b.morphology.values() == design)
}

/// Runs (or continues) the pipeline and prints its summary.
pub fn run(a: PipelineArgs, out: &mut impl Write) -> Result<Summary, String> {
    let task = a.task;
    let quick = a.budget == Budget::Quick;
    let (iterations, sweep_episodes) = if quick {
        (30, 100)
    } else {
        (task.spec().design_iterations as usize, 250)
    };
    crate::io::create_dir(&a.out).map_err(|e| e.to_string())?;

    let train_dir = a.out.join("train");
    let checkpoint = train_dir.join(train::CHECKPOINT);
    stage(out, a.quiet, &format!("train: {}", train_dir.display()));
    let trained = train::run(TrainArgs {
        task,
        steps: None,
        seed: a.seed,
        sigma: None,
        no_mee: false,
        config: a.config.clone(),
        out: train_dir.clone(),
        resume: checkpoint.exists(),
        envs: None,
        checkpoint_every: None,
        quiet: a.quiet,
    })?;

    let search_dir = a.out.join("mtbo");
    stage(
        out,
        a.quiet,
        &format!(
            "search (MTBO, {iterations} iterations): {}",
            search_dir.display()
        ),
    );
    let mut sink = std::io::sink();
    let best = optimize::run(
        OptimizeArgs {
            task,
            policy: checkpoint.clone(),
            method: Method::Mtbo,
            iterations: Some(iterations),
            episodes: EPISODES_PER_QUERY,
            sigma: None,
            seed: a.seed,
            no_mee: false,
            out: search_dir.clone(),
            resume: search_dir.join(optimize::STATE).exists(),
            test_episodes: crate::bo::rollouts::REEVALUATION_EPISODES,
            quiet: a.quiet,
            shard: None,
        },
        &mut sink,
    )?;

    let blob_path = a.out.join("policy.blob");
    stage(out, a.quiet, &format!("export: {}", blob_path.display()));
    if !blob_is(&blob_path, task, &best.morphology) {
        export::run(
            ExportArgs {
                policy: checkpoint.clone(),
                morphology: None,
                from_optimize: Some(search_dir.clone()),
                out: blob_path.clone(),
                states: 10_000,
                episodes: 200,
                seed: 7,
            },
            &mut sink,
        )?;
    }

    stage(
        out,
        a.quiet,
        "evaluate the blob and a random policy on the chosen design",
    );
    let blob = evaluate::run(
        evaluate::EvaluateArgs {
            policy: None,
            blob: Some(blob_path.clone()),
            task,
            morphology: None,
            shape: None,
            episodes: TEST_EPISODES,
            sigma: None,
            seed: 12345,
            fidelity: Fidelity::Kinematic,
            json: false,
            shard: None,
        },
        &mut sink,
    )?;
    let mut world = TaskEnvConfig::new(task);
    world.morphology =
        Some(Morphology::new(task, &best.morphology).map_err(|e| format!("chosen design: {e}"))?);
    let random_policy = evaluate_policy(
        &RandomPolicy {
            actions: task.spec().actions.len(),
            seed: a.seed,
        },
        &world,
        TEST_EPISODES,
        12345,
    );

    stage(out, a.quiet, "disturbance sweep");
    let sweep_csv = a.out.join("sweep.csv");
    let sweep = sweep::run(
        SweepArgs {
            policy: None,
            blob: Some(blob_path.clone()),
            task,
            morphology: None,
            sigmas: None,
            episodes: sweep_episodes,
            seed: 12345,
            fidelity: Fidelity::Kinematic,
            csv: Some(sweep_csv),
            json: false,
            shard: None,
        },
        &mut sink,
    )?;

    if a.ablations || !quick {
        for ab in ABLATIONS {
            let dir = a.out.join(ab.dir);
            let ckpt = dir.join(train::CHECKPOINT);
            stage(out, a.quiet, &format!("ablation: train {}", dir.display()));
            train::run(TrainArgs {
                task,
                steps: None,
                seed: a.seed,
                sigma: ab.no_disturbance.then_some(0.0),
                no_mee: ab.no_mee,
                config: a.config.clone(),
                out: dir.clone(),
                resume: ckpt.exists(),
                envs: None,
                checkpoint_every: None,
                quiet: a.quiet,
            })?;
            stage(out, a.quiet, &format!("ablation: sweep {}", ab.sweep_csv()));
            sweep::run(
                SweepArgs {
                    policy: Some(ckpt),
                    blob: None,
                    task,
                    morphology: Some(best.morphology.clone()),
                    sigmas: None,
                    episodes: sweep_episodes,
                    seed: 12345,
                    fidelity: Fidelity::Kinematic,
                    csv: Some(a.out.join(ab.sweep_csv())),
                    json: false,
                    shard: None,
                },
                &mut sink,
            )?;
        }
    }

    let report_path = a.out.join("report.html");
    let summary = Summary {
        task: task.name().to_string(),
        budget: a.budget.name().to_string(),
        names: best.names.clone(),
        morphology: best.morphology.clone(),
        blob,
        random_policy,
        sweep,
        search_rollouts: best.rollouts,
        training_steps: trained.state.global_step,
        blob_path: blob_path.display().to_string(),
        report_path: report_path.display().to_string(),
    };
    let json = serde_json::to_vec_pretty(&summary).map_err(|e| e.to_string())?;
    write_atomically(&a.out.join("summary.json"), &json).map_err(|e| e.to_string())?;
    write_atomically(&a.out.join("report.md"), report(&summary).as_bytes())
        .map_err(|e| e.to_string())?;
    stage(out, a.quiet, "report");
    super::report::run(
        super::report::ReportArgs {
            dir: a.out.clone(),
            paper: a.paper.clone(),
            table: None,
            compare: vec![],
        },
        &mut sink,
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
        "{task}: chosen design {}; blob success {:.3} (95% CI {:.3}-{:.3}) over {} episodes vs a random policy's {:.3}; mean MEE {:.4} J; blob {}; report {}",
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

/// The report as Markdown.
pub fn report(s: &Summary) -> String {
    let mut r = format!(
        "# CageCoOpt pipeline: {} ({} budget)\n\n\
         Universal policy trained for {} steps; MTBO used {} rollouts.\n\n\
         ## Chosen design\n\n| parameter | value |\n|---|---|\n",
        s.task, s.budget, s.training_steps, s.search_rollouts
    );
    for (n, v) in s.names.iter().zip(&s.morphology) {
        r.push_str(&format!("| {n} | {v:.5} |\n"));
    }
    let row = |name: &str, e: &EvalResult| {
        format!(
            "| {name} | {:.3} | {:.3}-{:.3} | {} | {:.4} |\n",
            e.success_rate, e.ci_low, e.ci_high, e.episodes, e.mean_mee
        )
    };
    r.push_str(
        "\n## Success under the training disturbance (random shapes)\n\n\
         | policy | success | 95% CI | episodes | mean MEE (J) |\n|---|---|---|---|---|\n",
    );
    r.push_str(&row("int8 blob", &s.blob));
    r.push_str(&row("random actions", &s.random_policy));
    r.push_str(
        "\n## Disturbance sweep (int8 blob)\n\n| sigma | success | 95% CI | mean MEE (J) |\n|---|---|---|---|\n",
    );
    for p in &s.sweep {
        r.push_str(&format!(
            "| {} | {:.3} | {:.3}-{:.3} | {:.4} |\n",
            p.sigma, p.result.success_rate, p.result.ci_low, p.result.ci_high, p.result.mean_mee
        ));
    }
    r.push_str(&format!("\nBlob: `{}`\n", s.blob_path));
    r
}
