//! The fast MEE formulas (`shared::mee`) against the reference escape-path search, over
//! states from rollouts of a policy (or of random actions): error statistics, rank
//! correlation, false caged/free rates, and the files `codesign mee-validate` writes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use shared::task::TaskId;

use super::{Energy, GridConfig, SamplingConfig, from_state, solve_grid, solve_sampling};
use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::{FloatPolicy, Policy, RandomPolicy, Sampling, scene_states};
use crate::io::{create_dir, write_atomically};
use crate::plot::{LinePlot, Series, range, register_font, write_lines};
use crate::progress::Progress;
use crate::stats::{quantile, spearman};

/// Per state: design, shape, the tool's joints, the object in the tool frame, contact
/// tolerance, fast and reference MEE.
pub const STATES_CSV: &str = "states.csv";
/// Task, reference method, seed, policy and the [`Validation`].
pub const SUMMARY_JSON: &str = "summary.json";
/// The scatter plot's stem (`.svg`, `.png`).
pub const SCATTER: &str = "scatter";

/// The reference solver a validation compares with.
#[derive(Clone, Debug)]
pub enum Reference {
    /// The lattice solver (exact on its lattice).
    Grid(GridConfig),
    /// The sampling planner (anytime roadmap).
    Sampling(SamplingConfig),
}

impl Reference {
    /// The name `summary.json` records.
    pub fn name(&self) -> &'static str {
        match self {
            Reference::Grid(_) => "grid",
            Reference::Sampling(_) => "sampling",
        }
    }
}

/// One validation: the task, where the states come from, the reference, the folder.
#[derive(Clone, Debug)]
pub struct Validate {
    /// The task.
    pub task: TaskId,
    /// States to compare.
    pub states: usize,
    /// Seed of the rollouts.
    pub seed: u64,
    /// Roll out this trained policy (a `train` checkpoint); uniform random actions otherwise.
    pub policy: Option<PathBuf>,
    /// Take a state every this many policy actions.
    pub stride: usize,
    /// The reference solver.
    pub reference: Reference,
    /// The folder for states.csv, summary.json and scatter.{svg,png}.
    pub out: PathBuf,
    /// No progress shown.
    pub quiet: bool,
}

/// The comparison's statistics.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Validation {
    /// States compared (the reference found an escape or a complete cage for each).
    pub states: usize,
    /// States the reference could not set up or solve (the start overlapped the tool).
    pub skipped: usize,
    /// |fast - reference|, J: mean, p95, max.
    pub abs_mean: f64,
    /// p95 of the absolute error, J.
    pub abs_p95: f64,
    /// Largest absolute error, J.
    pub abs_max: f64,
    /// |fast - reference| / reference over states with reference > 0: mean, p95, max.
    pub rel_mean: f64,
    /// p95 of the relative error.
    pub rel_p95: f64,
    /// Largest relative error.
    pub rel_max: f64,
    /// Spearman rank correlation of fast and reference.
    pub spearman: f64,
    /// Share of states the fast formula calls caged (> 0) that the reference calls free (0).
    pub false_caged: f64,
    /// Share of states counted in `false_caged` where the fast formula's MEE is more than the
    /// work of moving the object through the reference's contact tolerance: the false cages
    /// larger than the reference's resolution.
    pub false_caged_resolved: f64,
    /// Share of states the fast formula calls free that the reference calls caged.
    pub false_free: f64,
    /// Share of states the fast formula calls free where the reference's MEE is more than the
    /// work of moving the object through its contact tolerance (m g or mu m g times it): the
    /// false escapes larger than the reference's own resolution.
    pub false_free_resolved: f64,
    /// Share of states where the two differ by more than 10 % of the reference (or the fast
    /// formula is positive on a free state).
    pub off_by_10_percent: f64,
    /// Share of states counted in `off_by_10_percent` where the two also differ by more than
    /// the reference's resolution.
    pub off_by_10_percent_resolved: f64,
    /// States the reference calls caged (> 0).
    pub reference_caged: usize,
    /// States both call caged.
    pub both_caged: usize,
    /// Median of fast / reference over the states both call caged (nearest rank; None when
    /// there are none): how far the formula's depth is from the reference's where both see a
    /// cage.
    pub both_caged_median_ratio: Option<f64>,
    /// Time per reference query, ms: wall time x worker threads / queries.
    pub ms_per_query: f64,
}

