//! Checkpoint files: a training run's whole state at a segment boundary, with the settings of
//! its environments, framed like the policy blob (magic, version, postcard payload, CRC-32).

use serde::{Deserialize, Serialize};
use shared::blob::crc32;
use shared::task::TaskId;

use super::train::TrainState;

/// The first eight bytes of a checkpoint.
pub const MAGIC: [u8; 8] = *b"CCOPCKPT";
/// The format version written and read. Version 2 added the normalisation switches to the
/// hyperparameters; a version-1 checkpoint is refused by name.
pub const VERSION: u16 = 2;
/// No checkpoint is larger (a 2 x 256 network is under 2 MB).
pub const MAX_LEN: usize = 64 << 20;

/// The environment settings a run trained with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSettings {
    /// Task code (`TaskId as u8`).
    pub task: u8,
    /// Disturbance sigma.
    pub sigma: f64,
    /// `w_E` (0: without MEE).
    pub mee_weight: f64,
    /// Episode horizon, actions.
    pub horizon: u32,
}

/// A checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The environments.
    pub env: EnvSettings,
    /// The run.
    pub state: TrainState,
}

/// Why bytes are not a checkpoint.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckpointError {
    /// Not a checkpoint.
    #[error("not a codesign checkpoint (bad magic)")]
    BadMagic,
    /// Another format version.
    #[error("checkpoint format version {0} is not supported (this build reads {VERSION})")]
    Version(u16),
    /// Damaged.
    #[error(
        "checkpoint is truncated or corrupted (CRC-32 stored {stored:#010x}, computed {computed:#010x})"
    )]
    Checksum {
        /// Stored CRC.
        stored: u32,
        /// Computed CRC.
        computed: u32,
    },
    /// The payload does not decode.
    #[error("checkpoint payload does not decode: {0}")]
    Payload(String),
    /// The task code is unknown.
    #[error("checkpoint names unknown task code {0}")]
    Task(u8),
}

impl Checkpoint {
    /// The task.
    pub fn task(&self) -> Result<TaskId, CheckpointError> {
        TaskId::from_code(self.env.task).ok_or(CheckpointError::Task(self.env.task))
    }

    /// The file bytes.
    pub fn encode(&self) -> Vec<u8> {
        let payload = postcard::to_stdvec(self).expect("checkpoints serialise");
        let mut out = Vec::with_capacity(payload.len() + 14);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&payload);
        let crc = crc32(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Reads the file bytes.
    pub fn decode(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
        if bytes.len() < 14 || bytes[..8] != MAGIC {
            return Err(CheckpointError::BadMagic);
        }
        let version = u16::from_le_bytes([bytes[8], bytes[9]]);
        if version != VERSION {
            return Err(CheckpointError::Version(version));
        }
        let end = bytes.len() - 4;
        let stored =
            u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
        let computed = crc32(&bytes[..end]);
        if stored != computed {
            return Err(CheckpointError::Checksum { stored, computed });
        }
        let c: Checkpoint = postcard::from_bytes(&bytes[10..end])
            .map_err(|e| CheckpointError::Payload(e.to_string()))?;
        c.task()?;
        Ok(c)
    }
}
