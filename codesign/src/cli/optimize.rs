//! `codesign optimize`: the upper level. Searches the morphology for a trained universal policy
//! with MTBO, BO, GA or random search; saves `state.json` (everything needed to resume) and
//! `history.csv` (every query) atomically after every iteration; at the end re-evaluates the
//! recommended design and writes `best.json`, which `codesign export --from-optimize` reads.

use std::io::Write;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use shared::task::{Morphology, TaskId};

use super::{parse_method, parse_task};
use crate::bo::rollouts::{RolloutObjective, design_values};
use crate::bo::{Method, OptConfig, OptState};
use crate::env::task::TaskEnvConfig;
use crate::eval::{EvalResult, FloatPolicy, evaluate};
use crate::io::{create_dir, read_bounded, write_atomically};
use crate::ppo::train::derive_seed;

/// The files of an optimisation folder.
pub const STATE: &str = "state.json";
/// Every query, one row each.
pub const HISTORY: &str = "history.csv";
/// The final recommendation and its re-evaluation.
pub const BEST: &str = "best.json";

/// What `optimize` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct OptimizeArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = parse_task)]
    pub task: TaskId,
    /// Checkpoint of a `train` run.
    #[arg(long)]
    pub policy: PathBuf,
    /// mtbo (one (design, shape) pair per iteration), bo or random (one design, every shape),
    /// ga (a population of 4 designs, every shape).
    #[arg(long, default_value = "mtbo", value_parser = parse_method)]
    pub method: Method,
    /// Iterations (GA: generations); default the task's (50, Scoop 30).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Episodes per (design, shape) evaluation.
    #[arg(long, default_value_t = crate::bo::rollouts::EPISODES_PER_QUERY)]
    pub episodes: usize,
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
    /// Episodes of the final re-evaluation of the best design (random shapes).
    #[arg(long, default_value_t = crate::bo::rollouts::REEVALUATION_EPISODES)]
    pub test_episodes: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The saved state of an optimisation: what it runs on and the search itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeRun {
    /// Task name.
    pub task: String,
    /// The policy checkpoint, as given.
    pub policy: String,
    /// CRC-32 of the checkpoint file, so a resume cannot silently switch policies.
    pub policy_crc32: u32,
    /// Disturbance sigma of the rollouts.
    pub sigma: f64,
    /// Episodes per (design, shape) evaluation.
    pub episodes: usize,
    /// Whether the score includes the MEE term.
    pub with_mee: bool,
    /// The search.
    pub search: OptState,
}

/// The recommendation at the end of a search, re-evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Task name.
    pub task: String,
    /// Method name.
    pub method: Method,
    /// Parameter names, schema order.
    pub names: Vec<String>,
    /// The design, physical units.
    pub morphology: Vec<f64>,
    /// The surrogate's (or observed) value of the design.
    pub value: f64,
    /// Rollouts the search used.
    pub rollouts: u64,
    /// Rollouts to convergence (see `codesign::bo`).
    pub rollouts_to_convergence: u64,
    /// Re-evaluation on random shapes under the search's disturbance.
    pub test: EvalResult,
    /// Its sigma.
    pub sigma: f64,
}

fn state_error(path: &Path) -> impl Fn(String) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

/// Reads an optimisation's `state.json`.
pub fn load_run(dir: &Path) -> Result<OptimizeRun, String> {
    let path = dir.join(STATE);
    let bytes = read_bounded(&path, 256 << 20, "optimisation state").map_err(|e| e.to_string())?;
    serde_json::from_slice(&bytes).map_err(|e| state_error(&path)(e.to_string()))
}

/// Reads an optimisation's `best.json`.
pub fn load_best(dir: &Path) -> Result<Best, String> {
    let path = dir.join(BEST);
    let bytes = read_bounded(&path, 1 << 20, "optimisation result").map_err(|e| e.to_string())?;
    let best: Best =
        serde_json::from_slice(&bytes).map_err(|e| state_error(&path)(e.to_string()))?;
    let task: TaskId = best
        .task
        .parse()
        .map_err(|_| state_error(&path)(format!("field task: unknown task '{}'", best.task)))?;
    Morphology::new(task, &best.morphology)
        .map_err(|e| state_error(&path)(format!("field morphology: {e}")))?;
    Ok(best)
}

/// `history.csv`: one row per query.
pub fn history_csv(task: TaskId, state: &OptState) -> String {
    let spec = task.spec();
    let names: Vec<&str> = spec.morphology.iter().map(|p| p.name).collect();
    let mut csv = String::from("iteration,query,");
    for n in &names {
        csv.push_str(n);
        csv.push(',');
    }
    csv.push_str("shape,valid,score,success,mean_mee,rollouts_total,");
    for n in &names {
        csv.push_str("best_");
        csv.push_str(n);
        csv.push(',');
    }
    csv.push_str("best_value\n");
    let mut total = 0;
    for it in &state.iterations {
        for (q, query) in it.queries.iter().enumerate() {
            total += query.outcome.rollouts;
            let mut row = format!("{},{q},", it.index);
            for v in design_values(task, &query.design) {
                row.push_str(&format!("{v:.6},"));
            }
            let shape = query.shape.map_or("all", |h| spec.shapes[h].name);
            row.push_str(&format!(
                "{shape},{},{:.6},{:.4},{:.6},{total},",
                query.valid, query.outcome.score, query.outcome.success, query.outcome.mean_mee
            ));
            for v in design_values(task, &it.best_design) {
                row.push_str(&format!("{v:.6},"));
            }
            row.push_str(&format!("{:.6}\n", it.best_value));
            csv.push_str(&row);
        }
    }
    csv
}

