//! `codesign merge`: the shards of one `codesign evaluate --shard I/N` combined into the result
//! of the unsharded evaluation, bit for bit (episodes are summed in index order).

use std::collections::BTreeSet;
use std::io::Write;
use std::path::PathBuf;

use super::evaluate::{Shard, with_result};
use crate::eval::{EpisodeOutcome, summarise};
use crate::io::read_bounded;

/// What `merge` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard files (each what `evaluate --shard I/N` printed), in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Print JSON (as `evaluate --json` prints it) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Checks that the shards are the whole of one evaluation, merges and prints them.
pub fn run(a: MergeArgs, out: &mut impl Write) -> Result<serde_json::Value, String> {
    let mut shards = Vec::with_capacity(a.shards.len());
    for path in &a.shards {
        let bytes = read_bounded(path, 256 << 20, "evaluation shard").map_err(|e| e.to_string())?;
        let s: Shard =
            serde_json::from_slice(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        shards.push((path, s));
    }
    let (first_path, first) = &shards[0];
    let n = first.shard.1;
    let mut seen = BTreeSet::new();
    let mut outcomes: Vec<EpisodeOutcome> = Vec::new();
    for (path, s) in &shards {
        if s.header != first.header || s.episodes != first.episodes || s.shard.1 != n {
            return Err(format!(
                "{} is a shard of another evaluation than {} (task, policy, sigma, design, seed, episodes or N differ)",
                path.display(),
                first_path.display()
            ));
        }
        if !seen.insert(s.shard.0) {
            return Err(format!(
                "{}: shard {}/{n} given twice",
                path.display(),
                s.shard.0
            ));
        }
        let expected: Vec<u64> = (s.shard.0..s.episodes)
            .step_by(n)
            .map(|k| k as u64)
            .collect();
        let got: Vec<u64> = s.outcomes.iter().map(|o| o.index).collect();
        if got != expected {
            return Err(format!(
                "{}: field outcomes: not the episodes of shard {}/{n}",
                path.display(),
                s.shard.0
            ));
        }
        outcomes.extend(s.outcomes.iter().map(EpisodeOutcome::from));
    }
    if seen.len() != n {
        let missing: Vec<String> = (0..n)
            .filter(|i| !seen.contains(i))
            .map(|i| format!("{i}/{n}"))
            .collect();
        return Err(format!("shards missing: {}", missing.join(", ")));
    }
    let r = summarise(&outcomes);
    let merged = with_result(first.header.clone(), &r);
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if a.json {
        writeln!(out, "{merged}")
    } else {
        writeln!(
            out,
            "{}: success {:.3} (95% CI {:.3}-{:.3}, {} of {} episodes from {n} shards), mean MEE {:.4} J",
            first.header["task"].as_str().unwrap_or("?"),
            r.success_rate,
            r.ci_low,
            r.ci_high,
            r.successes,
            r.episodes,
            r.mean_mee
        )
    };
    Ok(merged)
}
