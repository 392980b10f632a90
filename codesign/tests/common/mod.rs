//! Running the `codesign` binary from the CLI tests.

use std::path::Path;
use std::process::{Command, Output};

/// `codesign args...`.
pub fn codesign(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_codesign"))
        .args(args)
        .output()
        .expect("codesign runs")
}

/// Runs `codesign args...`, which must succeed; its standard output.
pub fn ok(args: &[&str]) -> String {
    let o = codesign(args);
    assert!(
        o.status.success(),
        "codesign {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `codesign args...`, which must fail; its standard error.
#[allow(dead_code)] // each test file compiles this module; not all of them expect failures
pub fn fails(args: &[&str]) -> String {
    let o = codesign(args);
    assert!(!o.status.success(), "codesign {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// An empty temporary folder `codesign-<tag>-<pid>` (whatever an earlier run left is removed);
/// not created, so that commands which make their own output folder can be pointed at it.
pub fn fresh_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("codesign-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A fresh temporary folder `codesign-<tag>-<pid>` holding a barely trained VPush policy (2,048
/// steps from `seed`): (the folder, its checkpoint).
#[allow(dead_code)] // each test file compiles this module; not all of them train
pub fn tiny_policy(tag: &str, seed: u64) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = fresh_dir(tag);
    let run = dir.join("policy");
    let seed = seed.to_string();
    ok(&[
        "train",
        "--task",
        "vpush",
        "--steps",
        "2048",
        "--seed",
        &seed,
        "--out",
        s(&run),
        "--quiet",
    ]);
    let ckpt = run.join("checkpoint.bin");
    (dir, ckpt)
}

/// `optimize --task vpush --policy CKPT --method M --iterations K --episodes 2 --test-episodes 4
/// --seed 5 --out OUT --quiet` and `extra`: a search small enough for a test.
#[allow(dead_code)] // each test file compiles this module; not all of them optimise
pub fn optimize_args(
    ckpt: &Path,
    out: &Path,
    method: &str,
    iterations: usize,
    extra: &[&str],
) -> Vec<String> {
    let iterations = iterations.to_string();
    let mut v: Vec<String> = [
        "optimize",
        "--task",
        "vpush",
        "--policy",
        s(ckpt),
        "--method",
        method,
        "--iterations",
        &iterations,
        "--episodes",
        "2",
        "--test-episodes",
        "4",
        "--seed",
        "5",
        "--out",
        s(out),
        "--quiet",
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    v.extend(extra.iter().map(|a| a.to_string()));
    v
}
