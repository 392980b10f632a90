//! `codesign table`: the paper's comparison of MTBO, BO and GA, each with policies trained with
//! and without MEE (and scoring with and without it), over several policy seeds.
//!
//! Q of one search is the mean test success rate, under disturbance, of the recommended designs
//! of its last five iterations (each re-evaluated on `--test-episodes` episodes of random shapes);
//! the table gives the mean and the population standard deviation of Q over the policy seeds.
//! N_roll is the mean over every search of a method of its rollouts to convergence (defined in
//! `codesign::bo`). Every search is a `codesign optimize` folder under `--out`, resumed if it is
//! there, so a stopped table continues where it stopped.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use shared::task::{Morphology, TaskId};

use super::optimize::{self, OptimizeArgs};
use crate::bo::Method;
use crate::bo::rollouts::design_values;
use crate::env::task::TaskEnvConfig;
use crate::eval::{FloatPolicy, evaluate};
use crate::io::{read_bounded, write_atomically};
use crate::paper::PaperFigures;
use crate::stats::mean_std;
use shared::rng::derive_seed;

/// Iterations whose recommendations Q averages.
pub const LAST_ITERATIONS: usize = 5;

/// What `table` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct TableArgs {
    /// The task.
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Checkpoints of policies trained with MEE, one per seed (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub mee_policies: Vec<PathBuf>,
    /// Checkpoints of policies trained with --no-mee, one per seed (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub no_mee_policies: Vec<PathBuf>,
    /// Methods to compare.
    #[arg(long, value_delimiter = ',', default_value = "mtbo,bo,ga", value_parser = str::parse::<Method>)]
    pub methods: Vec<Method>,
    /// Iterations per search (default: the task's).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Episodes per (design, shape) evaluation.
    #[arg(long, default_value_t = crate::bo::rollouts::EPISODES_PER_QUERY)]
    pub episodes: usize,
    /// Test episodes per recommended design (random shapes).
    #[arg(long, default_value_t = 100)]
    pub test_episodes: usize,
    /// Disturbance sigma (default: each policy's training sigma).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Seed of the first policy's searches (the k-th policy's use seed + k).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Folder of the searches (one `optimize` folder each, resumed when present).
    #[arg(long)]
    pub out: PathBuf,
    /// The paper's figures, printed beside ours (default: the ones shipped with codesign,
    /// `codesign/data/paper_results.json`; a file of the same form replaces them).
    #[arg(long)]
    pub paper: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Q of one search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchQ {
    /// The search folder.
    pub dir: String,
    /// Test success rate of each of the last recommendations.
    pub success: Vec<f64>,
    /// Their mean.
    pub q: f64,
    /// Rollouts to convergence.
    pub rollouts_to_convergence: u64,
    /// Rollouts the whole search used.
    pub rollouts: u64,
    /// Iterations of the search, test episodes and sigma the Q was measured with (the cache key).
    pub key: (usize, usize, f64),
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Method.
    pub method: Method,
    /// With MEE (policies and score).
    pub with_mee: bool,
    /// Mean of Q over policy seeds.
    pub q_mean: f64,
    /// Population standard deviation of Q over policy seeds.
    pub q_std: f64,
    /// Each seed's search.
    pub searches: Vec<SearchQ>,
    /// The paper's Q (mean, std), if it reports this cell.
    pub paper: Option<(f64, f64)>,
}

/// The rollout figures of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NRoll {
    /// The method.
    pub method: Method,
    /// Mean rollouts to convergence over its searches.
    pub ours: f64,
    /// The paper's.
    pub paper: Option<f64>,
    /// Mean rollouts of a whole search.
    pub total: f64,
}

/// The whole table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Task name.
    pub task: String,
    /// Rows, method-major.
    pub rows: Vec<Row>,
    /// Per method: N_roll (ours, the paper's) and the mean rollouts of a whole search.
    pub n_roll: Vec<NRoll>,
    /// Episodes per query, test episodes, sigma of the tests.
    pub episodes: usize,
    /// Test episodes per recommendation.
    pub test_episodes: usize,
}

/// Q of the search in `dir` (cached in `dir/q.json`).
fn search_q(
    dir: &Path,
    policy: &Path,
    task: TaskId,
    test_episodes: usize,
    sigma: f64,
    seed: u64,
) -> Result<SearchQ, String> {
    let run = optimize::load_run(dir)?;
    let key = (run.search.iterations.len(), test_episodes, sigma);
    let cache = dir.join("q.json");
    if let Ok(bytes) = read_bounded(&cache, 1 << 20, "Q cache")
        && let Ok(q) = serde_json::from_slice::<SearchQ>(&bytes)
        && q.key == key
    {
        return Ok(q);
    }
    let c = super::train::load_checkpoint(policy)?;
    let policy = FloatPolicy {
        agent: &c.state.agent,
        obs_stats: &c.state.obs_stats,
    };
    let mut world = TaskEnvConfig::new(task);
    world.mee_weight = c.env.mee_weight;
    world.horizon = c.env.horizon;
    world.sigma = sigma;
    let its = &run.search.iterations;
    let last = &its[its.len().saturating_sub(LAST_ITERATIONS)..];
    let mut success = Vec::new();
    for (k, it) in last.iter().enumerate() {
        let mut w = world.clone();
        w.morphology = Some(
            Morphology::new(task, &design_values(task, &it.best_design))
                .map_err(|e| format!("{}: iteration {}: {e}", dir.display(), it.index))?,
        );
        success.push(
            evaluate(&policy, &w, test_episodes, derive_seed(seed, 7, k as u64)).success_rate,
        );
    }
    let q = SearchQ {
        dir: dir.display().to_string(),
        q: success.iter().sum::<f64>() / success.len().max(1) as f64,
        success,
        rollouts_to_convergence: run.search.rollouts_to_convergence().unwrap_or(0),
        rollouts: run.search.rollouts(),
        key,
    };
    let json = serde_json::to_vec_pretty(&q).map_err(|e| e.to_string())?;
    write_atomically(&cache, &json).map_err(|e| e.to_string())?;
    Ok(q)
}

