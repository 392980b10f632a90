//! The files of a `codesign optimize` folder: `state.json` (everything a resume needs),
//! `history.csv` (every query, with the best design so far) and `best.json` (the final
//! recommendation, re-evaluated), each written atomically and read back through the same types;
//! and the JSON line a GA shard prints (`optimize --shard I/N`).

use std::path::Path;

use serde::{Deserialize, Serialize};
use shared::task::{Morphology, TaskId};

use crate::bo::rollouts::{caging_weight, design_values};
use crate::bo::{Method, OptState};
use crate::error::{Error, Result};
use crate::eval::EvalResult;
use crate::io::{read_bounded, write_atomically};

/// The files of an optimisation folder.
pub const STATE: &str = "state.json";
/// Every query, one row each.
pub const HISTORY: &str = "history.csv";
/// The final recommendation and its re-evaluation.
pub const BEST: &str = "best.json";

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
    /// Whether the score includes the caging term (`success + w' caging`).
    pub with_mee: bool,
    /// Mean actions or sampled ones. Required: a state saved before the score took the
    /// authors' form (and before sampling existed) fails to load instead of resuming under
    /// another score.
    pub sampling: crate::eval::Sampling,
    /// The weight `w'` of the caging score (`bo::rollouts::caging_weight`; 0 without MEE).
    /// Absent from a state saved before BO and GA took the authors' weight for Panda-UPush
    /// (2026-12-25), when every method scored with MTBO's: [`OptimizeRun::caging_weight`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub caging_weight: Option<f64>,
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
    /// Mean actions or sampled ones, in the search and its re-evaluation.
    pub sampling: crate::eval::Sampling,
}

/// Reads an optimisation's `state.json`.
pub fn load_run(dir: &Path) -> Result<OptimizeRun> {
    let path = dir.join(STATE);
    let bytes = read_bounded(&path, 256 << 20, "optimisation state")?;
    let run: OptimizeRun = serde_json::from_slice(&bytes).map_err(|e| Error::file(&path, e))?;
    run.task_id()
        .map_err(|e| Error::file(&path, e))
        .map(|_| run)
}

/// Reads an optimisation's `best.json`.
pub fn load_best(dir: &Path) -> Result<Best> {
    let path = dir.join(BEST);
    let bytes = read_bounded(&path, 1 << 20, "optimisation result")?;
    let best: Best = serde_json::from_slice(&bytes).map_err(|e| Error::file(&path, e))?;
    let task: TaskId = best
        .task
        .parse()
        .map_err(|_| Error::file(&path, format!("field task: unknown task '{}'", best.task)))?;
    Morphology::new(task, &best.morphology)
        .map_err(|e| Error::file(&path, format!("field morphology: {e}")))?;
    Ok(best)
}

impl OptimizeRun {
    /// The task the run is for, or what is wrong with its `task` field.
    pub fn task_id(&self) -> Result<TaskId, UnknownTaskField> {
        self.task
            .parse()
            .map_err(|_| UnknownTaskField(self.task.clone()))
    }

    /// The weight `w'` the search scores with: the one saved, or for a state saved without one,
    /// the one it was made with (every method's was MTBO's then).
    pub fn caging_weight(&self, task: TaskId) -> f64 {
        self.caging_weight
            .unwrap_or_else(|| caging_weight(task, Method::Mtbo, self.with_mee))
    }
}

/// A run file's `task` field that names no task.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("field task: unknown task '{0}'")]
pub struct UnknownTaskField(pub String);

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

/// Writes `state.json` and `history.csv` of `run` into `dir`, each atomically.
pub fn save(dir: &Path, task: TaskId, run: &OptimizeRun) -> Result<()> {
    let path = dir.join(STATE);
    let json = serde_json::to_vec(run).map_err(|e| Error::file(&path, e))?;
    write_atomically(&path, &json)?;
    write_atomically(
        &dir.join(HISTORY),
        history_csv(task, &run.search).as_bytes(),
    )?;
    Ok(())
}

/// What `optimize --shard I/N` prints: one shard of one GA generation, evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaShard {
    /// The generation (0-based), i.e. the iterations the search had done.
    pub ga_generation: usize,
    /// CRC-32 of the state.json the shard started from: every shard of a generation must
    /// share it, and `merge` checks it against the folder's.
    pub state_crc32: u32,
    /// (I, N).
    pub shard: (usize, usize),
    /// The shard's queries: (index in the population, the evaluated query).
    pub queries: Vec<(usize, crate::bo::Query)>,
}

impl Best {
    /// One line for a person: the design, its value, its test success with the interval, and
    /// the rollouts it took; `dir` is the search's folder.
    pub fn describe(&self, dir: &Path) -> String {
        let values: Vec<String> = self
            .names
            .iter()
            .zip(&self.morphology)
            .map(|(n, v)| format!("{n}={v:.4}"))
            .collect();
        let test = &self.test;
        format!(
            "{} {}: best design {} (value {:.4}); test success {:.3} (95% CI {:.3}-{:.3}, {} episodes, sigma {}), mean MEE {:.4} J; {} rollouts, {} to convergence; {}",
            self.task,
            self.method,
            values.join(" "),
            self.value,
            test.success_rate,
            test.ci_low,
            test.ci_high,
            test.episodes,
            self.sigma,
            test.mean_mee,
            self.rollouts,
            self.rollouts_to_convergence,
            dir.join(BEST).display()
        )
    }
}
