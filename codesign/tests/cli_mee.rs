//! `codesign mee` and `codesign mee-validate` from the command line.

mod common;
use common::*;

#[test]
fn mee_answers_a_v_slide_and_writes_its_path_and_picture() {
    let dir = fresh_dir("mee");
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("path.csv"), dir.join("escape.svg"));
    let out = ok(&[
        "mee",
        "--task",
        "vpush",
        "--morphology",
        "1.5707963",
        "--shape",
        "circle",
        "--object-pose",
        "0.4,0.05,0",
        "--path-csv",
        s(&csv),
        "--svg",
        s(&svg),
        "--json",
    ]);
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    // On the V's axis the cheapest escape is the straight slide the fast formula charges.
    let fast = j["fast"].as_f64().unwrap();
    for solver in ["grid", "sampling"] {
        let e = j[solver]["mee"].as_f64().unwrap();
        assert!(
            (e - fast).abs() / fast < 0.05,
            "{solver} {e} vs fast {fast}"
        );
    }
    let path = std::fs::read_to_string(&csv).unwrap();
    assert!(
        path.starts_with("u,v,angle\n") && path.lines().count() >= 3,
        "{path}"
    );
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn mee_refuses_bad_poses_and_designs_by_name() {
    let e = fails(&[
        "mee",
        "--task",
        "vpush",
        "--morphology",
        "1.5",
        "--object-pose",
        "0.4,0",
    ]);
    assert!(
        e.contains("--object-pose needs three finite numbers"),
        "{e}"
    );
    let e = fails(&[
        "mee",
        "--task",
        "vpush",
        "--morphology",
        "9",
        "--object-pose",
        "0,0,0",
    ]);
    assert!(e.contains("--morphology"), "{e}");
    let e = fails(&[
        "mee",
        "--task",
        "scoop",
        "--morphology",
        "0.045,30",
        "--object-pose",
        "0,0,0",
        "--gripper",
        "-1,0",
    ]);
    assert!(e.contains("--gripper"), "{e}");
    let e = fails(&["bench-mee", "--cells", "100000"]);
    assert!(e.contains("--cells 100000"), "{e}");
    let e = fails(&[
        "mee-validate",
        "--task",
        "vpush",
        "--states",
        "5",
        "--method",
        "fast",
        "--out",
        "x",
    ]);
    assert!(e.contains("--method must be grid or sampling"), "{e}");
}

#[test]
fn mee_validate_writes_its_statistics_and_is_repeatable() {
    let dir = fresh_dir("meeval");
    let run = |out: &std::path::Path| {
        ok(&[
            "mee-validate",
            "--task",
            "vpush",
            "--states",
            "12",
            "--stride",
            "40",
            "--seed",
            "3",
            "--out",
            s(out),
        ]);
        std::fs::read_to_string(out.join("states.csv")).unwrap()
    };
    let (a, b) = (run(&dir.join("a")), run(&dir.join("b")));
    assert_eq!(a, b);
    assert_eq!(a.lines().count(), 13, "{a}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["validation"]["states"], 12, "{summary}");
    assert!(dir.join("a/scatter.svg").exists());
}
