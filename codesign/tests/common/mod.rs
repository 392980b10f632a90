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
pub fn fails(args: &[&str]) -> String {
    let o = codesign(args);
    assert!(!o.status.success(), "codesign {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
