//! The paper's table as a library call: its comparison of MTBO, BO and GA, each with policies trained with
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

use shared::rng::derive_seed;
use shared::task::{Morphology, TaskId};

use crate::bo::Method;
use crate::bo::rollouts::design_values;
use crate::bo::rollouts::{episodes_per_query, test_episodes};
use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::{FloatPolicy, Sampling, evaluate};
use crate::io::{read_bounded, write_atomically};
use crate::paper::PaperFigures;
use crate::runs::optimize::{STATE, load_run};
use crate::runs::table::{
    LAST_ITERATIONS, NRoll, Q_CACHE, Row, SearchQ, TABLE_JSON, TABLE_MD, Table, markdown,
};
use crate::stats::mean_std;
use crate::workflow::optimize::Search;

/// One table: the task, the policies per MEE setting, the methods, and the searches' folder.
#[derive(Clone, Debug)]
pub struct TableSpec {
    /// The task.
    pub task: TaskId,
    /// Checkpoints of policies trained with MEE, one per seed.
    pub mee_policies: Vec<PathBuf>,
    /// Checkpoints of policies trained with --no-mee, one per seed.
    pub no_mee_policies: Vec<PathBuf>,
    /// Methods to compare.
    pub methods: Vec<Method>,
    /// Iterations per search; `None`: the task's.
    pub iterations: Option<usize>,
    /// Episodes per (design, shape) evaluation; `None`: the authors' for each method.
    pub episodes: Option<usize>,
    /// Test episodes per recommended design (random shapes); `None`: the authors' per method.
    pub test_episodes: Option<usize>,
    /// Mean actions or sampled ones, in every search and test.
    pub sampling: Sampling,
    /// Disturbance sigma; `None`: each policy's training sigma.
    pub sigma: Option<f64>,
    /// Seed of the first policy's searches (the k-th policy's use seed + k).
    pub seed: u64,
    /// Folder of the searches (one `optimize` folder each, resumed when present).
    pub out: PathBuf,
    /// The paper's figures; `None`: the ones shipped with codesign.
    pub paper: Option<PathBuf>,
    /// No progress bars.
    pub quiet: bool,
}

