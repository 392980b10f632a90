//! `codesign optimize` end to end on a tiny policy: the files it writes, resuming a finished
//! search reproduces it exactly, mismatched resumes and existing folders are refused, and
//! `export --from-optimize` takes the design it chose.

mod common;

use std::path::Path;

use common::{fails, ok, s};

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn optimize_writes_resumes_refuses_and_feeds_export() {
    let (dir, ckpt) = common::tiny_policy("optimize", 1);
    let opt = dir.join("mtbo");
    let args = |out: &Path, method: &str, extra: &[&str]| {
        common::optimize_args(&ckpt, out, method, 3, extra)
    };
    let printed = ok(&refs(&args(&opt, "mtbo", &[])));
    assert!(printed.contains("best design theta="), "{printed}");

    // history.csv: a header and one row per query (MTBO: one per iteration).
    let history = std::fs::read_to_string(opt.join("history.csv")).unwrap();
    let lines: Vec<&str> = history.lines().collect();
    assert!(
        lines[0].starts_with("iteration,query,theta,shape,valid,score"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), 4, "{history}");
    let best = std::fs::read(opt.join("best.json")).unwrap();

    // Resuming the finished search redoes only the re-evaluation: the same best.json.
    ok(&refs(&args(&opt, "mtbo", &["--resume"])));
    assert_eq!(std::fs::read(opt.join("best.json")).unwrap(), best);
    // A fresh search with the same seed into another folder is the same search.
    let again = dir.join("mtbo-again");
    ok(&refs(&args(&again, "mtbo", &[])));
    assert_eq!(
        std::fs::read(again.join("state.json")).unwrap(),
        std::fs::read(opt.join("state.json")).unwrap()
    );

    // Refusals, each saying what is wrong.
    let e = fails(&refs(&args(&opt, "mtbo", &[])));
    assert!(e.contains("already holds a search"), "{e}");
    let e = fails(&refs(&args(&opt, "ga", &["--resume"])));
    assert!(e.contains("another method"), "{e}");
    let e = fails(&refs(&args(&dir.join("x"), "annealing", &[])));
    // clap names the value and lists the methods.
    assert!(
        e.contains("'annealing'") && e.contains("mtbo, bo, ga, random"),
        "{e}"
    );
    let e = fails(&[
        "optimize",
        "--task",
        "catch",
        "--policy",
        s(&ckpt),
        "--out",
        s(&dir.join("y")),
    ]);
    assert!(e.contains("the policy is for vpush"), "{e}");

    // A state saved before the caging weight was (2026-12-25) resumes with MTBO's, which it
    // was made with: the same best.json. A BO search saved with the lambda BO had before is
    // refused: it would go on under another rule than a new search.
    let edit_state = |dir: &Path, change: &dyn Fn(&mut serde_json::Value)| {
        let path = dir.join("state.json");
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        change(&mut v);
        std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    };
    edit_state(&opt, &|v| {
        assert_eq!(v["caging_weight"], 1.0, "VPush's w' is saved");
        v.as_object_mut().unwrap().remove("caging_weight");
    });
    ok(&refs(&args(&opt, "mtbo", &["--resume"])));
    assert_eq!(std::fs::read(opt.join("best.json")).unwrap(), best);
    let bo = dir.join("bo");
    ok(&refs(&args(&bo, "bo", &[])));
    edit_state(&bo, &|v| {
        assert_eq!(
            v["search"]["config"]["ucb_lambda"], 200.0,
            "the authors' BO lambda"
        );
        v["search"]["config"]["ucb_lambda"] = 1.0.into();
    });
    let e = fails(&refs(&args(&bo, "bo", &["--resume"])));
    assert!(
        e.contains("another acquisition lambda (1, where bo now explores with 200)"),
        "{e}"
    );

    // GA and BO evaluate every shape per design.
    let ga = dir.join("ga");
    ok(&refs(&args(&ga, "ga", &[])));
    let history = std::fs::read_to_string(ga.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 1 + 3 * 4, "{history}");
    assert!(
        history.lines().skip(1).all(|l| l.contains(",all,")),
        "{history}"
    );

    // export takes the chosen design.
    let blob = dir.join("p.blob");
    let export = |extra: &[&'static str]| -> Vec<String> {
        let mut a: Vec<&str> = vec![
            "export",
            "--policy",
            s(&ckpt),
            "--from-optimize",
            s(&opt),
            "--out",
            s(&blob),
            "--states",
            "200",
            "--episodes",
            "2",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect()
    };
    fn strs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    ok(&strs(&export(&[])));
    let shown = ok(&["inspect", s(&blob), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&shown).unwrap();
    let b: serde_json::Value = serde_json::from_slice(&best).unwrap();
    let chosen = b["morphology"][0].as_f64().unwrap();
    let in_blob = v["morphology"][0]["value"]
        .as_f64()
        .or_else(|| v["morphology"][0].as_f64())
        .unwrap_or_else(|| panic!("no morphology in {shown}"));
    assert!((chosen - in_blob).abs() < 1e-12, "{chosen} vs {in_blob}");
    let e = fails(&[
        "export",
        "--policy",
        s(&ckpt),
        "--from-optimize",
        s(&dir.join("none")),
        "--out",
        s(&dir.join("q.blob")),
    ]);
    assert!(e.contains("best.json"), "{e}");

    // Over the error bound, export refuses and leaves the file it would have replaced as it
    // was; told to accept the error, it writes the same blob as before.
    let before = std::fs::read(&blob).unwrap();
    std::fs::write(&blob, b"kept").unwrap();
    let strict = |extra: &[&'static str]| {
        let mut a = vec!["--max-error-p99", "0"];
        a.extend_from_slice(extra);
        export(&a)
    };
    let e = fails(&strs(&strict(&[])));
    assert!(
        e.contains("not written")
            && e.contains("exceeds the bound")
            && e.contains("--accept-error"),
        "{e}"
    );
    assert!(
        e.contains("input rounding"),
        "the refusal says where the error comes from: {e}"
    );
    assert_eq!(std::fs::read(&blob).unwrap(), b"kept");
    ok(&strs(&strict(&["--accept-error"])));
    assert_eq!(std::fs::read(&blob).unwrap(), before);
    let e = fails(&strs(&strict(&["--max-error=-1"])));
    assert!(e.contains("--max-error -1 must be"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
