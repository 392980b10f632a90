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
            "6fa7b9484e2a256d5bd718f91a1e1c6491bc3cc7472ea1219a2a7a7b4d13e2ae",
            "7de8b8cead7f01dfbd075b0d38c51bce8b8114cc37632853af9e30c1e8b7aa7a",
            "2b4646919f243760d6a5a1dec9e1f7211f43af0b82152d0313eb41df1e9f9b53",
            "0ca31a2cbb4debed1d41018d3ec92b20d8c14e3af29f05478e74f44c145ce5d8",
            "7c60fb7b4fc5fae8a0002e7322a6c66b907dfef3bb3f36188ab967248bc7c45b",
        ],
    ),
    (
        "vpush",
        [
            "57382ed9830b0dcffb4b666fa2d0c3abf97084854ec147611ebe94dc2b81ee9d",
            "9df88a067bda1c771eaa53eaff8ff7ccf51fffed2bbe7150e2271f4fa0803855",
            "b2fb7117e6093c2df5f6b39de18fb258fc68d02a3635f059eda67a25f949431b",
            "ef1bacb3174ec7e13eac1de64475ba18c09cba37dd018cec3ccf5d4e4ff642fa",
            "4c3da469ce96e94076d89ee84924ee010946e9f1ba420045110cc638ca2c3be0",
        ],
    ),
    (
        "panda-upush",
        [
            "3d80f07e9c2f48f75018dca3de6fc1f83f317f44aceaf15dd9f37683fc918658",
            "113394c906293a5bdc589376541b779233bba88f52d663e59459b345b541f6d7",
            "7236cf30a97f6eb3ff23c843f9118fa0a3ce00aa6c168bfdf9284527593cba99",
            "47bca5468d301ed9991fe7fc1b1b0ba4b5a142927cfdcfa6c4de9d599ac0efa0",
            "e36e76fe8e37b06ad9188cc6e864ccf423279149ad6676fb27089e5f8c34b0eb",
        ],
    ),
    (
        "scoop",
        [
            "fd1867dfa710964135959a00aa27e6e60449049032a8bb7eb4fe47bbf392a703",
            "845693f5c96d289f085e3e11e6b88dd148031beebe41c4810024d1051cb781d6",
            "10ded7d7b4919ba7d587e798089e4976b0860609b421ca11f7673231a81dcbae",
            "f123e7e3ad561732c9b77f8e10ac55e615e4fd7f85c6b9999607eeda72752e55",
            "0806841002c9298950a0ef9597a93da3a8cdcac285f37b7dae8440bf05816196",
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
