//! `codesign pipeline --ablations`: killed part-way and rerun, it ends with the same outputs as a
//! run never interrupted; its summary names the design, the blob and the report, and the report
//! draws the ablations beside the full method.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

fn pipeline(out: &Path, config: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_codesign"));
    c.args([
        "pipeline",
        "--task",
        "vpush",
        "--quiet",
        "--seed",
        "3",
        "--ablations",
        "--budget",
        "smoke",
    ])
    .arg("--config")
    .arg(config)
    .arg("--out")
    .arg(out);
    c
}

/// Every file under `dir` (relative path, bytes), sorted, as a comparison of two runs needs
/// them: the folder's own name replaced by `DIR` (summary.json and the reports name it), and
/// `metrics.csv` without its last column (steps per second, a wall-clock reading).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, at: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for entry in std::fs::read_dir(at).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
                continue;
            }
            let name = path.strip_prefix(root).unwrap().display().to_string();
            let mut bytes = std::fs::read(&path).unwrap();
            if name.ends_with("metrics.csv") {
                let text = String::from_utf8(bytes).unwrap();
                let rows: Vec<&str> = text
                    .lines()
                    .map(|l| l.rsplit_once(',').unwrap().0)
                    .collect();
                bytes = rows.join("\n").into_bytes();
            } else if let Ok(text) = String::from_utf8(bytes.clone()) {
                bytes = text.replace(root.to_str().unwrap(), "DIR").into_bytes();
            }
            out.push((name, bytes));
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Runs the pipeline into `out` until `reached` exists, then kills it; the run must still have
/// been running then and not have reached `not_yet` (so it died in the stage between).
fn kill_in_stage(out: &Path, config: &Path, reached: &str, not_yet: &str) {
    let mut child = pipeline(out, config).spawn().unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(600);
    while !out.join(reached).exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the pipeline ended before it wrote {reached}"
        );
        assert!(
            std::time::Instant::now() < deadline,
            "{reached} never appeared"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the pipeline ended before the kill"
    );
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        !out.join(not_yet).exists(),
        "killed after {reached} but {not_yet} was written already: the kill missed its stage"
    );
}

#[path = "common/kept_report.rs"]
mod kept_report;
use kept_report::KEPT_REPORT;

fn keep_report(run: &Path) {
    let kept = Path::new(KEPT_REPORT);
    let _ = std::fs::remove_dir_all(kept);
    std::fs::create_dir_all(kept.join("figures")).unwrap();
    std::fs::copy(run.join("report.html"), kept.join("report.html")).unwrap();
    for f in std::fs::read_dir(run.join("figures")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, kept.join("figures").join(f.file_name().unwrap())).unwrap();
    }
}

#[test]
fn a_killed_pipeline_rerun_ends_as_an_uninterrupted_one() {
    let dir = std::env::temp_dir().join(format!("codesign-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A short training run and the smoke budget keep the test fast: what it checks (every
    // stage's files, the report, resuming after a kill in each long stage) is the same at
    // any budget.
    let config = dir.join("config.json");
    std::fs::write(
        &config,
        r#"{"ppo": {"total_steps": 8192, "segment_updates": 1}}"#,
    )
    .unwrap();

    let whole = dir.join("whole");
    let o = pipeline(&whole, &config).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(
        printed.contains("chosen design theta=") && printed.contains("report.html"),
        "{printed}"
    );
    // The report: a page and every figure as SVG, and as PNG where a font exists.
    let page = std::fs::read_to_string(whole.join("report.html")).unwrap();
    let font = std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf").exists();
    for fig in ["training", "sweep", "designs"] {
        let svg =
            std::fs::read_to_string(whole.join("figures").join(format!("{fig}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{fig}.svg");
        assert_eq!(
            whole.join("figures").join(format!("{fig}.png")).exists(),
            font,
            "{fig}.png"
        );
        assert!(
            page.contains(&format!("figures/{fig}.")),
            "{fig} missing from the page"
        );
        if fig != "designs" {
            // Training and sweep figures label the ablations by what they were trained with.
            for label in [
                "w/o MEE, disturbance 0.5",
                "w/ MEE, no disturbance",
                "w/o MEE, no disturbance",
            ] {
                assert!(svg.contains(label), "{fig}.svg lacks '{label}'");
            }
        }
    }

    keep_report(&whole);

    // Killed in each stage that runs long: training (its first checkpoint written), the MTBO
    // search (its first saved state), an ablation's training, and the ablations' sweeps; then
    // left to finish.
    let cut = dir.join("cut");
    kill_in_stage(&cut, &config, "train/checkpoint.bin", "mtbo");
    kill_in_stage(&cut, &config, "mtbo/state.json", "policy.blob");
    kill_in_stage(
        &cut,
        &config,
        "train-nomee/checkpoint.bin",
        "sweep-nomee.csv",
    );
    kill_in_stage(&cut, &config, "sweep-nomee.csv", "summary.json");
    let o = pipeline(&cut, &config).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (outputs(&whole), outputs(&cut));
    let names = |o: &[(String, Vec<u8>)]| o.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&a),
        names(&b),
        "the killed run's files differ in name"
    );
    assert!(a.len() >= 25, "{:?}", names(&a));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after the kills");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
