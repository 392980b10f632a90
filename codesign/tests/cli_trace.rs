//! `codesign trace` runs the evaluation's own episode: its actions, return, mean MEE and verdict
//! are those `evaluate` counts for the same index, with mean actions and sampled ones, and the
//! same trace twice is the same file.

mod common;

use common::*;

/// Episode `index` of `evaluate --seed 7` of `ckpt`, from its shard line: (success, return,
/// mean MEE, actions).
fn evaluated(ckpt: &str, index: usize, stochastic: bool) -> (bool, f64, f64, u64) {
    let mut args = vec![
        "evaluate",
        "--task",
        "vpush",
        "--policy",
        ckpt,
        "--episodes",
        "3",
        "--seed",
        "7",
        "--shard",
        "0/1",
        "--quiet",
    ];
    if stochastic {
        args.push("--stochastic");
    }
    let line: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
    let o = &line["outcomes"][index];
    assert_eq!(o["index"], index, "{line}");
    (
        o["success"].as_bool().unwrap(),
        o["ret"].as_f64().unwrap(),
        o["mee"].as_f64().unwrap(),
        o["actions"].as_u64().unwrap(),
    )
}

#[test]
fn a_traced_episode_is_the_evaluations_episode() {
    let (dir, ckpt) = tiny_policy("trace", 3);
    for stochastic in [false, true] {
        for index in [0usize, 2] {
            let csv = dir.join(format!("trace-{index}-{stochastic}.csv"));
            let episode = index.to_string();
            let mut args = vec![
                "trace",
                "--task",
                "vpush",
                "--policy",
                s(&ckpt),
                "--episode",
                &episode,
                "--seed",
                "7",
                "--csv",
                s(&csv),
            ];
            if stochastic {
                args.push("--stochastic");
            }
            let said = ok(&args);
            let text = std::fs::read_to_string(&csv).unwrap();
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
            let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
            assert!(rows.iter().all(|r| r.len() == header.len()), "{text}");
            // The return and the MEE summed in the episode's order, as the evaluation sums them.
            let sum = |c: usize| {
                rows.iter()
                    .map(|r| r[c].parse::<f64>().unwrap())
                    .sum::<f64>()
            };
            let last = rows.last().unwrap();
            let (success, ret, mee, actions) = evaluated(s(&ckpt), index, stochastic);
            assert_eq!(rows.len() as u64, actions, "{said}");
            assert_eq!(sum(col("reward")).to_bits(), ret.to_bits(), "{said}");
            assert_eq!(
                (sum(col("mee_j")) / rows.len() as f64).to_bits(),
                mee.to_bits(),
                "{said}"
            );
            assert_eq!(last[col("success")], success.to_string(), "{said}");
            assert!(
                last[col("terminated")] == "true" || last[col("truncated")] == "true",
                "the last row ends the episode: {last:?}"
            );
            assert!(said.contains(&format!("after {actions} actions")), "{said}");
            // Again: the same bytes.
            let again = dir.join("again.csv");
            let mut args2 = args.clone();
            let at = args2.iter().position(|a| *a == s(&csv)).unwrap();
            args2[at] = s(&again);
            ok(&args2);
            assert_eq!(std::fs::read(&again).unwrap(), text.as_bytes());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn trace_refuses_what_it_cannot_run_and_names_it() {
    let (dir, ckpt) = tiny_policy("trace-refuses", 4);
    let refused = |extra: &[&str]| {
        let mut args = vec!["trace", "--policy", s(&ckpt)];
        args.extend_from_slice(extra);
        fails(&args)
    };
    let e = refused(&["--task", "catch"]);
    assert!(
        e.contains("checkpoint.bin") && e.contains("not catch"),
        "{e}"
    );
    let e = refused(&["--task", "vpush", "--sigma", "-1"]);
    assert!(e.contains("--sigma"), "{e}");
    let e = refused(&["--task", "vpush", "--shape", "nope"]);
    assert!(e.contains("nope"), "{e}");
    // A refused trace leaves the file it was to write as it was.
    let kept = dir.join("kept.csv");
    std::fs::write(&kept, "old").unwrap();
    let e = refused(&["--task", "vpush", "--sigma", "nan", "--csv", s(&kept)]);
    assert!(e.contains("--sigma"), "{e}");
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "old");
    let missing = dir.join("no-such-folder").join("t.csv");
    let e = refused(&["--task", "vpush", "--csv", s(&missing)]);
    assert!(e.contains("no-such-folder"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
