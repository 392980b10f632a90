//! The upper level as a workflow over a run folder: a search of the tool's morphology for a
//! trained universal policy (MTBO, BO, GA or random search, `crate::bo`), scored by rollouts of
//! that policy, saved after every iteration so that a resume continues bit for bit, and ended
//! by re-evaluating the recommended design. A GA generation can be split across machines
//! ([`run_shard`]) and completed from its shards ([`merge_generation`]). The folder's files are
//! [`crate::runs::optimize`]'s.

use std::path::{Path, PathBuf};

use shared::rng::derive_seed;
use shared::task::{Morphology, TaskId};

use crate::bo::rollouts::{RolloutObjective, caging_weight, design_values};
use crate::bo::{Method, OptConfig, OptState};
use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::{FloatPolicy, Sampling, evaluate};
use crate::io::{create_dir, read_bounded, write_atomically};
use crate::progress::Progress;
use crate::runs::optimize::{BEST, Best, GaShard, OptimizeRun, STATE, load_run, save};

/// One search: what it runs on, how, and where its folder is.
#[derive(Clone, Debug)]
pub struct Search {
    /// The task.
    pub task: TaskId,
    /// Checkpoint of a `train` run.
    pub policy: PathBuf,
    /// MTBO (one (design, shape) pair per iteration), BO or random (one design, every shape),
    /// GA (a population of 4 designs, every shape).
    pub method: Method,
    /// Iterations (GA: generations); `None`: the task's (50, Scoop 30).
    pub iterations: Option<usize>,
    /// Episodes per (design, shape) evaluation.
    pub episodes: usize,
    /// Disturbance sigma of the rollouts; `None`: the one the policy trained with.
    pub sigma: Option<f64>,
    /// Seed of the search and its rollouts.
    pub seed: u64,
    /// Score designs by success alone (the w/o-MEE ablation).
    pub no_mee: bool,
    /// The search's folder: state.json, history.csv, best.json.
    pub out: PathBuf,
    /// Continue the search saved in `out` (bit-identical to never stopping).
    pub resume: bool,
    /// Episodes of the final re-evaluation of the best design (random shapes).
    pub test_episodes: usize,
    /// Mean actions or sampled ones, in the search and its re-evaluation.
    pub sampling: Sampling,
    /// No progress bar.
    pub quiet: bool,
    /// GA on a cluster: this shard `(I, N)` of the current generation's population.
    pub shard: Option<(usize, usize)>,
}

/// A search ready to run: its policy, world and saved state.
struct Setup {
    task: TaskId,
    sigma: f64,
    checkpoint: crate::ppo::checkpoint::Checkpoint,
    run: OptimizeRun,
    /// The state was made now (not read from `--out`).
    created: bool,
}

/// Reads the policy `path` and checks it is for `task` (when given) and has the CRC-32
/// `crc` (when given).
fn load_policy(
    path: &Path,
    task: Option<TaskId>,
    crc: Option<u32>,
) -> Result<(crate::ppo::checkpoint::Checkpoint, TaskId, u32)> {
    let (c, policy_crc32) = crate::runs::train::load_checkpoint_with_crc(path)?;
    if crc.is_some_and(|c| c != policy_crc32) {
        return Err(Error::mismatch(
            path,
            "not the checkpoint the search was started with (its CRC-32 differs)",
        ));
    }
    let found = c.task().map_err(|e| Error::file(path, e))?;
    if let Some(t) = task.filter(|t| *t != found) {
        return Err(Error::mismatch(
            path,
            format!("the policy is for {found}, not {t}"),
        ));
    }
    Ok((c, found, policy_crc32))
}

/// The world the search's rollouts run in.
fn rollout_world(
    task: TaskId,
    c: &crate::ppo::checkpoint::Checkpoint,
    sigma: f64,
) -> TaskEnvConfig {
    TaskEnvConfig {
        sigma,
        ..TaskEnvConfig::trained(task, &c.env)
    }
}

/// The rollouts that score the run's queries: its episodes and caging weight.
fn objective<'a>(
    policy: &'a FloatPolicy,
    world: TaskEnvConfig,
    run: &OptimizeRun,
) -> RolloutObjective<'a> {
    let task = world.task;
    RolloutObjective {
        policy,
        world,
        episodes: run.episodes,
        caging_weight: run.caging_weight(task),
    }
}