fn save(dir: &Path, task: TaskId, run: &OptimizeRun) -> Result<(), String> {
    let json = serde_json::to_vec(run).map_err(|e| e.to_string())?;
    write_atomically(&dir.join(STATE), &json).map_err(|e| e.to_string())?;
    write_atomically(
        &dir.join(HISTORY),
        history_csv(task, &run.search).as_bytes(),
    )
    .map_err(|e| e.to_string())
}

/// Runs (or resumes) `optimize`, prints a summary, and returns the result.
pub fn run(a: OptimizeArgs, out: &mut impl Write) -> Result<Best, String> {
    let bytes = read_bounded(&a.policy, crate::ppo::checkpoint::MAX_LEN, "checkpoint")
        .map_err(|e| e.to_string())?;
    let policy_crc32 = shared::blob::crc32(&bytes);
    let c = crate::ppo::checkpoint::Checkpoint::decode(&bytes)
        .map_err(|e| format!("{}: {e}", a.policy.display()))?;
    let task = c.task().map_err(|e| e.to_string())?;
    if task != a.task {
        return Err(format!(
            "{}: the policy is for {task}, not {}",
            a.policy.display(),
            a.task
        ));
    }
    if a.episodes == 0 || a.test_episodes == 0 {
        return Err("--episodes and --test-episodes must be at least 1".into());
    }
    let sigma = match a.sigma {
        Some(s) => super::args::sigma(s)?,
        None => c.env.sigma,
    };
    create_dir(&a.out).map_err(|e| e.to_string())?;
    let state_path = a.out.join(STATE);
    let mut run = if a.resume {
        let run = load_run(&a.out)?;
        let mismatch = |what: &str| {
            format!(
                "{}: the saved search has another {what}; rerun without --resume into a new --out",
                state_path.display()
            )
        };
        if run.task != task.name() {
            return Err(mismatch("task"));
        }
        if run.policy_crc32 != policy_crc32 {
            return Err(mismatch("policy (its checkpoint's CRC-32 differs)"));
        }
        if run.search.config.method != a.method {
            return Err(mismatch("method"));
        }
        if run.search.config.seed != a.seed
            || run.sigma != sigma
            || run.episodes != a.episodes
            || run.with_mee == a.no_mee
        {
            return Err(mismatch("seed, sigma, episodes or MEE setting"));
        }
        run
    } else {
        if state_path.exists() {
            return Err(format!(
                "{} already holds a search: pass --resume to continue it, or choose another --out",
                a.out.display()
            ));
        }
        let iterations = a
            .iterations
            .unwrap_or(task.spec().design_iterations as usize);
        let spec = task.spec();
        let search = OptState::new(
            OptConfig::new(a.method, iterations, a.seed),
            spec.morphology.len(),
            spec.shapes.len(),
        )?;
        OptimizeRun {
            task: task.name().to_string(),
            policy: a.policy.display().to_string(),
            policy_crc32,
            sigma,
            episodes: a.episodes,
            with_mee: !a.no_mee,
            search,
        }
    };
    let mut world = TaskEnvConfig::new(task);
    world.mee_weight = c.env.mee_weight;
    world.horizon = c.env.horizon;
    world.sigma = sigma;
    let policy = FloatPolicy {
        agent: &c.state.agent,
        obs_stats: &c.state.obs_stats,
    };
    let objective = RolloutObjective::new(&policy, world.clone(), a.episodes, run.with_mee);
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(run.search.config.iterations as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} iterations eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(run.search.iterations.len() as u64);
    save(&a.out, task, &run)?;
    while !run.search.finished() {
        let it = run.search.step(&objective)?;
        bar.set_message(format!(
            "best {:.3}, {} rollouts",
            it.best_value, it.rollouts_total
        ));
        bar.inc(1);
        save(&a.out, task, &run)?;
    }
    bar.finish_and_clear();
    let last = run.search.best().ok_or("the search ran no iteration")?;
    let morphology = design_values(task, &last.best_design);
    let mut test_world = world;
    test_world.morphology = Some(
        Morphology::new(task, &morphology).map_err(|e| format!("the recommended design: {e}"))?,
    );
    let test = evaluate(
        &policy,
        &test_world,
        a.test_episodes,
        derive_seed(a.seed, u64::MAX, 0),
    );
    let best = Best {
        task: task.name().to_string(),
        method: a.method,
        names: task
            .spec()
            .morphology
            .iter()
            .map(|p| p.name.to_string())
            .collect(),
        morphology,
        value: last.best_value,
        rollouts: run.search.rollouts(),
        rollouts_to_convergence: run.search.rollouts_to_convergence().unwrap_or(0),
        test,
        sigma,
    };
    let json = serde_json::to_vec_pretty(&best).map_err(|e| e.to_string())?;
    write_atomically(&a.out.join(BEST), &json).map_err(|e| e.to_string())?;
    let values: Vec<String> = best
        .names
        .iter()
        .zip(&best.morphology)
        .map(|(n, v)| format!("{n}={v:.4}"))
        .collect();
    let _ = writeln!(
        out,
        "{task} {}: best design {} (value {:.4}); test success {:.3} (95% CI {:.3}-{:.3}, {} episodes, sigma {sigma}), mean MEE {:.4} J; {} rollouts, {} to convergence; {}",
        a.method,
        values.join(" "),
        best.value,
        test.success_rate,
        test.ci_low,
        test.ci_high,
        test.episodes,
        test.mean_mee,
        best.rollouts,
        best.rollouts_to_convergence,
        a.out.join(BEST).display()
    );
    Ok(best)
}
