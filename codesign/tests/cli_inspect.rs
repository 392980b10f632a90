//! `codesign inspect` on a valid blob, a corrupted one and a file that is not a blob.

use std::process::Command;

use shared::blob::{self, MAX_BLOB_LEN, PolicyBlob, Provenance};
use shared::policy::{ACTIVATION_TABLE_LEN, Activation, LayerParams, Network, ObsNorm};
use shared::task::{MAX_OBSERVATION, Morphology, TaskId};

fn write_blob(dir: &std::path::Path) -> std::path::PathBuf {
    let task = TaskId::VPush;
    let spec = task.spec();
    let (obs, act) = (spec.observation.len(), spec.actions.len());
    let w0 = vec![3u8; obs * 8];
    let w1 = vec![250u8; 8 * act];
    let table: Vec<u8> = (0..ACTIVATION_TABLE_LEN).map(|k| (k / 16) as u8).collect();
    let scales = [0.01f32; 8];
    let biases = [0i32; 8];
    let params = [
        LayerParams {
            inputs: obs,
            outputs: 8,
            weights: &w0,
            scales: &scales,
            biases: &biases,
            activation: Activation::Table {
                step: 0.003,
                table: &table,
            },
        },
        LayerParams {
            inputs: 8,
            outputs: act,
            weights: &w1,
            scales: &scales,
            biases: &biases,
            activation: Activation::Linear,
        },
    ];
    let norm = ObsNorm {
        len: obs,
        mean: [0.0; MAX_OBSERVATION],
        gain: [30.0; MAX_OBSERVATION],
    };
    let b = PolicyBlob {
        morphology: Morphology::new(task, &[1.25]).unwrap(),
        network: Network::new(norm, &params).unwrap(),
        action_scale: spec.actions.iter().map(|a| a.scale as f32).collect(),
        period_cycles: 21,
        provenance: Provenance {
            seed: 42,
            training_steps: 123_456,
            success_rate: 0.8,
        },
    };
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = blob::encode(&b, &mut buf).unwrap();
    let path = dir.join("vpush.blob");
    std::fs::write(&path, &buf[..n]).unwrap();
    path
}

fn codesign(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_codesign"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn inspect_prints_the_header_of_a_valid_blob() {
    let dir = std::env::temp_dir().join(format!("codesign-inspect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_blob(&dir);
    let p = path.to_str().unwrap();
    let (ok, out, err) = codesign(&["inspect", p]);
    assert!(ok, "{err}");
    assert!(out.contains("task: vpush"), "{out}");
    assert!(out.contains("theta          1.250000 rad"), "{out}");
    assert!(out.contains("seed 42, 123456 training steps"), "{out}");
    let (ok, out, _) = codesign(&["inspect", p, "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["task"], "vpush");
    assert_eq!(v["layers"][0]["activation"], "table");
    assert_eq!(v["period_cycles"], 21);

    // One flipped bit: refused, non-zero exit, the file and the checksum named.
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[40] ^= 4;
    let bad = dir.join("bad.blob");
    std::fs::write(&bad, &bytes).unwrap();
    let (ok, _, err) = codesign(&["inspect", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("bad.blob") && err.contains("checksum mismatch"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_names_the_file_that_is_not_a_blob() {
    let (ok, _, err) = codesign(&["inspect", "Cargo.toml"]);
    assert!(!ok);
    assert!(
        err.contains("Cargo.toml") && err.contains("bad magic"),
        "{err}"
    );
    let (ok, _, err) = codesign(&["inspect", "no/such/file.blob"]);
    assert!(!ok);
    assert!(err.contains("no/such/file.blob"), "{err}");
}

#[test]
fn tasks_lists_every_task_and_json_parses() {
    let (ok, out, _) = codesign(&["tasks"]);
    assert!(ok);
    for t in TaskId::ALL {
        assert!(out.contains(t.name()), "{t}");
    }
    let (ok, out, _) = codesign(&["tasks", "--task", "scoop", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v[0]["shapes"].as_array().unwrap().len(), 11);
}
