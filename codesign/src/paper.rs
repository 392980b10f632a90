//! The paper's published figures as data: its table of MTBO, BO and GA (Q and N_roll, w/ and
//! w/o MEE, per task) and its disturbance sweeps (success against sigma, per task and training
//! condition). They ship with the crate (`codesign/data/paper_results.json`), so `table` and
//! `report` draw them beside ours without any file from outside the repository; `--paper FILE`
//! reads another file of the same form instead.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use shared::task::TaskId;

use crate::bo::Method;
use crate::io::read_bounded;

/// The figures shipped with the crate.
const EMBEDDED: &str = include_str!("../data/paper_results.json");

/// The paper's figures.
#[derive(Clone, Debug, Deserialize)]
pub struct PaperFigures {
    /// Where the figures come from (the paper's table and figure names).
    pub source: String,
    /// Per method (`"MTBO"`, `"BO"`, `"GA"`): Q per reward setting and task, and N_roll.
    #[serde(rename = "table_Q_mean_std")]
    pub table: BTreeMap<String, PaperMethod>,
    /// Per task (the paper's name, [`paper_name`]) and condition label (`"w/ MEE, w/ dist."`,
    /// ...): success against disturbance sigma.
    #[serde(rename = "disturbance_sweep_success")]
    pub sweeps: BTreeMap<String, BTreeMap<String, PaperSweep>>,
}

/// One method's row of the paper's table.
#[derive(Clone, Debug, Deserialize)]
pub struct PaperMethod {
    /// Q (mean, std) per task, with MEE in the reward and search.
    #[serde(rename = "w/ MEE")]
    pub with_mee: BTreeMap<String, (f64, f64)>,
    /// Q (mean, std) per task, without.
    #[serde(rename = "w/o MEE")]
    pub without_mee: BTreeMap<String, (f64, f64)>,
    /// Rollouts to convergence.
    #[serde(rename = "N_roll")]
    pub n_roll: f64,
}

/// One curve of the paper's sweep figure.
#[derive(Clone, Debug, Deserialize)]
pub struct PaperSweep {
    /// Disturbance sigma of each point (the task's unit: m/s for Catch, N otherwise).
    pub sigma: Vec<f64>,
    /// Success rate at each point.
    pub success: Vec<f64>,
}

/// A figures file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// The file could not be read.
    #[error("{0}")]
    Read(#[from] crate::io::IoError),
    /// The file is not the figures' JSON form; serde's message names the field and position.
    #[error("{path}: {source}")]
    Parse {
        /// The file (`<embedded>` for the crate's own).
        path: PathBuf,
        /// What was wrong.
        source: serde_json::Error,
    },
    /// A sweep's `sigma` and `success` differ in length.
    #[error(
        "{path}: disturbance_sweep_success.{task}.{label}: {sigmas} sigmas but {successes} successes"
    )]
    Sweep {
        /// The file.
        path: PathBuf,
        /// The task's name in the file.
        task: String,
        /// The curve's label.
        label: String,
        /// Length of `sigma`.
        sigmas: usize,
        /// Length of `success`.
        successes: usize,
    },
}

impl PaperFigures {
    /// The figures shipped with the crate.
    pub fn embedded() -> PaperFigures {
        Self::parse(EMBEDDED.as_bytes(), Path::new("<embedded>"))
            .expect("the embedded paper figures parse (tested)")
    }

    /// The figures in `path`, or the embedded ones when `path` is `None`.
    pub fn load(path: Option<&Path>) -> Result<PaperFigures, PaperError> {
        match path {
            None => Ok(Self::embedded()),
            Some(p) => {
                let bytes = read_bounded(p, 16 << 20, "paper results")?;
                Self::parse(&bytes, p)
            }
        }
    }

    fn parse(bytes: &[u8], path: &Path) -> Result<PaperFigures, PaperError> {
        let f: PaperFigures =
            serde_json::from_slice(bytes).map_err(|source| PaperError::Parse {
                path: path.to_path_buf(),
                source,
            })?;
        for (task, curves) in &f.sweeps {
            for (label, c) in curves {
                if c.sigma.len() != c.success.len() {
                    return Err(PaperError::Sweep {
                        path: path.to_path_buf(),
                        task: task.clone(),
                        label: label.clone(),
                        sigmas: c.sigma.len(),
                        successes: c.success.len(),
                    });
                }
            }
        }
        Ok(f)
    }

    /// The paper's Q (mean, std) of `method` on `task`, if it reports that cell.
    pub fn q(&self, task: TaskId, method: Method, with_mee: bool) -> Option<(f64, f64)> {
        let m = self.table.get(&method.name().to_uppercase())?;
        let cells = if with_mee {
            &m.with_mee
        } else {
            &m.without_mee
        };
        cells.get(paper_name(task)).copied()
    }

    /// The paper's N_roll of `method`, if it reports one.
    pub fn n_roll(&self, method: Method) -> Option<f64> {
        self.table
            .get(&method.name().to_uppercase())
            .map(|m| m.n_roll)
    }

    /// The paper's sweep curves of `task` (label, curve), in the file's order of labels.
    pub fn sweeps(&self, task: TaskId) -> impl Iterator<Item = (&str, &PaperSweep)> {
        self.sweeps
            .get(paper_name(task))
            .into_iter()
            .flat_map(|c| c.iter().map(|(l, s)| (l.as_str(), s)))
    }
}

/// The task's name in the paper's figures.
pub fn paper_name(task: TaskId) -> &'static str {
    task.spec().paper_name
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_figures_hold_the_papers_headline_numbers() {
        let p = PaperFigures::embedded();
        assert_eq!(p.q(TaskId::Catch, Method::Mtbo, true), Some((0.91, 0.06)));
        assert_eq!(p.q(TaskId::Scoop, Method::Ga, false), Some((0.73, 0.38)));
        assert_eq!(p.n_roll(Method::Mtbo), Some(650.0));
        assert_eq!(p.n_roll(Method::Ga), Some(1140.0));
        assert_eq!(p.q(TaskId::Catch, Method::Random, true), None);
        for t in [TaskId::Catch, TaskId::VPush, TaskId::Scoop] {
            assert_eq!(p.sweeps(t).count(), 4, "{t}");
        }
    }

    #[test]
    fn a_bad_file_is_named_with_its_field() {
        let dir = std::env::temp_dir().join(format!("codesign-paper-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("p.json");
        std::fs::write(&bad, r#"{"source": "x", "table_Q_mean_std": {}, "disturbance_sweep_success": {"Catch": {"c": {"sigma": [0, 1], "success": [1]}}}}"#).unwrap();
        let e = PaperFigures::load(Some(&bad)).unwrap_err().to_string();
        assert!(e.contains("p.json") && e.contains("Catch.c"), "{e}");
        std::fs::write(&bad, r#"{"source": "x", "table_Q_mean_std": 3}"#).unwrap();
        let e = PaperFigures::load(Some(&bad)).unwrap_err().to_string();
        assert!(e.contains("p.json") && e.contains("line 1"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