/// The statistics of pairs `(fast, reference)`, `resolution` the reference's resolution of each
/// (J: the work of moving through its contact tolerance).
pub fn compare(
    pairs: &[(f64, f64)],
    resolution: &[f64],
    skipped: usize,
    ms_per_query: f64,
) -> Validation {
    let n = pairs.len().max(1) as f64;
    let mut abs: Vec<f64> = pairs.iter().map(|(f, r)| (f - r).abs()).collect();
    abs.sort_by(f64::total_cmp);
    let mut rel: Vec<f64> = pairs
        .iter()
        .filter(|(_, r)| *r > 0.0)
        .map(|(f, r)| (f - r).abs() / r)
        .collect();
    rel.sort_by(f64::total_cmp);
    let share =
        |pred: &dyn Fn(&(f64, f64)) -> bool| pairs.iter().filter(|p| pred(p)).count() as f64 / n;
    // The share of states where `pred(fast, reference, resolution)` holds.
    let resolved = |pred: &dyn Fn(f64, f64, f64) -> bool| {
        let hits = pairs.iter().zip(resolution);
        hits.filter(|((f, r), tol)| pred(*f, *r, **tol)).count() as f64 / n
    };
    let (fast, reference): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let mut ratios: Vec<f64> = pairs
        .iter()
        .filter(|(f, r)| *f > 0.0 && *r > 0.0)
        .map(|(f, r)| f / r)
        .collect();
    ratios.sort_by(f64::total_cmp);
    Validation {
        states: pairs.len(),
        skipped,
        abs_mean: abs.iter().sum::<f64>() / n,
        abs_p95: quantile(&abs, 0.95),
        abs_max: abs.last().copied().unwrap_or(0.0),
        rel_mean: rel.iter().sum::<f64>() / rel.len().max(1) as f64,
        rel_p95: quantile(&rel, 0.95),
        rel_max: rel.last().copied().unwrap_or(0.0),
        spearman: spearman(&fast, &reference),
        false_caged: share(&|(f, r)| *f > 0.0 && *r == 0.0),
        false_caged_resolved: resolved(&|f, r, tol| r == 0.0 && f > tol),
        false_free: share(&|(f, r)| *f == 0.0 && *r > 0.0),
        false_free_resolved: resolved(&|f, r, tol| f == 0.0 && r > tol),
        off_by_10_percent: share(&|(f, r)| {
            if *r > 0.0 {
                (f - r).abs() > 0.1 * r
            } else {
                *f > 0.0
            }
        }),
        off_by_10_percent_resolved: resolved(&|f, r, tol| (f - r).abs() > (0.1 * r).max(tol)),
        reference_caged: reference.iter().filter(|r| **r > 0.0).count(),
        both_caged: ratios.len(),
        both_caged_median_ratio: (!ratios.is_empty()).then(|| quantile(&ratios, 0.5)),
        ms_per_query,
    }
}

