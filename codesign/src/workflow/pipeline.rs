//! The whole co-design as one workflow of library calls. Trains the universal policy, searches
//! the morphology with MTBO, exports the blob with the chosen design, evaluates it (beside a
//! random policy on the same design) and sweeps the disturbance, then writes `summary.json`,
//! `report.md` and the plotted `report.html` (`workflow::report`). With `--ablations` (the default
//! of `--budget paper`) it also trains the paper's ablations (w/o MEE, w/o disturbance, both) and
//! sweeps each at the chosen design, so the report draws all four curves of the paper's figure
//! (Panda-UPush, which the paper does not sweep: w/o MEE only, for its table).
//!
//! Every stage lives in its own file or folder under `--out`; a rerun resumes an unfinished
//! stage, skips a finished one after checking it, and recomputes the (deterministic)
//! evaluations, so a pipeline killed anywhere and rerun ends with the same outputs.

use std::io::Write;
use std::path::{Path, PathBuf};

use firmware_sim::Fidelity;
use shared::blob::{MAX_BLOB_LEN, decode};
use shared::task::{Morphology, TaskId};

use crate::bo::Method;
use crate::bo::rollouts::{episodes_per_query, test_episodes};
use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::Sampling;
use crate::eval::{RandomPolicy, evaluate as evaluate_policy};
use crate::io::{read_bounded, write_atomically};
use crate::runs::optimize::STATE;
use crate::runs::pipeline::{self, Summary, markdown};
use crate::runs::sweep::{SweepPoint, csv};
use crate::runs::train::{CHECKPOINT, evaluated_policy};
use crate::workflow::comparison::{self, ComparisonSpend};
use crate::workflow::evaluate::{self, Evaluation};
use crate::workflow::export::{self, Export};
use crate::workflow::optimize::{self, Search};
use crate::workflow::report::{self, Report};
use crate::workflow::sweep::{self, Sweep};
use crate::workflow::train::{self, Training};

/// How much search and evaluation a pipeline run spends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Budget {
    /// A check that every stage runs and writes its files, quickly (with a short training from
    /// `--config`): 5 MTBO iterations, 20 episodes per sweep point and per final
    /// evaluation. Its figures say nothing about the design.
    Smoke,
    /// The task's training defaults, 30 MTBO iterations, 100 episodes per sweep point.
    Quick,
    /// The task's search length (50, Scoop 30), 250 episodes per sweep point, the ablations,
    /// and the paper's comparison: every `--seeds` policy in the task's conditions, the table of
    /// MTBO, BO and GA with sampled and with mean actions, every policy's sweep at the paper's
    /// sigmas, the pooled sweep figure and the training curves over seeds.
    Paper,
}

/// What a [`Budget`] spends, stage by stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Spend {
    /// MTBO iterations.
    pub iterations: usize,
    /// Episodes per MTBO query.
    pub query_episodes: usize,
    /// Episodes per disturbance level of each sweep.
    pub sweep_episodes: usize,
    /// Episodes of the final evaluations (the blob, and the random baseline).
    pub final_episodes: usize,
    /// Rollout states `export` measures the int8 error over, and its float-against-int8
    /// evaluation episodes.
    pub export: (usize, usize),
    /// The paper's comparison over policy seeds (`workflow::comparison`): the paper budget's.
    pub comparison: Option<ComparisonSpend>,
}

impl Budget {
    /// The command-line name, as `summary.json` records it.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Smoke => "smoke",
            Budget::Quick => "quick",
            Budget::Paper => "paper",
        }
    }

    /// What this budget spends on `task`.
    pub fn spend(self, task: TaskId) -> Spend {
        let full = Spend {
            iterations: task.spec().design_iterations as usize,
            query_episodes: episodes_per_query(Method::Mtbo),
            sweep_episodes: 250,
            final_episodes: TEST_EPISODES,
            export: (10_000, 200),
            comparison: Some(ComparisonSpend::PAPER),
        };
        match self {
            Budget::Smoke => Spend {
                iterations: 5,
                query_episodes: 5,
                sweep_episodes: 20,
                final_episodes: 20,
                export: (2_000, 20),
                comparison: None,
            },
            // The quick budget halves the authors' episodes per MTBO query.
            Budget::Quick => Spend {
                iterations: 30,
                query_episodes: full.query_episodes / 2,
                sweep_episodes: 100,
                comparison: None,
                ..full
            },
            Budget::Paper => full,
        }
    }
}

