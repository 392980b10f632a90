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
    ])
    .arg("--config")
    .arg(config)
    .arg("--out")
    .arg(out);
    c
}

fn outputs(dir: &Path) -> Vec<Vec<u8>> {
    [
        "summary.json",
        "report.md",
        "sweep.csv",
        "policy.blob",
        "mtbo/state.json",
        "train/checkpoint.bin",
        "train-nomee/checkpoint.bin",
        "train-nodist/checkpoint.bin",
        "train-nomee-nodist/checkpoint.bin",
        "sweep-nomee.csv",
        "sweep-nodist.csv",
        "sweep-nomee-nodist.csv",
    ]
    .iter()
    .map(|f| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")))
    .collect()
}

/// Where the report of this test's pipeline run is kept for the browser test
/// (`report_browser.rs`): the page and its figures.
const KEPT_REPORT: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/pipeline-report");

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
    // A short training run keeps the test fast; everything else is the quick budget.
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

    // Killed twice at different points, then left to finish.
    let cut = dir.join("cut");
    for wait in [1500, 4000] {
        let mut child = pipeline(&cut, &config).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(wait));
        let _ = child.kill();
        let _ = child.wait();
    }
    let o = pipeline(&cut, &config).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (outputs(&whole), outputs(&cut));
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        // summary.json and report.md name their folder; compare them with the folder swapped.
        let (x, y) = (
            String::from_utf8_lossy(x).replace(whole.to_str().unwrap(), "DIR"),
            String::from_utf8_lossy(y).replace(cut.to_str().unwrap(), "DIR"),
        );
        assert!(x == y, "output {k} differs after the kills");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