/// Compares the fast formula with the reference over rollout states; writes `states.csv`,
/// `summary.json` and `scatter.{svg,png}` into the spec's folder and returns the statistics.
pub fn run(a: &Validate) -> Result<Validation> {
    if a.states == 0 || a.states > 1_000_000 {
        return Err(Error::setting("--states", " must be in 1..=1000000"));
    }
    let cfg = TaskEnvConfig::new(a.task);
    let checkpoint;
    let random = RandomPolicy {
        actions: a.task.spec().actions.len(),
        seed: a.seed,
    };
    let policy: &dyn Policy = match &a.policy {
        Some(path) => {
            checkpoint = crate::runs::train::load_checkpoint(path)?;
            let task = checkpoint.task().map_err(|e| Error::file(path, e))?;
            if task != a.task {
                return Err(Error::mismatch(
                    path,
                    format!("the policy is for {task}, not {}", a.task),
                ));
            }
            &FloatPolicy::of(&checkpoint, Sampling::Mean)
        }
        None => &random,
    };
    let states = scene_states(policy, &cfg, a.states, a.stride, a.seed);
    let bar = Progress::new(
        "mee-validate",
        states.len() as u64,
        "reference MEE queries",
        a.quiet,
    );
    let started = Instant::now();
    // Per state: the object's start in the tool frame, the contact tolerance used and the
    // work of moving through it, and (fast, reference) when solved.
    type Compared = (Option<([f64; 3], f64, f64)>, Option<(f64, f64)>);
    let results: Vec<Compared> = states
        .par_iter()
        .map(|(m, shape, s)| {
            let fast = shared::mee::min_escape_energy(m, *shape, s);
            let problem = from_state(m, *shape, s).ok();
            let solution = problem.as_ref().map(|p| match &a.reference {
                Reference::Sampling(c) => solve_sampling(p, c),
                Reference::Grid(c) => solve_grid(p, c),
            });
            bar.inc(1);
            let start = problem.zip(solution.as_ref()).map(|(p, s)| {
                let force = match p.energy {
                    Energy::Gravity { weight, .. } => weight,
                    Energy::Friction { force, .. } => force,
                };
                (p.start, s.tolerance, force * s.tolerance)
            });
            let reference = solution.and_then(|s| s.energy);
            (start, reference.map(|r| (fast, r)))
        })
        .collect();
    bar.finish();
    let elapsed = started.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads() as f64;
    let (pairs, resolution): (Vec<(f64, f64)>, Vec<f64>) = results
        .iter()
        .filter_map(|(start, r)| r.map(|r| (r, start.map_or(0.0, |s| s.2))))
        .unzip();
    let skipped = results.len() - pairs.len();
    let v = compare(
        &pairs,
        &resolution,
        skipped,
        elapsed * 1e3 * threads / results.len().max(1) as f64,
    );
    create_dir(&a.out)?;
    let mut csv =
        String::from("state,design,shape,joints,u,v,angle,tolerance,fast_j,reference_j\n");
    let joints = a.task.spec().joints.len();
    for (k, ((m, shape, s), (start, r))) in states.iter().zip(&results).enumerate() {
        let design: Vec<String> = m.values().iter().map(|v| format!("{v}")).collect();
        let joints: Vec<String> = s.joints[..joints].iter().map(|v| format!("{v}")).collect();
        let q = start.map_or([const { String::new() }; 4], |(q, tol, _)| {
            [q[0], q[1], q[2], tol].map(|x| format!("{x}"))
        });
        let (f, r) = match r {
            Some((f, r)) => (format!("{f}"), format!("{r}")),
            None => (String::new(), String::new()),
        };
        csv.push_str(&format!(
            "{k},{},{},{},{},{f},{r}\n",
            design.join(" "),
            shape.0,
            joints.join(" "),
            q.join(",")
        ));
    }
    write_atomically(&a.out.join(STATES_CSV), csv.as_bytes())?;
    let summary = serde_json::json!({"task": a.task.to_string(), "method": a.reference.name(),
        "seed": a.seed, "policy": a.policy, "validation": &v});
    let path = a.out.join(SUMMARY_JSON);
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::file(&path, e))?;
    write_atomically(&path, json.as_bytes())?;
    scatter(&pairs, a.task, &a.out.join(SCATTER))?;
    Ok(v)
}

