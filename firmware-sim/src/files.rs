//! Writing files the project's way, for every binary of the workspace (`firmware-sim`'s final
//! state, and `codesign`'s run files through `codesign::io`): a temporary file in the same
//! folder, then a rename, so a reader never sees half a file and an old file is replaced only
//! by a whole new one.

use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file `.<name>.tmp.<pid>` beside it, then a
/// rename); on failure the temporary file is removed and `path` is untouched. After a write,
/// the temporaries of `path` that killed writers left behind are removed too (those whose
/// process no longer runs, read from `/proc`).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp.{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    } else {
        remove_stale_temporaries(path, &name);
    }
    result
}

/// Removes the temporaries `.<name>.tmp.<pid>` beside `path` whose writer no longer runs (a run
/// killed between its write and its rename): a killed run, continued, leaves nothing behind.
/// Which processes run is read from `/proc`; where there is none, nothing is removed.
fn remove_stale_temporaries(path: &Path, name: &str) {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.tmp.");
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !proc.join(pid.to_string()).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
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

    #[test]
    fn a_write_removes_the_temporaries_of_killed_writers_and_keeps_a_running_ones() {
        let dir = std::env::temp_dir().join(format!("fs-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // Above Linux's largest pid (2^22): no process has it. Process 1 always runs.
        let dead = dir.join(".state.json.tmp.4194999");
        let running = dir.join(".state.json.tmp.1");
        let other_file = dir.join(".other.json.tmp.4194999");
        for f in [&dead, &running, &other_file] {
            std::fs::write(f, b"half").unwrap();
        }
        write_atomically(&dir.join("state.json"), b"whole").unwrap();
        assert!(!dead.exists(), "a killed writer's temporary is left");
        assert!(running.exists(), "a running writer's temporary was removed");
        assert!(other_file.exists(), "another file's temporary was removed");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
