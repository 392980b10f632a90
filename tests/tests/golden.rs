//! Golden bytes: per task, the SHA-256 of what the pipeline's stages write from fixed inputs and
//! seeds, so a change that means to keep every output (a refactoring) proves it did.
//!
//! Per task: a short training (`codesign train --task T --steps 8192 --seed 7`), the blob
//! `codesign export` makes of it at the task's midpoint design, a 6-iteration MTBO search's
//! `history.csv`, and the final state of a 1,500-cycle lock-step HIL run of that blob
//! (`firmware-sim serve --final-state` against `runtime run`).
//!
//! A change that alters a task's definition on purpose updates these hashes in the same commit
//! and says why in its message. On a mismatch the test prints every file's new hash, ready to
//! paste.

use std::path::Path;
use std::process::Command;

use hil_tests::*;
use sha2::{Digest, Sha256};
use shared::task::{Morphology, TaskId};

/// (task, checkpoint.bin, config.json, policy.blob, MTBO history.csv, HIL final state).
const GOLDEN: [(&str, [&str; 5]); 4] = [
    (
        "catch",
        [
            "9487ec3dc5aeb83531a62ea4a455d3cb3e4f3fb000462fce491e07d388105609",
            "7de8b8cead7f01dfbd075b0d38c51bce8b8114cc37632853af9e30c1e8b7aa7a",
            "00e1df26c963758869a6e04a82af78b820ced5b535523d32a188801305c742f6",
            "0ca31a2cbb4debed1d41018d3ec92b20d8c14e3af29f05478e74f44c145ce5d8",
            "336f141057c821eeacd24190d5a33fb463caf5ea7671dd48c78dbd4334715606",
        ],
    ),
    (
        "vpush",
        [
            "d146201692bd80443c3f869e49dbcad04f87e69238cc00d2177519d7ba5bb095",
            "9df88a067bda1c771eaa53eaff8ff7ccf51fffed2bbe7150e2271f4fa0803855",
            "c812e63c76f6234e07b56983f0ad3f0719f531a960de51f4322682fd38fd07f3",
            "901b6fdc16ffa1f99cc1f804a686bd62f62a8c29f9f762202138b6a74907842a",
            "e9f2ec3ed3e23efd34daea99e74e0af9bd684b848712c03808d70123eff6e278",
        ],
    ),
    (
        "panda-upush",
        [
            "9674e33176696da929423acb5072e0b86553d00c3956532c36a9a984cd49544e",
            "566809f2f2eb88e5303c9a5a22a3b6a9c299823184077f59f6b296d0c880e7ea",
            "e47d9504123e7a94f9f4c7d2e9b9d629e71cd3f5bcaefcd45c78ab318ae08776",
            "89d02d318ea4f977a767da926291768420e4adcff5709bd1b54da222df0d4045",
            "2624072897cef0ec1e691a8228364b2e2c22595405d93bdada65fdc90112d05f",
        ],
    ),
    (
        "scoop",
        [
            "757c4a21156c2009ee3a5a80a47edae4f4a9d6ad381db6c79bc51d4803cb84d6",
            "4e139f8c1ed4f7cdf97a679dec5c56edb15a1ece7d65f32eb2a4bc207993d6fe",
            "3874d1c272f891f1127ad11507f3223a810e86d3c1c2a00617444dfdcc2ba27e",
            "abec5551f90487cbdddda968d48694d05a443fa7ffa4de57dd1a8c2fe094e15d",
            "80de8aefc946685253292df996157e1c188c89bb1f1666814ffbf683020d3bc9",
        ],
    ),
];

const FILES: [&str; 5] = [
    "checkpoint.bin",
    "config.json",
    "policy.blob",
    "history.csv",
    "hil-final.json",
];

fn sha256(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn codesign(args: &[&str]) {
    let out = Command::new(binary("codesign"))
        .args(args)
        .output()
        .expect("run codesign");
    assert!(
        out.status.success(),
        "codesign {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs every stage for `task` in `dir` and returns the hashes in `FILES`' order.
fn stage_hashes(task: TaskId, dir: &Path) -> [String; 5] {
    let p = |name: &str| dir.join(name).to_str().expect("utf-8 path").to_string();
    let (run, blob, opt, fin) = (p("train"), p("policy.blob"), p("mtbo"), p("hil-final.json"));
    let ckpt = format!("{run}/checkpoint.bin");
    let name = task.name();
    codesign(&[
        "train", "--task", name, "--steps", "8192", "--seed", "7", "--out", &run, "--quiet",
    ]);
    let design = Morphology::midpoint(task)
        .values()
        .iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(",");
    codesign(&[
        "export",
        "--policy",
        &ckpt,
        "--morphology",
        &design,
        "--out",
        &blob,
        "--states",
        "2000",
        "--episodes",
        "4",
    ]);
    codesign(&[
        "optimize",
        "--task",
        name,
        "--policy",
        &ckpt,
        "--method",
        "mtbo",
        "--iterations",
        "6",
        "--episodes",
        "2",
        "--test-episodes",
        "4",
        "--seed",
        "5",
        "--out",
        &opt,
        "--quiet",
    ]);
    let service = unique_service(&format!("golden-{name}"));
    let cycles = "1500";
    let sim = spawn_sim(task, &service, &["--cycles", cycles, "--final-state", &fin]);
    let rt = spawn_runtime(Path::new(&blob), &service, &["--cycles", cycles]);
    let (ok, err) = finish(rt);
    assert!(ok, "{name}: runtime failed: {err}");
    let (ok, err) = finish(sim);
    assert!(ok, "{name}: firmware-sim failed: {err}");
    let files = [
        format!("{run}/checkpoint.bin"),
        format!("{run}/config.json"),
        blob,
        format!("{opt}/history.csv"),
        fin,
    ];
    files.map(|f| sha256(Path::new(&f)))
}

#[test]
fn every_stage_writes_the_golden_bytes_for_every_task() {
    let mut mismatches = Vec::new();
    let mut table = String::new();
    for (name, want) in GOLDEN {
        let task: TaskId = name.parse().expect("task name");
        let dir = temp_dir(&format!("golden-{name}"));
        let got = stage_hashes(task, &dir);
        table.push_str(&format!("    ({name:?}, [\n"));
        for ((file, got), want) in FILES.iter().zip(&got).zip(want) {
            table.push_str(&format!("        {got:?},\n"));
            if got != want {
                mismatches.push(format!("{name} {file}: {got} (golden {want:?})"));
            }
        }
        table.push_str("    ]),\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        mismatches.is_empty(),
        "outputs differ from the golden bytes:\n{}\nthe hashes of this build:\n{table}",
        mismatches.join("\n")
    );
}
