//! The files of a `codesign table` folder: `table.json` (the whole table, [`Table`]),
//! `table.md` (its Markdown form) and, in each search's folder, the Q cache `q.json`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::bo::Method;
use crate::error::{Error, Result};
use crate::io::read_bounded;

/// The whole table ([`Table`]).
pub const TABLE_JSON: &str = "table.json";
/// The table as Markdown.
pub const TABLE_MD: &str = "table.md";
/// A search's Q, cached in its folder ([`SearchQ`]).
pub const Q_CACHE: &str = "q.json";

/// Iterations whose recommendations Q averages.
pub const LAST_ITERATIONS: usize = 5;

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
    /// Episodes per (design, shape) query.
    pub episodes: usize,
    /// Test episodes per recommended design.
    pub test_episodes: usize,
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
    /// Mean actions or sampled ones, in every search and test.
    pub sampling: crate::eval::Sampling,
}

/// Reads a table folder's `table.json`, naming the file (and serde the field) in errors.
pub fn load_table(dir: &Path) -> Result<Table> {
    let path = dir.join(TABLE_JSON);
    let bytes = read_bounded(&path, 64 << 20, "table")?;
    serde_json::from_slice(&bytes).map_err(|e| Error::file(&path, e))
}

/// The table as Markdown, ours beside the paper's.
pub fn markdown(t: &Table) -> String {
    let mut s = format!(
        "{}: Q = test success of the best designs of the last {LAST_ITERATIONS} iterations \
         (mean +- std over policy seeds; {} actions)\n\n\
         | method | reward | Q (ours) | Q (paper) | seeds | episodes per query / test |\n\
         |---|---|---|---|---|---|\n",
        t.task,
        match t.sampling {
            crate::eval::Sampling::Mean => "mean",
            crate::eval::Sampling::Stochastic => "sampled",
        }
    );
    for r in &t.rows {
        let paper = r
            .paper
            .map_or("-".to_string(), |(m, sd)| format!("{m:.2} +- {sd:.2}"));
        s.push_str(&format!(
            "| {} | {} | {:.2} +- {:.2} | {paper} | {} | {} / {} |\n",
            r.method.name().to_uppercase(),
            if r.with_mee { "w/ MEE" } else { "w/o MEE" },
            r.q_mean,
            r.q_std,
            r.searches.len(),
            r.episodes,
            r.test_episodes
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
