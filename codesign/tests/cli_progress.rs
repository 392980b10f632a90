//! Progress of the long commands: plain lines on stderr when it is not a terminal (a log, a
//! Slurm job's output), the count reaching the whole; nothing with `--quiet`; stdout unchanged.

mod common;
use common::*;

/// Runs `codesign args` (which must succeed) with and without `--quiet`, whose stderr must be
/// empty and, if `same_stdout`, its stdout that of the run without; the stderr of the run
/// without.
fn stderr_with_and_without_quiet(args: &[&str], same_stdout: bool) -> String {
    let loud = codesign(args);
    assert!(
        loud.status.success(),
        "codesign {args:?}: {}",
        String::from_utf8_lossy(&loud.stderr)
    );
    let mut quiet_args = args.to_vec();
    quiet_args.push("--quiet");
    let quiet = codesign(&quiet_args);
    assert!(quiet.status.success(), "codesign {quiet_args:?}");
    assert_eq!(
        String::from_utf8_lossy(&quiet.stderr),
        "",
        "--quiet printed progress"
    );
    if same_stdout {
        assert_eq!(
            String::from_utf8_lossy(&loud.stdout),
            String::from_utf8_lossy(&quiet.stdout),
            "progress changed the output"
        );
    }
    String::from_utf8_lossy(&loud.stderr).into_owned()
}

/// The last progress line of `label` must report `whole` done, and be the only one that does.
fn ends_at(stderr: &str, label: &str, whole: &str) {
    let done = format!("{label}: {whole} (100 %), ");
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with(&done)).count(),
        1,
        "{stderr}"
    );
    let last = stderr
        .lines()
        .rfind(|l| l.starts_with(&format!("{label}: ")))
        .unwrap_or_else(|| panic!("no `{label}:` progress line in {stderr:?}"));
    assert!(
        last.starts_with(&format!("{label}: {whole} (100 %), ")),
        "{last}"
    );
}

#[test]
fn long_commands_write_progress_lines_to_a_log_and_none_when_quiet() {
    let (dir, ckpt) = tiny_policy("progress", 2);
    let policy = s(&ckpt);

    let train = codesign(&[
        "train",
        "--task",
        "vpush",
        "--steps",
        "2048",
        "--seed",
        "2",
        "--out",
        s(&dir.join("again")),
    ]);
    assert!(train.status.success());
    ends_at(
        &String::from_utf8_lossy(&train.stderr),
        "train",
        "2048/2048 steps",
    );

    let evaluate = |extra: &[&str]| {
        let mut args = vec![
            "evaluate",
            "--policy",
            policy,
            "--task",
            "vpush",
            "--episodes",
            "20",
        ];
        args.extend(extra);
        stderr_with_and_without_quiet(&args, true)
    };
    let e = evaluate(&["--json"]);
    ends_at(&e, "evaluate", "20/20 episodes");
    // A line at every tenth: 20 episodes give at most ten lines and a closing one.
    let lines = e.lines().filter(|l| l.starts_with("evaluate: ")).count();
    assert!((2..=11).contains(&lines), "{e}");

    let e = evaluate(&["--shard", "1/4"]);
    ends_at(&e, "evaluate", "5/5 episodes");

    let e = stderr_with_and_without_quiet(
        &[
            "sweep",
            "--policy",
            policy,
            "--task",
            "vpush",
            "--sigmas",
            "0,0.5,1",
            "--episodes",
            "4",
        ],
        true,
    );
    ends_at(&e, "sweep", "12/12 episodes");

    // optimize and table write state: each run gets its own folder.
    let o = dir.join("search");
    let mut args = optimize_args(&ckpt, &o, "random", 3, &[]);
    args.retain(|a| a != "--quiet");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let loud = codesign(&args);
    assert!(loud.status.success());
    ends_at(
        &String::from_utf8_lossy(&loud.stderr),
        "optimize",
        "3/3 iterations",
    );

    let table = codesign(&[
        "table",
        "--task",
        "vpush",
        "--mee-policies",
        policy,
        "--methods",
        "random",
        "--iterations",
        "2",
        "--episodes",
        "1",
        "--test-episodes",
        "2",
        "--out",
        s(&dir.join("table")),
    ]);
    assert!(table.status.success());
    let e = String::from_utf8_lossy(&table.stderr);
    assert!(
        e.lines()
            .any(|l| l.starts_with("table: search 1/1: random w/ MEE, policy 1 (")),
        "{e}"
    );
    ends_at(&e, "optimize", "2/2 iterations");

    let e = stderr_with_and_without_quiet(
        &[
            "export",
            "--policy",
            policy,
            "--morphology",
            "1.2",
            "--states",
            "200",
            "--episodes",
            "6",
            "--out",
            s(&dir.join("policy.blob")),
        ],
        true,
    );
    ends_at(
        &e,
        "export",
        "12/12 verification episodes (float, then int8)",
    );

    let e = stderr_with_and_without_quiet(
        &[
            "mee-validate",
            "--task",
            "vpush",
            "--states",
            "3",
            "--stride",
            "40",
            "--out",
            s(&dir.join("meeval")),
        ],
        false,
    ); // its line reports the time per query
    ends_at(&e, "mee-validate", "3/3 reference MEE queries");
    let _ = std::fs::remove_dir_all(&dir);
}
