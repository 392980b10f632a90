//! `codesign train` killed with SIGKILL at several points and continued with `--resume` ends
//! with the checkpoint, the best policy and the metrics of a run never stopped: no row lost,
//! none doubled.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;

/// A training of 20 updates, one segment each; its episodes last at most 100 actions, so that
/// enough of them end for the run to keep a best policy (`best.bin`) from its first update.
fn train_args(out: &Path, resume: bool) -> Vec<String> {
    let config = out.with_extension("json");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    std::fs::write(&config, r#"{"horizon": 100}"#).unwrap();
    let mut a: Vec<String> = [
        "train",
        "--task",
        "vpush",
        "--steps",
        "40960",
        "--seed",
        "3",
        "--checkpoint-every",
        "2048",
        "--config",
        s(&config),
        "--out",
        s(out),
        "--quiet",
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    if resume {
        a.push("--resume".into());
    }
    a
}

/// metrics.csv without its last column (fps, the only wall-clock figure).
fn metrics_without_fps(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("metrics.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

#[test]
fn a_training_killed_anywhere_and_resumed_ends_as_one_never_stopped() {
    let dir = fresh_dir("train-kill");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let args = train_args(&whole, false);
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    // Kill after a few different delays; each restart resumes from the last checkpoint (or
    // starts anew when none was written yet).
    let mut kills = 0;
    for delay_ms in [150u64, 700, 1300, 400, 2100] {
        let resume = killed.join("checkpoint.bin").exists();
        let mut child = Command::new(env!("CARGO_BIN_EXE_codesign"))
            .args(train_args(&killed, resume))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn codesign train");
        std::thread::sleep(Duration::from_millis(delay_ms));
        if child.try_wait().expect("poll").is_none() {
            child.kill().expect("SIGKILL");
            kills += 1;
        }
        let _ = child.wait();
    }
    assert!(
        kills >= 2,
        "only {kills} of the runs were still going when killed"
    );
    let resume = killed.join("checkpoint.bin").exists();
    ok(&train_args(&killed, resume)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    assert_eq!(
        std::fs::read(whole.join("checkpoint.bin")).unwrap(),
        std::fs::read(killed.join("checkpoint.bin")).unwrap(),
        "the checkpoints differ"
    );
    assert_eq!(
        std::fs::read(whole.join("best.bin")).expect("the run keeps its best policy"),
        std::fs::read(killed.join("best.bin")).unwrap(),
        "the best policies differ"
    );
    let (a, b) = (metrics_without_fps(&whole), metrics_without_fps(&killed));
    assert_eq!(a.len(), 21, "a header and one row per update");
    assert_eq!(a, b, "the metrics differ");
    // A finished run is not overwritten by a new one.
    let e = fails(
        &train_args(&whole, false)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(e.contains("already holds a run"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run's folder given as `--policy` is the policy that stands for the run as its task's
/// comparison names it: Panda-UPush's best policy, VPush's final one.
#[test]
fn a_run_folder_as_policy_is_the_policy_that_stands_for_the_run() {
    let dir = fresh_dir("run-folder-policy");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("short.json");
    std::fs::write(&config, r#"{"horizon": 50}"#).unwrap();
    for (task, stands, other) in [
        ("panda-upush", "best.bin", "checkpoint.bin"),
        ("vpush", "checkpoint.bin", "best.bin"),
    ] {
        let run = dir.join(task);
        ok(&[
            "train",
            "--task",
            task,
            "--steps",
            "6144",
            "--seed",
            "2",
            "--config",
            s(&config),
            "--out",
            s(&run),
            "--quiet",
        ]);
        assert_ne!(
            std::fs::read(run.join(stands)).unwrap(),
            std::fs::read(run.join(other)).unwrap(),
            "{task}: the run's best policy is not its end, so the test tells them apart"
        );
        let evaluate = |policy: &Path| {
            let out = ok(&[
                "evaluate",
                "--task",
                task,
                "--policy",
                s(policy),
                "--episodes",
                "4",
                "--json",
                "--quiet",
            ]);
            serde_json::from_str::<serde_json::Value>(&out).unwrap()
        };
        let by_folder = evaluate(&run);
        assert_eq!(by_folder, evaluate(&run.join(stands)), "{task}");
        assert_eq!(
            by_folder["policy"],
            s(&run.join(stands)),
            "named by its file"
        );
        assert_ne!(
            by_folder["result"],
            evaluate(&run.join(other))["result"],
            "{task}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
