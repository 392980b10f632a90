//! File input and output with the project's rules: reads are bounded and name the file in
//! every error; writes go to a temporary file in the same folder and are renamed into place, so
//! a crash never leaves half a file where a whole one was.

use std::io::Read;
use std::path::{Path, PathBuf};

/// A file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused.
    #[error("{path}: {source}")]
    Os {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is larger than anything it could validly be.
    #[error("{path}: {len} bytes is larger than any valid {what} ({max} bytes at most)")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        len: u64,
        /// What it should be.
        what: &'static str,
        /// The limit.
        max: usize,
    },
}

fn os(path: &Path) -> impl Fn(std::io::Error) -> IoError + '_ {
    move |source| IoError::Os {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads a file of at most `max` bytes.
pub fn read_bounded(path: &Path, max: usize, what: &'static str) -> Result<Vec<u8>, IoError> {
    let file = std::fs::File::open(path).map_err(os(path))?;
    let mut bytes = Vec::new();
    // One byte past the limit tells "at the limit" from "over it" without trusting metadata.
    file.take(max as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(os(path))?;
    if bytes.len() > max {
        let len = std::fs::metadata(path)
            .map(|m| m.len())
            .unwrap_or(bytes.len() as u64);
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            len,
            what,
            max,
        });
    }
    Ok(bytes)
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    firmware_sim::files::write_atomically(path, bytes).map_err(os(path))
}

/// Creates a folder and its parents.
pub fn create_dir(path: &Path) -> Result<(), IoError> {
    std::fs::create_dir_all(path).map_err(os(path))
}
