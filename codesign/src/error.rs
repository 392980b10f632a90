//! The library's error: each variant says what was wrong with what, so that a user reading it
//! knows which file (and, from serde or our checks, which field or line), which setting, or
//! which two things disagree, and what was expected. The command line prints it as it is.

use std::path::PathBuf;

use crate::io::IoError;

/// What can go wrong in the co-designer's library calls.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written (the file is named).
    #[error(transparent)]
    Io(#[from] IoError),
    /// A file's content is not what it must be: `reason` names the field or line (serde's
    /// message, or ours) and what was expected.
    #[error("{}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// The field or line at fault, and what was wrong.
        reason: String,
    },
    /// A setting (a command-line flag, or the same field of a library call's spec) is out of
    /// its range: `setting` names it, `reason` says what it must be.
    #[error("{setting}{reason}")]
    Setting {
        /// The flag or field, e.g. `--sigma` or `ppo.gamma`.
        setting: &'static str,
        /// What is wrong, starting with a space or a colon (e.g. " 1.5 must be in [0, 1]").
        reason: String,
    },
    /// A file and what it is used with disagree (a policy of another task, a search started
    /// with another policy, a design the blob does not carry).
    #[error("{}: {reason}", path.display())]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// How they disagree.
        reason: String,
    },
    /// A request that cannot be carried out as made (e.g. no policy given, or a sharded run
    /// asked for an unsharded result); `0` says what to do instead.
    #[error("{0}")]
    Request(String),
    /// A set of shards is not the whole of one run, or mixes runs.
    #[error("{0}")]
    Shards(String),
    /// The morphology search could not be made or advanced.
    #[error(transparent)]
    Search(#[from] crate::bo::SearchError),
    /// Quantising or encoding the int8 policy failed.
    #[error(transparent)]
    Export(#[from] crate::export::ExportError),
    /// The int8 network could not be read back from the quantised weights.
    #[error("the quantised network: {0}")]
    Network(shared::policy::NetworkError),
    /// The hardware-in-the-loop control path could not run an episode.
    #[error(transparent)]
    ControlPath(#[from] crate::eval::PathError),
    /// The paper's figures could not be read.
    #[error(transparent)]
    Paper(#[from] crate::paper::PaperError),
    /// A figure could not be drawn or written.
    #[error("{}: {reason}", path.display())]
    Figure {
        /// The figure's file.
        path: PathBuf,
        /// The drawing backend's message.
        reason: String,
    },
}

impl Error {
    /// A setting's error: `setting` then `reason` (which starts with a space or a colon).
    pub fn setting(setting: &'static str, reason: impl Into<String>) -> Error {
        Error::Setting {
            setting,
            reason: reason.into(),
        }
    }

    /// A file's error.
    pub fn file(path: impl Into<PathBuf>, reason: impl ToString) -> Error {
        Error::File {
            path: path.into(),
            reason: reason.to_string(),
        }
    }

    /// A disagreement between `path` and what it is used with.
    pub fn mismatch(path: impl Into<PathBuf>, reason: impl Into<String>) -> Error {
        Error::Mismatch {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// The command line prints library errors as they are.
impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;