/// One pipeline run: the task, the budget, and its folder.
#[derive(Clone, Debug)]
pub struct Pipeline {
    /// The task.
    pub task: TaskId,
    /// The budget's name, as `summary.json` records it.
    pub budget: Budget,
    /// What the run spends: `budget.spend(task)`, or less for a test.
    pub spend: Spend,
    /// The policy seeds of the paper's comparison (with a spend that has one).
    pub seeds: Vec<u64>,
    /// JSON file overriding the task's training defaults (as `codesign train --config`).
    pub config: Option<PathBuf>,
    /// The run's folder (`crate::runs::pipeline` names its contents).
    pub out: PathBuf,
    /// The paper's figures for the report; `None`: the ones shipped with codesign.
    pub paper: Option<PathBuf>,
    /// Seed of training and search.
    pub seed: u64,
    /// Also train and sweep the paper's ablations (always with the paper comparison).
    pub ablations: bool,
    /// No progress bars or stage lines.
    pub quiet: bool,
}

/// Episodes of the final evaluations (the blob, and the random baseline).
pub const TEST_EPISODES: usize = 250;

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

/// Runs `s` and writes its CSV to `path` atomically; returns the points.
fn sweep_to_csv(s: &Sweep, path: &Path) -> Result<Vec<SweepPoint>> {
    let points = sweep::points(&sweep::run(s)?);
    write_atomically(path, csv(&points).as_bytes())?;
    Ok(points)
}

/// Runs (or continues) the pipeline; each stage's name goes to `log` as it starts (unless
/// quiet). With the paper's comparison, its trainings come first and its tables and figures
/// last, and the report shows them. Returns the summary it wrote.
pub fn run(a: &Pipeline, log: &mut impl Write) -> Result<Summary> {
    crate::io::create_dir(&a.out)?;
    if a.spend.comparison.is_some() {
        comparison::run_trainings(a, log)?;
    }
    let summary = own_stages(a, log)?;
    let table = match &a.spend.comparison {
        Some(spend) => {
            comparison::finish(a, spend, log)?;
            Some(a.out.join(pipeline::TABLE))
        }
        None => None,
    };
    stage(log, a.quiet, "report");
    report::run(&Report {
        dir: a.out.clone(),
        paper: a.paper.clone(),
        table,
        compare: vec![],
    })?;
    Ok(summary)
}

/// Runs shard `(i, n)`'s share of a pipeline with the paper's comparison
/// (`workflow::comparison::run_shard`; the pipeline's own stages are one of its items). A run
/// without a shard afterwards does what is left, writes the tables, figures and the report.
pub fn run_shard(
    a: &Pipeline,
    shard: (usize, usize),
    log: &mut impl Write,
) -> Result<comparison::ShardDone> {
    let Some(spend) = a.spend.comparison else {
        return Err(Error::setting(
            "--shard",
            " needs the paper budget: only its comparison over policy seeds is split into shards",
        ));
    };
    crate::io::create_dir(&a.out)?;
    comparison::run_shard(a, &spend, shard, |log| own_stages(a, log).map(|_| ()), log)
}

