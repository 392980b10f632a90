//! The files of a `codesign train` folder: `checkpoint.bin` (the whole training state),
//! `best.bin` (the state at the best training success so far), `metrics.csv` (one row per
//! update) and `config.json` (the resolved configuration).

use std::path::{Path, PathBuf};

use shared::task::TaskId;

use crate::env::task::Evaluated;
use crate::error::{Error, Result};
use crate::io::read_bounded;
use crate::ppo::checkpoint::{self, Checkpoint};
use crate::ppo::train::{RECENT, UpdateMetrics};

/// The checkpoint: everything a resume needs (postcard, `crate::ppo::checkpoint`).
pub const CHECKPOINT: &str = "checkpoint.bin";
/// The best policy so far, as the authors' `SaveBestModelCallback` keeps it: the checkpoint of
/// the first update whose success over the last [`RECENT`] training episodes is above that of
/// every update before it, once more than [`BEST_MIN_EPISODES`] episodes have ended.
pub const BEST: &str = "best.bin";
/// Episodes a window must hold before it can name a best policy (the authors' `> 10`).
pub const BEST_MIN_EPISODES: usize = 10;
/// Per-update metrics.
pub const METRICS: &str = "metrics.csv";
/// The resolved configuration.
pub const CONFIG: &str = "config.json";

/// The header of `metrics.csv`.
pub const METRICS_HEADER: &str = "update,steps,episodes,success_rate,mean_return,mean_mee,policy_loss,value_loss,entropy,approx_kl,clip_fraction,learning_rate,fps\n";

/// The file of the run in `dir` that stands for it as `task`'s comparison names it
/// ([`crate::env::task::TrainingDefaults::evaluated`]), whether or not it exists yet.
pub fn policy_file(dir: &Path, task: TaskId) -> PathBuf {
    dir.join(match crate::env::task::rules(task).training().evaluated {
        Evaluated::Final => CHECKPOINT,
        Evaluated::Best => BEST,
    })
}

/// The policy of the trained run in `dir` that the task's comparison evaluates
/// ([`crate::env::task::TrainingDefaults::evaluated`]). A run none of whose windows held more
/// than [`BEST_MIN_EPISODES`] episodes has no best policy, and its final one stands for it; one
/// whose metrics name a best it did not keep (trained before `best.bin` was) is an error that
/// names the file.
pub fn evaluated_policy(dir: &Path, task: TaskId) -> Result<PathBuf> {
    let path = policy_file(dir, task);
    if path.exists() || path == dir.join(CHECKPOINT) {
        return Ok(path);
    }
    let metrics = dir.join(METRICS);
    let rows = std::fs::read_to_string(&metrics).map_err(|e| Error::file(&metrics, e))?;
    match WindowSuccess::best_of_rows(rows.lines().skip(1)) {
        None => Ok(dir.join(CHECKPOINT)),
        Some(_) => Err(Error::file(
            &path,
            "missing: the task evaluates a run's best policy, which this run did not keep (it \
             was trained before codesign kept best.bin); train it again",
        )),
    }
}

/// Reads a checkpoint file (or a run folder's policy, as [`load_checkpoint_with_crc`]), naming
/// the file in every error.
pub fn load_checkpoint(path: &Path) -> Result<Checkpoint> {
    load_checkpoint_with_crc(path).map(|(c, _)| c)
}

/// Whether the training run in `dir` has done all its updates (its checkpoint reads and is at
/// the last one).
pub fn finished(dir: &Path) -> bool {
    load_checkpoint(&dir.join(CHECKPOINT))
        .is_ok_and(|c| c.state.update >= c.state.config.num_updates())
}

/// Reads a checkpoint file and the CRC-32 of its bytes (what a search records so that a resume
/// cannot switch policies), naming the file in every error. `path` may also be a training run's
/// folder: then the policy that stands for the run, as its task's comparison names it
/// ([`evaluated_policy`]; the task is its final checkpoint's).
pub fn load_checkpoint_with_crc(path: &Path) -> Result<(Checkpoint, u32)> {
    read_checkpoint(&resolve_policy(path)?)
}

/// The checkpoint file `path` names: itself, or for a training run's folder the policy that
/// stands for the run ([`evaluated_policy`] of the task its final checkpoint is for).
pub fn resolve_policy(path: &Path) -> Result<PathBuf> {
    if !path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let last_path = path.join(CHECKPOINT);
    let (last, _) = read_checkpoint(&last_path)?;
    let task = last.task().map_err(|e| Error::file(&last_path, e))?;
    evaluated_policy(path, task)
}

fn read_checkpoint(path: &Path) -> Result<(Checkpoint, u32)> {
    let bytes = read_bounded(path, checkpoint::MAX_LEN, "checkpoint")?;
    let c = Checkpoint::decode(&bytes).map_err(|e| Error::file(path, e))?;
    Ok((c, shared::blob::crc32(&bytes)))
}

/// One row of `metrics.csv`: an update's metrics and its throughput, steps per second.
pub fn metrics_row(m: &UpdateMetrics, fps: f64) -> String {
    format!(
        "{},{},{},{:.4},{:.4},{:.6},{:.6},{:.6},{:.5},{:.6},{:.5},{:.3e},{:.0}\n",
        m.update,
        m.global_step,
        m.episodes,
        m.success_rate,
        m.mean_return,
        m.mean_mee,
        m.policy_loss,
        m.value_loss,
        m.entropy,
        m.approx_kl,
        m.clip_fraction,
        m.learning_rate,
        fps
    )
}

