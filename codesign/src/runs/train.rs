//! The files of a `codesign train` folder: `checkpoint.bin` (the whole training state),
//! `metrics.csv` (one row per update) and `config.json` (the resolved configuration).

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::read_bounded;
use crate::ppo::checkpoint::{self, Checkpoint};
use crate::ppo::train::UpdateMetrics;

/// The checkpoint: everything a resume needs (postcard, `crate::ppo::checkpoint`).
pub const CHECKPOINT: &str = "checkpoint.bin";
/// Per-update metrics.
pub const METRICS: &str = "metrics.csv";
/// The resolved configuration.
pub const CONFIG: &str = "config.json";

/// The header of `metrics.csv`.
pub const METRICS_HEADER: &str = "update,steps,episodes,success_rate,mean_return,mean_mee,policy_loss,value_loss,entropy,approx_kl,clip_fraction,learning_rate,fps\n";

/// Reads a checkpoint file, naming it in every error.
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
/// cannot switch policies), naming the file in every error.
pub fn load_checkpoint_with_crc(path: &Path) -> Result<(Checkpoint, u32)> {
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
