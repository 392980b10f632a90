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
    let v = &summary["validation"];
    assert_eq!(
        v["states"].as_u64().unwrap() + v["skipped"].as_u64().unwrap(),
        12,
        "{summary}"
    );
    // The statistics are those of the pairs in states.csv (recomputed here from the file).
    let header: Vec<&str> = a.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cf, cr) = (col("fast_j"), col("reference_j"));
    let pairs: Vec<(f64, f64)> = a
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f[cf].parse().ok()?, f[cr].parse().ok()?))
        })
        .collect();
    assert_eq!(
        pairs.len() as u64,
        v["states"].as_u64().unwrap(),
        "{summary}"
    );
    assert!(!pairs.is_empty(), "no state was solved");
    let n = pairs.len() as f64;
    let abs_mean = pairs.iter().map(|(f, r)| (f - r).abs()).sum::<f64>() / n;
    let share =
        |p: &dyn Fn(f64, f64) -> bool| pairs.iter().filter(|(f, r)| p(*f, *r)).count() as f64 / n;
    let close = |key: &str, want: f64| {
        let got = v[key].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "{key}: {got} vs {want}"
        );
    };
    close("abs_mean", abs_mean);
    close("false_caged", share(&|f, r| f > 0.0 && r == 0.0));
    close("false_free", share(&|f, r| f == 0.0 && r > 0.0));
    close(
        "off_by_10_percent",
        share(&|f, r| {
            if r > 0.0 {
                (f - r).abs() > 0.1 * r
            } else {
                f > 0.0
            }
        }),
    );
    let caged = |p: &dyn Fn(f64, f64) -> bool| pairs.iter().filter(|(f, r)| p(*f, *r)).count();
    assert_eq!(
        v["reference_caged"].as_u64().unwrap() as usize,
        caged(&|_, r| r > 0.0)
    );
    let both = caged(&|f, r| f > 0.0 && r > 0.0);
    assert_eq!(v["both_caged"].as_u64().unwrap() as usize, both);
    let mut ratios: Vec<f64> = pairs
        .iter()
        .filter(|(f, r)| *f > 0.0 && *r > 0.0)
        .map(|(f, r)| f / r)
        .collect();
    ratios.sort_by(f64::total_cmp);
    match ratios.get(((ratios.len().max(1) - 1) as f64 * 0.5).round() as usize) {
        Some(median) => close("both_caged_median_ratio", *median),
        None => assert!(v["both_caged_median_ratio"].is_null(), "{summary}"),
    }
    let spearman = v["spearman"].as_f64().unwrap();
    assert!((-1.0..=1.0).contains(&spearman), "{summary}");
    assert!(dir.join("a/scatter.svg").exists());
}
