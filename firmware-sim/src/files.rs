//! Writing files the project's way, for every binary of the workspace (`firmware-sim`'s final
//! state, and `codesign`'s run files through `codesign::io`): a temporary file in the same
//! folder, then a rename, so a reader never sees half a file and an old file is replaced only
//! by a whole new one.

use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file `.<name>.tmp.<pid>` beside it, then a
/// rename); on failure the temporary file is removed and `path` is untouched.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp.{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_and_a_failed_one_leaves_no_temporary_behind() {
        let dir = std::env::temp_dir().join(format!("fs-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state.json");
        write_atomically(&path, b"old").unwrap();
        // A file in a missing folder cannot be written: an error, and nothing left over.
        assert!(write_atomically(&dir.join("missing").join("x.json"), b"new").is_err());
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "{left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
