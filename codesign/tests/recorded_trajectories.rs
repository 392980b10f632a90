//! Recorded trajectories: per world, a seed and a sequence of actions, and the observations,
//! rewards and flags `codesign`'s environment gives for them, bit for bit, in
//! `python/tests/data/trajectories.json`. This test replays them through `codesign::env`; the
//! Python package's test replays the same file through `cagecoopt`, so the two sides agree bit
//! for bit with each other by agreeing with the file.
//!
//! A change that alters a world on purpose rewrites the file in the same commit:
//! `RECORD_TRAJECTORIES=1 cargo test -p codesign --test recorded_trajectories`.

use std::path::PathBuf;

use codesign::env::Env;
use codesign::env::task::{TaskEnv, TaskEnvConfig};
use firmware_sim::scene::Fidelity;
use serde_json::{Value, json};
use shared::task::TaskId;

fn file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../python/tests/data/trajectories.json")
}

/// The worlds recorded: every task in the training world, and Panda-UPush and Scoop on the arm.
fn worlds() -> Vec<(TaskId, Fidelity, u64)> {
    let mut w: Vec<(TaskId, Fidelity, u64)> = TaskId::ALL
        .into_iter()
        .enumerate()
        .map(|(i, t)| (t, Fidelity::Kinematic, 100 + i as u64))
        .collect();
    w.push((TaskId::PandaUPush, Fidelity::Arm, 200));
    w.push((TaskId::Scoop, Fidelity::Arm, 201));
    w
}

const STEPS: usize = 40;

/// Action `k` of a recording: smooth, reaching beyond [-1, 1] so that clipping is exercised.
fn action(k: usize, dim: usize) -> Vec<f64> {
    (0..dim)
        .map(|i| 1.3 * ((k as f64) * 0.37 + i as f64 * 1.1).sin())
        .collect()
}

fn bits(v: &[f64]) -> Vec<String> {
    v.iter().map(|x| format!("{:016x}", x.to_bits())).collect()
}

fn record(task: TaskId, fidelity: Fidelity, seed: u64) -> Value {
    let mut cfg = TaskEnvConfig::new(task);
    cfg.fidelity = fidelity;
    let mut env = TaskEnv::new(cfg);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(seed, &mut obs);
    let first = bits(&obs);
    let mut steps = Vec::new();
    for k in 0..STEPS {
        let a = action(k, env.act_dim());
        let s = env.step(&a, &mut obs);
        steps.push(json!({
            "action": bits(&a),
            "obs": bits(&obs),
            "reward": bits(&[s.reward])[0],
            "mee": bits(&[s.mee])[0],
            "caging": bits(&[s.caging])[0],
            "terminated": s.terminated,
            "truncated": s.truncated,
            "success": s.success,
        }));
        if s.terminated || s.truncated {
            break;
        }
    }
    json!({
        "task": task.name(),
        "fidelity": fidelity.name(),
        "seed": seed,
        "reset_obs": first,
        "steps": steps,
    })
}

#[test]
fn codesign_environments_replay_the_recorded_trajectories_bit_for_bit() {
    let now = Value::Array(
        worlds()
            .into_iter()
            .map(|(t, f, s)| record(t, f, s))
            .collect(),
    );
    if std::env::var_os("RECORD_TRAJECTORIES").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        std::fs::create_dir_all(file().parent().unwrap()).unwrap();
        std::fs::write(file(), text).unwrap();
        return;
    }
    let text = std::fs::read_to_string(file()).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; record it with RECORD_TRAJECTORIES=1",
            file().display()
        )
    });
    let recorded: Value = serde_json::from_str(&text).unwrap();
    let (now, recorded) = (now.as_array().unwrap(), recorded.as_array().unwrap());
    assert_eq!(now.len(), recorded.len(), "worlds recorded");
    for (n, r) in now.iter().zip(recorded) {
        let name = format!("{} ({}, seed {})", n["task"], n["fidelity"], n["seed"]);
        assert_eq!(n["reset_obs"], r["reset_obs"], "{name}: first observation");
        let (ns, rs) = (
            n["steps"].as_array().unwrap(),
            r["steps"].as_array().unwrap(),
        );
        assert_eq!(ns.len(), rs.len(), "{name}: steps");
        for (k, (a, b)) in ns.iter().zip(rs).enumerate() {
            assert_eq!(a, b, "{name}: step {k}");
        }
    }
}