/// Runs (or resumes) every search of the table, prints it, and writes `table.json` and
/// `table.md` into `--out`.
pub fn run(a: TableArgs, out: &mut impl Write) -> Result<Table, String> {
    if a.mee_policies.is_empty() && a.no_mee_policies.is_empty() {
        return Err("give at least one policy: --mee-policies and/or --no-mee-policies".into());
    }
    if a.methods.is_empty() {
        return Err("--methods must name at least one method".into());
    }
    let paper = PaperFigures::load(a.paper.as_deref()).map_err(|e| e.to_string())?;
    crate::io::create_dir(&a.out).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &method in &a.methods {
        for (with_mee, policies) in [(true, &a.mee_policies), (false, &a.no_mee_policies)] {
            if policies.is_empty() {
                continue;
            }
            let mut searches = Vec::new();
            for (k, policy) in policies.iter().enumerate() {
                let dir = a.out.join(format!(
                    "{}-{}-p{k}",
                    method.name(),
                    if with_mee { "mee" } else { "nomee" }
                ));
                let seed = a.seed + k as u64;
                let args = OptimizeArgs {
                    task: a.task,
                    policy: policy.clone(),
                    method,
                    iterations: a.iterations,
                    episodes: a.episodes,
                    sigma: a.sigma,
                    seed,
                    no_mee: !with_mee,
                    out: dir.clone(),
                    resume: dir.join(optimize::STATE).exists(),
                    test_episodes: a.test_episodes,
                    quiet: a.quiet,
                    shard: None,
                };
                let best = optimize::run(args, out)?;
                searches.push(search_q(
                    &dir,
                    policy,
                    a.task,
                    a.test_episodes,
                    best.sigma,
                    seed,
                )?);
            }
            let qs: Vec<f64> = searches.iter().map(|s| s.q).collect();
            let (q_mean, q_std) = mean_std(&qs);
            rows.push(Row {
                method,
                with_mee,
                q_mean,
                q_std,
                searches,
                paper: paper.q(a.task, method, with_mee),
            });
        }
    }
    let n_roll = a
        .methods
        .iter()
        .map(|&m| {
            let searches: Vec<&SearchQ> = rows
                .iter()
                .filter(|r| r.method == m)
                .flat_map(|r| r.searches.iter())
                .collect();
            let mean = |f: fn(&SearchQ) -> u64| {
                mean_std(&searches.iter().map(|s| f(s) as f64).collect::<Vec<_>>()).0
            };
            NRoll {
                method: m,
                ours: mean(|s| s.rollouts_to_convergence),
                paper: paper.n_roll(m),
                total: mean(|s| s.rollouts),
            }
        })
        .collect();
    let table = Table {
        task: a.task.name().to_string(),
        rows,
        n_roll,
        episodes: a.episodes,
        test_episodes: a.test_episodes,
    };
    let md = markdown(&table);
    write_atomically(&a.out.join("table.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    let json = serde_json::to_vec_pretty(&table).map_err(|e| e.to_string())?;
    write_atomically(&a.out.join("table.json"), &json).map_err(|e| e.to_string())?;
    let _ = write!(out, "{md}");
    Ok(table)
}

/// The table as Markdown, ours beside the paper's.
pub fn markdown(t: &Table) -> String {
    let mut s = format!(
        "{}: Q = test success of the best designs of the last {LAST_ITERATIONS} iterations \
         (mean +- std over policy seeds; {} episodes per query, {} test episodes per design)\n\n\
         | method | reward | Q (ours) | Q (paper) | seeds |\n|---|---|---|---|---|\n",
        t.task, t.episodes, t.test_episodes
    );
    for r in &t.rows {
        let paper = r
            .paper
            .map_or("-".to_string(), |(m, sd)| format!("{m:.2} +- {sd:.2}"));
        s.push_str(&format!(
            "| {} | {} | {:.2} +- {:.2} | {paper} | {} |\n",
            r.method.name().to_uppercase(),
            if r.with_mee { "w/ MEE" } else { "w/o MEE" },
            r.q_mean,
            r.q_std,
            r.searches.len()
        ));
    }
    s.push_str("\n| method | N_roll (ours) | N_roll (paper) | rollouts per search (ours) |\n");
    s.push_str("|---|---|---|---|\n");
    for n in &t.n_roll {
        let paper = n.paper.map_or("-".to_string(), |p| format!("{p:.0}"));
        s.push_str(&format!(
            "| {} | {:.0} | {paper} | {:.0} |\n",
            n.method.name().to_uppercase(),
            n.ours,
            n.total
        ));
    }
    s
}
