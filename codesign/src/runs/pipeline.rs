//! The files of a `codesign pipeline` folder: each stage's folder or file, the ablations'
//! training folders and sweeps, and `summary.json` with its Markdown form `report.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use shared::task::TaskId;

use crate::eval::EvalResult;
use crate::runs::sweep::SweepPoint;

/// The training run of the universal policy.
pub const TRAIN: &str = "train";
/// The MTBO search.
pub const SEARCH: &str = "mtbo";
/// The exported blob.
pub const BLOB: &str = "policy.blob";
/// The blob's disturbance sweep.
pub const SWEEP: &str = "sweep.csv";
/// What the pipeline produced ([`Summary`]).
pub const SUMMARY: &str = "summary.json";
/// [`Summary`] as Markdown.
pub const REPORT_MD: &str = "report.md";
/// The plotted report.
pub const REPORT_HTML: &str = "report.html";
/// The report's figures (SVG, PNG).
pub const FIGURES: &str = "figures";

/// One of the paper's four training conditions: w/ or w/o the MEE term, w/ or w/o the
/// disturbance. The main policy is trained w/ both; the others are the paper's ablations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    /// Its short name: `mee`, `nomee`, `mee-nodist`, `nomee-nodist`.
    pub name: &'static str,
    /// Its training folder under the pipeline's for the pipeline's own seed (`sweep-<name>.csv`
    /// beside it for an ablation).
    pub dir: &'static str,
    /// Trained with `w_E = 0`.
    pub no_mee: bool,
    /// Trained with sigma 0.
    pub no_disturbance: bool,
}

impl Condition {
    /// The sweep CSV of the ablation's float policy at the chosen design.
    pub fn sweep_csv(&self) -> String {
        format!("sweep-{}.csv", self.dir.trim_start_matches("train-"))
    }
}

/// The main policy's condition: w/ MEE, w/ disturbance.
pub const MAIN: Condition = Condition {
    name: "mee",
    dir: TRAIN,
    no_mee: false,
    no_disturbance: false,
};

/// The paper's ablations, in the order its figure lists them after the full method.
pub const ABLATIONS: [Condition; 3] = [
    Condition {
        name: "nomee",
        dir: "train-nomee",
        no_mee: true,
        no_disturbance: false,
    },
    Condition {
        name: "mee-nodist",
        dir: "train-nodist",
        no_mee: false,
        no_disturbance: true,
    },
    Condition {
        name: "nomee-nodist",
        dir: "train-nomee-nodist",
        no_mee: true,
        no_disturbance: true,
    },
];

/// All four conditions, the main one first.
pub const CONDITIONS: [Condition; 4] = [MAIN, ABLATIONS[0], ABLATIONS[1], ABLATIONS[2]];

/// The conditions `task`'s paper comparison trains, the main one first: all four where the
/// paper has a disturbance sweep with them (Catch, VPush, Scoop); w/ and w/o MEE only for
/// Panda-UPush, for which the paper has the table and no sweep, so that the policies trained
/// without disturbance would serve no figure (each is another 2 M-step training).
pub fn conditions(task: TaskId) -> &'static [Condition] {
    match task {
        TaskId::PandaUPush => &CONDITIONS[..2],
        _ => &CONDITIONS,
    }
}

/// The ablations of `task`: [`conditions`] after the main one.
pub fn ablations(task: TaskId) -> &'static [Condition] {
    &conditions(task)[1..]
}

/// The paper budget's policies of the seeds other than the pipeline's own, one folder
/// `<condition>-s<seed>` each.
pub const POLICIES: &str = "policies";
/// The paper's table with sampled actions, as the authors' rollouts (`codesign table
/// --stochastic`).
pub const TABLE: &str = "table";
/// The same table with the mean action, as the runtime runs the blob.
pub const TABLE_MEAN: &str = "table-mean";
/// Each policy's sweep at the paper's sigmas with sampled actions, on its policy seed's own
/// episodes (`workflow::sweep::policy_seed_sweep`), in its training folder. (Until 2026-12-25
/// every seed's sweep ran the same episodes, into `sweep-paper.csv`: a new name, so that such a
/// sweep is never taken for one of these.)
pub const PAPER_SWEEP: &str = "sweep-paper-per-seed.csv";
/// The comparison's pooled sweep figure (`figures/sweep4.{svg,png}`) and training curves
/// (`figures/curves.{svg,png,csv}`), without extension.
pub const SWEEP4_FIGURE: &str = "sweep4";
/// See [`SWEEP4_FIGURE`].
pub const CURVES_FIGURE: &str = "curves";
/// The paper comparison's summary: both tables, the figures and the wall time of each stage.
pub const COMPARISON_MD: &str = "comparison.md";

/// The training folder of `condition` and `seed` in the pipeline folder `out` whose own seed is
/// `main_seed`: the pipeline's own stages' folders for its seed, `policies/<name>-s<seed>`
/// otherwise.
pub fn policy_dir(out: &Path, condition: &Condition, seed: u64, main_seed: u64) -> PathBuf {
    if seed == main_seed {
        out.join(condition.dir)
    } else {
        out.join(POLICIES)
            .join(format!("{}-s{seed}", condition.name))
    }
}

/// What the pipeline produced.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Task name.
    pub task: String,
    /// Budget name.
    pub budget: String,
    /// Parameter names and the chosen design.
    pub names: Vec<String>,
    /// The chosen design, physical units.
    pub morphology: Vec<f64>,
    /// The blob at the training fidelity, under the training disturbance, random shapes.
    pub blob: EvalResult,
    /// Uniform random actions on the same design and episodes.
    pub random_policy: EvalResult,
    /// The disturbance sweep of the blob.
    pub sweep: Vec<SweepPoint>,
    /// Rollouts MTBO used.
    pub search_rollouts: u64,
    /// Training steps.
    pub training_steps: u64,
    /// Files.
    pub blob_path: String,
    /// The report.
    pub report_path: String,
}

/// `report.md`: the summary as Markdown.
pub fn markdown(s: &Summary) -> String {
    let mut r = format!(
        "# CageCoOpt pipeline: {} ({} budget)\n\n\
         Universal policy trained for {} steps; MTBO used {} rollouts.\n\n\
         ## Chosen design\n\n| parameter | value |\n|---|---|\n",
        s.task, s.budget, s.training_steps, s.search_rollouts
    );
    for (n, v) in s.names.iter().zip(&s.morphology) {
        r.push_str(&format!("| {n} | {v:.5} |\n"));
    }
    let row = |name: &str, e: &EvalResult| {
        format!(
            "| {name} | {:.3} | {:.3}-{:.3} | {} | {:.4} |\n",
            e.success_rate, e.ci_low, e.ci_high, e.episodes, e.mean_mee
        )
    };
    r.push_str(
        "\n## Success under the training disturbance (random shapes)\n\n\
         | policy | success | 95% CI | episodes | mean MEE (J) |\n|---|---|---|---|---|\n",
    );
    r.push_str(&row("int8 blob", &s.blob));
    r.push_str(&row("random actions", &s.random_policy));
    r.push_str(
        "\n## Disturbance sweep (int8 blob)\n\n| sigma | success | 95% CI | mean MEE (J) |\n|---|---|---|---|\n",
    );
    for p in &s.sweep {
        r.push_str(&format!(
            "| {} | {:.3} | {:.3}-{:.3} | {:.4} |\n",
            p.sigma, p.result.success_rate, p.result.ci_low, p.result.ci_high, p.result.mean_mee
        ));
    }
    r.push_str(&format!("\nBlob: `{}`\n", s.blob_path));
    r
}