/// Fast against reference, with the diagonal.
fn scatter(pairs: &[(f64, f64)], task: TaskId, stem: &Path) -> Result<()> {
    let hi = range(pairs.iter().flat_map(|(f, r)| [*f, *r]), Some(0.0)).1;
    let plot = LinePlot {
        title: format!("{task}: fast MEE against the reference"),
        x_label: "reference MEE (escape-path search), J".into(),
        y_label: "fast MEE (shared::mee), J".into(),
        x: (0.0, hi * 1.05),
        y: (0.0, hi * 1.05),
        series: vec![
            Series {
                label: "fast = reference".into(),
                points: vec![(0.0, 0.0), (hi, hi)],
                color: RGBColor(150, 150, 150),
                line: true,
                markers: false,
            },
            Series {
                label: "rollout states".into(),
                points: pairs.iter().map(|(f, r)| (*r, *f)).collect(),
                color: RGBColor(31, 119, 180),
                line: false,
                markers: true,
            },
        ],
        bands: Vec::new(),
    };
    write_lines(stem, register_font().is_ok(), &plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statistics_count_what_their_names_say() {
        // (fast, reference): a match, a 20 % overestimate, a false cage, a false escape, and a
        // free state both call free.
        let pairs = [(1.0, 1.0), (1.2, 1.0), (0.5, 0.0), (0.0, 2.0), (0.0, 0.0)];
        let v = compare(&pairs, &[0.0, 0.0, 0.4, 1.0, 0.0], 3, 1.5);
        assert_eq!((v.states, v.skipped), (5, 3));
        assert!((v.abs_mean - (0.0 + 0.2 + 0.5 + 2.0 + 0.0) / 5.0).abs() < 1e-12);
        assert!((v.abs_max - 2.0).abs() < 1e-12);
        // Relative errors over the three states with a cage: 0, 0.2, 1.
        assert!((v.rel_mean - 1.2 / 3.0).abs() < 1e-12);
        assert!((v.rel_max - 1.0).abs() < 1e-12);
        assert!((v.false_caged - 0.2).abs() < 1e-12);
        assert!((v.false_free - 0.2).abs() < 1e-12);
        // The false cage and the false escape are larger than their resolutions (0.4 J, 1 J) ...
        assert!((v.false_caged_resolved - 0.2).abs() < 1e-12);
        assert!((v.false_free_resolved - 0.2).abs() < 1e-12);
        // ... and not once the resolutions are larger.
        let coarse = compare(&pairs, &[0.0, 0.0, 0.5, 2.0, 0.0], 3, 1.5);
        assert_eq!(coarse.false_caged_resolved, 0.0);
        assert_eq!(coarse.false_free_resolved, 0.0);
        // Off by more than 10 %: the overestimate, the false cage and the false escape; all
        // three by more than their resolutions too, and only the false escape at the coarse ones.
        assert!((v.off_by_10_percent - 0.6).abs() < 1e-12);
        assert!((v.off_by_10_percent_resolved - 0.6).abs() < 1e-12);
        let coarser = compare(&pairs, &[0.0, 0.3, 0.5, 1.0, 0.0], 3, 1.5);
        assert!((coarser.off_by_10_percent_resolved - 0.2).abs() < 1e-12);
        assert_eq!(v.ms_per_query, 1.5);
        // Caged by the reference: the match, the overestimate and the false escape; by both:
        // the first two, ratios 1.0 and 1.2, whose nearest-rank median is the upper one.
        assert_eq!((v.reference_caged, v.both_caged), (3, 2));
        assert_eq!(v.both_caged_median_ratio, Some(1.2));
        assert_eq!(
            compare(&[(0.0, 1.0)], &[0.0], 0, 0.0).both_caged_median_ratio,
            None
        );
        // The same order on both sides: rank correlation 1; reversed: -1.
        let same = compare(&[(1.0, 2.0), (2.0, 3.0), (3.0, 5.0)], &[0.0; 3], 0, 0.0);
        assert!((same.spearman - 1.0).abs() < 1e-12);
        let reversed = compare(&[(3.0, 2.0), (2.0, 3.0), (1.0, 5.0)], &[0.0; 3], 0, 0.0);
        assert!((reversed.spearman + 1.0).abs() < 1e-12);
    }
}