/// Q of the search in `dir` (cached in `dir/q.json`).
fn search_q(
    dir: &Path,
    policy: &Path,
    task: TaskId,
    test_episodes: usize,
    sigma: f64,
    seed: u64,
) -> Result<SearchQ> {
    let run = load_run(dir)?;
    let key = (run.search.iterations.len(), test_episodes, sigma);
    let cache = dir.join(Q_CACHE);
    if let Ok(bytes) = read_bounded(&cache, 1 << 20, "Q cache")
        && let Ok(q) = serde_json::from_slice::<SearchQ>(&bytes)
        && q.key == key
    {
        return Ok(q);
    }
    let c = crate::runs::train::load_checkpoint(policy)?;
    let policy = FloatPolicy::of(&c, run.sampling);
    let world = TaskEnvConfig {
        sigma,
        ..TaskEnvConfig::trained(task, &c.env)
    };
    let its = &run.search.iterations;
    let last = &its[its.len().saturating_sub(LAST_ITERATIONS)..];
    let mut success = Vec::new();
    for (k, it) in last.iter().enumerate() {
        let mut w = world.clone();
        w.morphology = Some(
            Morphology::new(task, &design_values(task, &it.best_design)).map_err(|e| {
                Error::file(dir.join(STATE), format!("iteration {}: {e}", it.index))
            })?,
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
    let json = serde_json::to_vec_pretty(&q).map_err(|e| Error::file(&cache, e))?;
    write_atomically(&cache, &json)?;
    Ok(q)
}

/// One search of the table.
struct Planned {
    method: Method,
    with_mee: bool,
    /// The policy's index among those of its MEE setting.
    k: usize,
    search: Search,
}

/// Every search of the table, in the table's order (by method, then w/ before w/o MEE, then
/// policy): each an `optimize` folder `<method>-<mee|nomee>-p<k>` under `--out`, seeded `seed +
/// k`, resumed when its state is there.
fn plan(a: &TableSpec) -> Result<Vec<Planned>> {
    if a.mee_policies.is_empty() && a.no_mee_policies.is_empty() {
        return Err(Error::Request(
            "give at least one policy: --mee-policies and/or --no-mee-policies".into(),
        ));
    }
    if a.methods.is_empty() {
        return Err(Error::setting(
            "--methods",
            " must name at least one method",
        ));
    }
    let mut plan = Vec::new();
    for &method in &a.methods {
        for (with_mee, policies) in [(true, &a.mee_policies), (false, &a.no_mee_policies)] {
            for (k, policy) in policies.iter().enumerate() {
                let dir = a.out.join(format!(
                    "{}-{}-p{k}",
                    method.name(),
                    if with_mee { "mee" } else { "nomee" }
                ));
                plan.push(Planned {
                    method,
                    with_mee,
                    k,
                    search: Search {
                        task: a.task,
                        policy: policy.clone(),
                        method,
                        iterations: a.iterations,
                        episodes: a.episodes.unwrap_or_else(|| episodes_per_query(method)),
                        sigma: a.sigma,
                        seed: a.seed + k as u64,
                        no_mee: !with_mee,
                        resume: dir.join(STATE).exists(),
                        out: dir,
                        test_episodes: a.test_episodes.unwrap_or_else(|| test_episodes(method)),
                        sampling: a.sampling,
                        quiet: a.quiet,
                        shard: None,
                    },
                });
            }
        }
    }
    Ok(plan)
}

/// Runs search `number` (from 1) of `of`, saying so unless quiet; its result line goes to `log`.
fn run_search(
    p: &Planned,
    number: usize,
    of: usize,
    a: &TableSpec,
    log: &mut impl Write,
) -> Result<crate::runs::optimize::Best> {
    if !a.quiet {
        eprintln!(
            "table: search {number}/{of}: {} {} MEE, policy {} ({})",
            p.method.name(),
            if p.with_mee { "w/" } else { "w/o" },
            p.k + 1,
            p.search.policy.display()
        );
    }
    let best = crate::workflow::optimize::run(&p.search)?;
    let _ = writeln!(log, "{}", best.describe(&p.search.out));
    Ok(best)
}

/// Runs (or resumes) only the searches `I, I+N, I+2N, ...` of the table's order (`table --shard
/// I/N`: one array task of a cluster each); a `table` run without a shard afterwards finds them
/// finished and assembles the table. Returns how many searches this shard ran.
pub fn run_shard(a: &TableSpec, (i, n): (usize, usize), log: &mut impl Write) -> Result<usize> {
    let count = searches(a)?;
    if n > count {
        return Err(Error::setting(
            "--shard",
            format!(" {i}/{n}: more shards than the table's {count} searches"),
        ));
    }
    run_searches(a, |j| j % n == i, log)
}

/// How many searches the table holds.
pub fn searches(a: &TableSpec) -> Result<usize> {
    Ok(plan(a)?.len())
}

/// Runs (or resumes) the searches whose index in the table's order `pick` accepts; returns how
/// many it ran.
pub fn run_searches(
    a: &TableSpec,
    pick: impl Fn(usize) -> bool,
    log: &mut impl Write,
) -> Result<usize> {
    let plan = plan(a)?;
    crate::io::create_dir(&a.out)?;
    let mut ran = 0;
    for (j, p) in plan.iter().enumerate().filter(|(j, _)| pick(*j)) {
        run_search(p, j + 1, plan.len(), a, log)?;
        ran += 1;
    }
    Ok(ran)
}

/// Runs (or resumes) every search of the table, writes `table.json` and `table.md` into its
/// folder, and returns it; each search's result line goes to `log` as it ends.
pub fn run(a: &TableSpec, log: &mut impl Write) -> Result<Table> {
    let plan = plan(a)?;
    let paper = PaperFigures::load(a.paper.as_deref())?;
    crate::io::create_dir(&a.out)?;
    let mut rows = Vec::new();
    let mut number = 0;
    for group in plan.chunk_by(|x, y| (x.method, x.with_mee) == (y.method, y.with_mee)) {
        let (method, with_mee) = (group[0].method, group[0].with_mee);
        let mut searches = Vec::new();
        for p in group {
            number += 1;
            let best = run_search(p, number, plan.len(), a, log)?;
            let s = &p.search;
            searches.push(search_q(
                &s.out,
                &s.policy,
                a.task,
                s.test_episodes,
                best.sigma,
                s.seed,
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
            episodes: group[0].search.episodes,
            test_episodes: group[0].search.test_episodes,
        });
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
        sampling: a.sampling,
    };
    let md = markdown(&table);
    write_atomically(&a.out.join(TABLE_MD), md.as_bytes())?;
    let json =
        serde_json::to_vec_pretty(&table).map_err(|e| Error::file(a.out.join(TABLE_JSON), e))?;
    write_atomically(&a.out.join(TABLE_JSON), &json)?;
    Ok(table)
}