/// Checks the arguments, and makes the search (or reads it from `--out` when `resume`).
fn setup(a: &Search, resume: bool) -> Result<Setup> {
    let (c, task, policy_crc32) = load_policy(&a.policy, Some(a.task), None)?;
    if a.episodes == 0 || a.test_episodes == 0 {
        return Err(Error::setting(
            "--episodes and --test-episodes",
            " must be at least 1",
        ));
    }
    let sigma = match a.sigma {
        Some(s) => crate::inputs::sigma(s)?,
        None => c.env.sigma,
    };
    create_dir(&a.out)?;
    let state_path = a.out.join(STATE);
    let run = if resume {
        let run = load_run(&a.out)?;
        let mismatch = |what: &str| {
            Error::mismatch(
                &state_path,
                format!(
                    "the saved search has another {what}; rerun without --resume into a new --out"
                ),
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
            || run.sampling != a.sampling
        {
            return Err(mismatch("seed, sigma, episodes, MEE setting or sampling"));
        }
        // A search made before its method's weight or lambda became the authors' (2026-12-25)
        // would go on under another rule than a new one.
        let (saved, weight) = (
            run.caging_weight(task),
            caging_weight(task, a.method, !a.no_mee),
        );
        if saved != weight {
            return Err(mismatch(&format!(
                "caging weight w' ({saved}, where {} now scores {task} with {weight})",
                a.method
            )));
        }
        let lambda = a.method.ucb_lambda();
        if run.search.config.ucb_lambda != lambda {
            return Err(mismatch(&format!(
                "acquisition lambda ({}, where {} now explores with {lambda})",
                run.search.config.ucb_lambda, a.method
            )));
        }
        run
    } else {
        if state_path.exists() {
            return Err(Error::mismatch(
                &a.out,
                "already holds a search: pass --resume to continue it, or choose another --out",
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
            sampling: a.sampling,
            caging_weight: Some(caging_weight(task, a.method, !a.no_mee)),
            search,
        }
    };
    Ok(Setup {
        task,
        sigma,
        checkpoint: c,
        run,
        created: !resume,
    })
}

/// `optimize --shard I/N`: evaluates one shard of the current GA generation (creating the
/// search when absent, continuing it when present).
pub fn run_shard(a: &Search) -> Result<GaShard> {
    let shard = a
        .shard
        .ok_or_else(|| Error::Request("run_shard needs --shard".into()))?;
    if a.method != Method::Ga {
        return Err(Error::setting(
            "--shard",
            format!(
                " splits a GA generation's population; {} runs one query per iteration",
                a.method
            ),
        ));
    }
    let state_path = a.out.join(STATE);
    let resume = a.resume || state_path.exists();
    let s = match setup(a, resume) {
        // Another shard of the first generation made the state in the meantime.
        Err(_) if !resume && state_path.exists() => setup(a, true)?,
        r => r?,
    };
    if s.run.search.finished() {
        return Err(Error::Request(format!(
            "{}: all {} generations are done; run optimize with --resume and without --shard to re-evaluate the best design",
            state_path.display(),
            s.run.search.config.iterations
        )));
    }
    if s.created {
        save(&a.out, s.task, &s.run)?;
    }
    let state = read_bounded(&state_path, 256 << 20, "optimisation state")?;
    let policy = FloatPolicy::of(&s.checkpoint, s.run.sampling);
    let world = rollout_world(s.task, &s.checkpoint, s.sigma);
    let objective = objective(&policy, world, &s.run);
    let queries = s.run.search.run_pending(&objective, shard)?;
    let line = GaShard {
        ga_generation: s.run.search.iterations.len(),
        state_crc32: shared::blob::crc32(&state),
        shard,
        queries,
    };
    Ok(line)
}

/// `merge --optimize DIR`: completes DIR's current GA generation from all its shards and saves
/// the state, as an unsharded `optimize` would have after that generation. Returns a summary:
/// task, generation (0-based), generations, shards, best_design, best_value, rollouts_total,
/// finished.
pub fn merge_generation(dir: &Path, shards: &[(&Path, GaShard)]) -> Result<serde_json::Value> {
    let state_path = dir.join(STATE);
    let state = read_bounded(&state_path, 256 << 20, "optimisation state")?;
    let crc = shared::blob::crc32(&state);
    let mut run = load_run(dir)?;
    let generation = run.search.iterations.len();
    let n = shards
        .first()
        .ok_or_else(|| Error::Shards("no GA shards given".into()))?
        .1
        .shard
        .1;
    let mut queries: Vec<Option<crate::bo::Query>> = vec![None; run.search.pending.len()];
    let mut seen = std::collections::BTreeSet::new();
    for (path, s) in shards {
        if s.ga_generation != generation || s.state_crc32 != crc {
            return Err(Error::Shards(format!(
                "{}: a shard of generation {} of another state than {} (at generation {generation}); was it merged already?",
                path.display(),
                s.ga_generation,
                state_path.display()
            )));
        }
        if s.shard.1 != n {
            return Err(Error::Shards(format!(
                "{}: a shard of {} shards, not {n}",
                path.display(),
                s.shard.1
            )));
        }
        if !seen.insert(s.shard.0) {
            return Err(Error::Shards(format!(
                "{}: shard {}/{n} given twice",
                path.display(),
                s.shard.0
            )));
        }
        for (q, query) in &s.queries {
            if q % n != s.shard.0 || *q >= queries.len() || queries[*q].is_some() {
                return Err(Error::file(
                    *path,
                    format!(
                        "field queries: query {q} is not one of shard {}/{n}",
                        s.shard.0
                    ),
                ));
            }
            queries[*q] = Some(query.clone());
        }
    }
    crate::shard::all_shards(&seen, n)?;
    let queries: Vec<crate::bo::Query> = queries
        .into_iter()
        .enumerate()
        .map(|(q, x)| x.ok_or_else(|| Error::Shards(format!("query {q} is in no shard"))))
        .collect::<Result<_>>()?;
    let task: TaskId = run.task_id().map_err(|e| Error::file(&state_path, e))?;
    let (c, _, _) = load_policy(Path::new(&run.policy), Some(task), Some(run.policy_crc32))?;
    let policy = FloatPolicy::of(&c, run.sampling);
    let world = rollout_world(task, &c, run.sigma);
    let objective = objective(&policy, world, &run);
    let it = run.search.advance(&objective, queries)?;
    let (values, best_value, rollouts_total) = (
        design_values(task, &it.best_design),
        it.best_value,
        it.rollouts_total,
    );
    let summary = serde_json::json!({
        "task": task.name(),
        "generation": generation,
        "generations": run.search.config.iterations,
        "shards": n,
        "best_design": values,
        "best_value": best_value,
        "rollouts_total": rollouts_total,
        "finished": run.search.finished(),
    });
    save(dir, task, &run)?;
    Ok(summary)
}

/// Runs (or resumes) a search to its end, re-evaluates the recommended design, writes
/// `best.json` and returns it.
pub fn run(a: &Search) -> Result<Best> {
    if a.shard.is_some() {
        return Err(Error::Request(
            "--shard prints a shard, not a result: use run_shard".into(),
        ));
    }
    let Setup {
        task,
        sigma,
        checkpoint: c,
        mut run,
        ..
    } = setup(a, a.resume)?;
    let world = rollout_world(task, &c, sigma);
    let policy = FloatPolicy::of(&c, run.sampling);
    let objective = objective(&policy, world.clone(), &run);
    let bar = Progress::new(
        "optimize",
        run.search.config.iterations as u64,
        "iterations",
        a.quiet,
    );
    bar.resume_at(run.search.iterations.len() as u64);
    save(&a.out, task, &run)?;
    while !run.search.finished() {
        let it = run.search.step(&objective)?;
        bar.set_message(format!(
            "best {:.3}, {} rollouts",
            it.best_value, it.rollouts_total
        ));
        save(&a.out, task, &run)?;
        bar.inc(1);
    }
    bar.finish();
    let last = run
        .search
        .best()
        .ok_or_else(|| Error::Request("the search ran no iteration".into()))?;
    let morphology = design_values(task, &last.best_design);
    let mut test_world = world;
    test_world.morphology = Some(
        Morphology::new(task, &morphology)
            .map_err(|e| Error::file(a.out.join(STATE), format!("the recommended design: {e}")))?,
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
        sampling: run.sampling,
    };
    let json = serde_json::to_vec_pretty(&best).map_err(|e| Error::file(a.out.join(BEST), e))?;
    write_atomically(&a.out.join(BEST), &json)?;
    Ok(best)
}
