//! `codesign merge`: the shards of one `codesign evaluate --shard I/N` (or of one `codesign sweep
//! --shard I/N`) combined into the result of the unsharded run, bit for bit (episodes are summed
//! in index order); with `--optimize DIR`, the shards of one GA generation of `codesign optimize
//! --shard I/N` completing that generation in DIR's saved search.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::sweep;
use crate::eval::{EpisodeOutcome, summarise};
use crate::io::read_bounded;
use crate::runs::optimize::GaShard;
use crate::runs::sweep::SweepPoint;
use crate::shard::{Shard, all_shards, with_result};

/// What `merge` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard files (what `evaluate --shard I/N`, `sweep --shard I/N` or `optimize --shard
    /// I/N` printed: one shard per line), in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// The shards are of one GA generation of the search saved in this folder (`optimize
    /// --shard I/N --out DIR`): complete the generation and save the search there.
    #[arg(long)]
    pub optimize: Option<PathBuf>,
    /// Print JSON (as `evaluate --json` or `sweep --json` prints it) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Shards of a sweep: also write the sweep's CSV, as `sweep --csv` does.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// The evaluation a shard belongs to, less its disturbance (a sweep's evaluations differ in it
/// alone).
fn without_sigma(s: &Shard) -> serde_json::Value {
    let mut h = s.header.clone();
    h["sigma"] = serde_json::Value::Null;
    serde_json::json!({"header": h, "episodes": s.episodes, "n": s.shard.1})
}

/// Checks that `shards` are the whole of one evaluation and merges them.
fn merge_one(shards: &[(&PathBuf, Shard)]) -> Result<crate::eval::EvalResult, String> {
    let (first_path, first) = &shards[0];
    let n = first.shard.1;
    let mut seen = BTreeSet::new();
    let mut outcomes: Vec<EpisodeOutcome> = Vec::new();
    for (path, s) in shards {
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
    all_shards(&seen, n)?;
    Ok(summarise(&outcomes))
}

/// Checks that the shards are the whole of one evaluation (or of one sweep), merges and prints
/// them.
pub fn run(a: MergeArgs, out: &mut impl Write) -> Result<serde_json::Value, String> {
    let mut shards: Vec<(&PathBuf, Shard)> = Vec::with_capacity(a.shards.len());
    let mut ga: Vec<(&Path, GaShard)> = Vec::new();
    for path in &a.shards {
        let bytes = read_bounded(path, 256 << 20, "shard").map_err(|e| e.to_string())?;
        let text =
            String::from_utf8(bytes).map_err(|_| format!("{}: not UTF-8", path.display()))?;
        for (k, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let at = |e: serde_json::Error| format!("{}: line {}: {e}", path.display(), k + 1);
            if a.optimize.is_some() {
                ga.push((path.as_path(), serde_json::from_str(line).map_err(at)?));
            } else {
                shards.push((path, serde_json::from_str(line).map_err(at)?));
            }
        }
    }
    if let Some(dir) = &a.optimize {
        if a.csv.is_some() {
            return Err("--csv is for the shards of a sweep, not of a GA generation".into());
        }
        let summary = crate::workflow::optimize::merge_generation(dir, &ga)?;
        print_generation(&summary, a.json, out);
        return Ok(summary);
    }
    if shards.is_empty() {
        return Err("no shards in the files given".into());
    }
    // One evaluation per sigma, in the order the sigmas first appear.
    let mut groups: Vec<(f64, Vec<(&PathBuf, Shard)>)> = Vec::new();
    for (path, s) in shards {
        let sigma = s.header["sigma"].as_f64().unwrap_or(f64::NAN);
        match groups.iter_mut().find(|g| g.0.to_bits() == sigma.to_bits()) {
            Some(g) => g.1.push((path, s)),
            None => groups.push((sigma, vec![(path, s)])),
        }
    }
    let (first_path, first) = &groups[0].1[0];
    let base = without_sigma(first);
    for (_, g) in &groups {
        for (path, s) in g {
            if without_sigma(s) != base {
                return Err(format!(
                    "{} is a shard of another evaluation than {} (task, policy, design, seed, episodes or N differ)",
                    path.display(),
                    first_path.display()
                ));
            }
        }
    }
    let n = first.shard.1;
    let task = first.header["task"].as_str().unwrap_or("?").to_string();
    if groups.len() == 1 {
        if a.csv.is_some() {
            return Err("--csv is for the shards of a sweep (several sigmas)".into());
        }
        let r = merge_one(&groups[0].1)?;
        let merged = with_result(first.header.clone(), &r);
        // Writing to stdout can only fail when the reader went away: nothing to report.
        let _ = if a.json {
            writeln!(out, "{merged}")
        } else {
            writeln!(
                out,
                "{task}: success {:.3} (95% CI {:.3}-{:.3}, {} of {} episodes from {n} shards), mean MEE {:.4} J",
                r.success_rate, r.ci_low, r.ci_high, r.successes, r.episodes, r.mean_mee
            )
        };
        return Ok(merged);
    }
    let mut points = Vec::with_capacity(groups.len());
    for (sigma, g) in &groups {
        points.push(SweepPoint {
            sigma: *sigma,
            result: merge_one(g)?,
        });
    }
    let episodes = first.episodes;
    let merged = sweep::print(&task, episodes, &points, a.json, a.csv.as_deref(), out)?;
    Ok(merged)
}

/// Prints what `merge --optimize` did: the summary as JSON, or a line for a person.
fn print_generation(summary: &serde_json::Value, json: bool, out: &mut impl Write) {
    if json {
        let _ = writeln!(out, "{summary}");
        return;
    }
    let s = summary;
    let finished = s["finished"].as_bool().unwrap_or(false);
    let _ = writeln!(
        out,
        "{} ga: generation {} of {} merged from {} shards; best value {:.4} at {:?}; {} rollouts{}",
        s["task"].as_str().unwrap_or_default(),
        s["generation"].as_u64().unwrap_or_default() + 1,
        s["generations"],
        s["shards"],
        s["best_value"].as_f64().unwrap_or(f64::NAN),
        s["best_design"]
            .as_array()
            .map(|v| v.iter().filter_map(|x| x.as_f64()).collect::<Vec<f64>>())
            .unwrap_or_default(),
        s["rollouts_total"],
        if finished {
            "; all generations done: optimize --resume re-evaluates the best design"
        } else {
            ""
        }
    );
}