/// The pipeline's own stages for its seed: train, search, export, evaluate, sweep, ablations,
/// `summary.json` and `report.md`.
fn own_stages(a: &Pipeline, log: &mut impl Write) -> Result<Summary> {
    let task = a.task;
    let Spend {
        iterations,
        query_episodes,
        sweep_episodes,
        final_episodes,
        export: (export_states, export_episodes),
        comparison,
    } = a.spend;
    crate::io::create_dir(&a.out)?;

    let train_dir = a.out.join(pipeline::TRAIN);
    let checkpoint = train_dir.join(CHECKPOINT);
    stage(log, a.quiet, &format!("train: {}", train_dir.display()));
    let trained = train::run(&Training {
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

    // The policy that stands for the run: its end, or for Panda-UPush its best, as the authors'.
    let policy = evaluated_policy(&train_dir, task)?;
    let search_dir = a.out.join(pipeline::SEARCH);
    stage(
        log,
        a.quiet,
        &format!(
            "search (MTBO, {iterations} iterations): {}",
            search_dir.display()
        ),
    );
    let best = optimize::run(&Search {
        task,
        policy: policy.clone(),
        method: Method::Mtbo,
        iterations: Some(iterations),
        episodes: query_episodes,
        sigma: None,
        seed: a.seed,
        no_mee: false,
        out: search_dir.clone(),
        resume: search_dir.join(STATE).exists(),
        test_episodes: test_episodes(Method::Mtbo),
        // The search scores designs as the runtime will run them: with the mean action.
        sampling: Sampling::Mean,
        quiet: a.quiet,
        shard: None,
    })?;

    let blob_path = a.out.join(pipeline::BLOB);
    stage(log, a.quiet, &format!("export: {}", blob_path.display()));
    if !blob_is(&blob_path, task, &best.morphology) {
        export::run(&Export {
            policy: policy.clone(),
            morphology: None,
            from_optimize: Some(search_dir.clone()),
            out: blob_path.clone(),
            states: export_states,
            episodes: export_episodes,
            seed: 7,
            bound: export::ERROR_BOUND,
            accept_error: false,
            quiet: a.quiet,
        })?;
    }

    stage(
        log,
        a.quiet,
        "evaluate the blob and a random policy on the chosen design",
    );
    let blob = evaluate::run(&Evaluation {
        policy: None,
        blob: Some(blob_path.clone()),
        task,
        morphology: None,
        shape: None,
        episodes: final_episodes,
        sigma: None,
        horizon: None,
        seed: 12345,
        fidelity: Fidelity::Kinematic,
        controller: false,
        shard: None,
        sampling: Sampling::Mean,
        quiet: a.quiet,
    })?
    .result;
    let mut world = TaskEnvConfig::new(task);
    world.morphology = Some(Morphology::new(task, &best.morphology).map_err(|e| {
        Error::file(
            search_dir.join(crate::runs::optimize::BEST),
            format!("chosen design: {e}"),
        )
    })?);
    let random_policy = evaluate_policy(
        &RandomPolicy {
            actions: task.spec().actions.len(),
            seed: a.seed,
        },
        &world,
        final_episodes,
        12345,
    );

    stage(log, a.quiet, "disturbance sweep");
    let sweep_csv = a.out.join(pipeline::SWEEP);
    let sweep = sweep_to_csv(
        &Sweep {
            policy: None,
            blob: Some(blob_path.clone()),
            task,
            morphology: None,
            sigmas: None,
            episodes: sweep_episodes,
            horizon: None,
            seed: 12345,
            fidelity: Fidelity::Kinematic,
            shard: None,
            sampling: Sampling::Mean,
            quiet: a.quiet,
        },
        &sweep_csv,
    )?;

    if a.ablations || comparison.is_some() {
        for ab in pipeline::ablations(task) {
            let dir = a.out.join(ab.dir);
            let ckpt = dir.join(CHECKPOINT);
            stage(log, a.quiet, &format!("ablation: train {}", dir.display()));
            train::run(&Training {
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
            stage(log, a.quiet, &format!("ablation: sweep {}", ab.sweep_csv()));
            sweep_to_csv(
                &Sweep {
                    policy: Some(evaluated_policy(&dir, task)?),
                    blob: None,
                    task,
                    morphology: Some(best.morphology.clone()),
                    sigmas: None,
                    episodes: sweep_episodes,
                    horizon: None,
                    seed: 12345,
                    fidelity: Fidelity::Kinematic,
                    shard: None,
                    sampling: Sampling::Mean,
                    quiet: a.quiet,
                },
                &a.out.join(ab.sweep_csv()),
            )?;
        }
    }

    let report_path = a.out.join(pipeline::REPORT_HTML);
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
    let json = serde_json::to_vec_pretty(&summary)
        .map_err(|e| Error::file(a.out.join(pipeline::SUMMARY), e))?;
    write_atomically(&a.out.join(pipeline::SUMMARY), &json)?;
    write_atomically(
        &a.out.join(pipeline::REPORT_MD),
        markdown(&summary).as_bytes(),
    )?;
    Ok(summary)
}
