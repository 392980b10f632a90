//! Sharding: one evaluation, sweep or GA generation split into `N` shards that machines of a
//! cluster run independently (shard `I` takes items `I, I+N, I+2N, ...`), and the checks that
//! a set of shard files is the whole of one run. Merging sums in index order, so the merged
//! result is bit for bit the unsharded one.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::eval::{EpisodeOutcome, EvalResult};

/// A `--shard` value that is not `I/N` with `0 <= I < N`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--shard '{0}': expected I/N with 0 <= I < N, e.g. 0/4")]
pub struct BadShard(pub String);

/// Parses `I/N` with `I < N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), BadShard> {
    let bad = || BadShard(s.to_string());
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if i < n { Ok((i, n)) } else { Err(bad()) }
}

/// The episode indices of a shard (all of them without one).
pub fn shard_indices(episodes: usize, shard: Option<(usize, usize)>) -> Result<Vec<u64>> {
    let (i, n) = shard.unwrap_or((0, 1));
    if n > episodes {
        return Err(Error::setting(
            "--shard",
            format!(" {i}/{n}: more shards than the {episodes} episodes"),
        ));
    }
    Ok((i..episodes).step_by(n).map(|k| k as u64).collect())
}

/// One episode in a shard file (the return as `null` where none is computed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardOutcome {
    /// Episode index.
    pub index: u64,
    /// Success.
    pub success: bool,
    /// Mean MEE, J.
    pub mee: f64,
    /// Caging score (authors' units).
    pub caging: f64,
    /// Return, if computed.
    pub ret: Option<f64>,
    /// Ended by the task's rule before the horizon, without success.
    #[serde(default)]
    pub ended_early: bool,
    /// Policy actions taken.
    #[serde(default)]
    pub actions: u32,
}

impl From<&EpisodeOutcome> for ShardOutcome {
    fn from(o: &EpisodeOutcome) -> Self {
        ShardOutcome {
            index: o.index,
            success: o.success,
            mee: o.mee,
            caging: o.caging,
            ret: o.ret.is_finite().then_some(o.ret),
            ended_early: o.ended_early,
            actions: o.actions,
        }
    }
}

impl From<&ShardOutcome> for EpisodeOutcome {
    fn from(o: &ShardOutcome) -> Self {
        EpisodeOutcome {
            index: o.index,
            success: o.success,
            mee: o.mee,
            caging: o.caging,
            ret: o.ret.unwrap_or(f64::NAN),
            ended_early: o.ended_early,
            actions: o.actions,
        }
    }
}

/// What `evaluate --shard` prints: what was evaluated, and the shard's episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// Task, policy, sigma, fidelity, design, shape and seed, as `evaluate --json` prints them.
    pub header: serde_json::Value,
    /// Episodes of the whole evaluation.
    pub episodes: usize,
    /// (I, N).
    pub shard: (usize, usize),
    /// The shard's episodes.
    pub outcomes: Vec<ShardOutcome>,
}

/// `header` with the result added: what `evaluate --json` prints.
pub fn with_result(header: serde_json::Value, r: &EvalResult) -> serde_json::Value {
    let mut v = header;
    v["result"] = serde_json::to_value(r).unwrap_or(serde_json::Value::Null);
    v
}

/// Checks that shards `seen` are all of `0..n`, naming the missing ones.
pub fn all_shards(seen: &BTreeSet<usize>, n: usize) -> Result<()> {
    if seen.len() == n {
        return Ok(());
    }
    let missing: Vec<String> = (0..n)
        .filter(|i| !seen.contains(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    Err(Error::Shards(format!(
        "shards missing: {}",
        missing.join(", ")
    )))
}