/// A window's training success: `successes` of its last `episodes` episodes, compared exactly
/// (as fractions, not as rounded rates).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowSuccess {
    /// Episodes of the window that succeeded.
    pub successes: usize,
    /// Episodes in the window.
    pub episodes: usize,
}

impl WindowSuccess {
    /// Whether this window names a new best policy after `best`: it holds more than
    /// [`BEST_MIN_EPISODES`] episodes and its success is above `best`'s.
    pub fn beats(self, best: Option<WindowSuccess>) -> bool {
        self.episodes > BEST_MIN_EPISODES
            && best.is_none_or(|b| self.successes * b.episodes > b.successes * self.episodes)
    }

    /// The window of one `metrics.csv` row: its last [`RECENT`] episodes (or all, when fewer
    /// have ended) and its success rate. The rate is written with four decimals, so the count
    /// of successes it rounds to is exact for a window of at most [`RECENT`] episodes.
    pub fn from_metrics_row(line: &str) -> Option<WindowSuccess> {
        let mut cols = line.split(',').skip(2);
        let ended: u64 = cols.next()?.parse().ok()?;
        let rate: f64 = cols.next()?.parse().ok()?;
        let episodes = usize::try_from(ended).map_or(RECENT, |e| e.min(RECENT));
        let successes = (rate * episodes as f64).round();
        (rate.is_finite() && (0.0..=episodes as f64).contains(&successes)).then_some(
            WindowSuccess {
                successes: successes as usize,
                episodes,
            },
        )
    }

    /// The best window of a run's `metrics.csv` rows (without the header), the rule of
    /// [`WindowSuccess::beats`] applied row by row as the run applied it.
    pub fn best_of_rows<'a>(rows: impl IntoIterator<Item = &'a str>) -> Option<WindowSuccess> {
        rows.into_iter()
            .filter_map(WindowSuccess::from_metrics_row)
            .fold(None, |best, w| if w.beats(best) { Some(w) } else { best })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(successes: usize, episodes: usize) -> WindowSuccess {
        WindowSuccess {
            successes,
            episodes,
        }
    }

    #[test]
    fn a_window_beats_the_best_only_when_above_it_and_holding_more_than_ten_episodes() {
        assert!(!w(10, 10).beats(None), "ten episodes are not enough");
        assert!(
            w(0, 11).beats(None),
            "the first window of more than ten episodes is the first best, even at 0"
        );
        assert!(w(34, 100).beats(Some(w(1, 3))), "0.34 > 1/3");
        assert!(
            !w(33, 99).beats(Some(w(1, 3))),
            "equal fractions do not beat"
        );
        assert!(!w(50, 100).beats(Some(w(6, 11))), "0.5 < 6/11");
    }

    #[test]
    fn panda_upush_is_evaluated_at_its_best_policy_and_a_run_that_lost_it_is_named() {
        let dir = std::env::temp_dir().join(format!("cco-evaluated-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let row = |episodes: u64| format!("1,2048,{episodes},0.0000,0,0,0,0,0,0,0,1e-4,100\n");
        let metrics = |rows: &str| std::fs::write(dir.join(METRICS), rows).unwrap();
        // Never more than ten episodes in the window: no best, the final policy stands in.
        metrics(&format!("{METRICS_HEADER}{}", row(10)));
        let found = evaluated_policy(&dir, TaskId::PandaUPush).unwrap();
        assert_eq!(found, dir.join(CHECKPOINT));
        // A window that named a best, and no best.bin: the run is older than best.bin.
        metrics(&format!("{METRICS_HEADER}{}{}", row(10), row(11)));
        let e = evaluated_policy(&dir, TaskId::PandaUPush).unwrap_err();
        assert!(e.to_string().contains("best.bin"), "{e}");
        std::fs::write(dir.join(BEST), b"").unwrap();
        let found = evaluated_policy(&dir, TaskId::PandaUPush).unwrap();
        assert_eq!(found, dir.join(BEST));
        // Catch stands at its end, whatever else the folder holds.
        let found = evaluated_policy(&dir, TaskId::Catch).unwrap();
        assert_eq!(found, dir.join(CHECKPOINT));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn metrics_rows_give_the_exact_window_even_where_the_rate_is_rounded() {
        // 1/3 of 12 episodes is written 0.3333; 33 of 99 is written 0.3333 too.
        let row = |episodes: u64, rate: f64| {
            format!("5,10240,{episodes},{rate:.4},1.0,0.1,0,0,0,0,0,1e-4,100")
        };
        assert_eq!(
            WindowSuccess::from_metrics_row(&row(12, 4.0 / 12.0)),
            Some(w(4, 12))
        );
        assert_eq!(
            WindowSuccess::from_metrics_row(&row(99, 33.0 / 99.0)),
            Some(w(33, 99))
        );
        assert_eq!(
            WindowSuccess::from_metrics_row(&row(5000, 0.71)),
            Some(w(71, 100)),
            "past 100 episodes the window is the last 100"
        );
        assert_eq!(WindowSuccess::from_metrics_row("1,2,x,0.5"), None);
        assert_eq!(WindowSuccess::from_metrics_row(&row(10, 1.5)), None);
        let rows = [
            row(4, 1.0),
            row(20, 0.1),
            row(60, 0.5),
            row(200, 0.5),
            row(300, 0.4),
        ];
        assert_eq!(
            WindowSuccess::best_of_rows(rows.iter().map(String::as_str)),
            Some(w(30, 60)),
            "the first window at the highest success; a window of 4 cannot count"
        );
    }
}
