//! runtime <-> firmware-sim over iceoryx2, in lock-step: Panda-UPush (arm) and Scoop, the two
//! tasks the paper ran on hardware.

use hil_tests::*;
use shared::task::TaskId;

/// One lock-step HIL run: (sim final-state JSON, runtime summary JSON).
fn hil_run(
    task: TaskId,
    blob: &std::path::Path,
    cycles: u64,
    dir: &std::path::Path,
    tag: &str,
) -> (serde_json::Value, serde_json::Value) {
    let n = cycles.to_string();
    hil_run_with(task, blob, dir, tag, &["--cycles", &n], &["--cycles", &n])
}

/// A lock-step HIL run with extra arguments for each side (both write their JSON into `dir`):
/// (sim final-state JSON, runtime summary JSON). Both must succeed.
fn hil_run_with(
    task: TaskId,
    blob: &std::path::Path,
    dir: &std::path::Path,
    tag: &str,
    sim_args: &[&str],
    rt_args: &[&str],
) -> (serde_json::Value, serde_json::Value) {
    let service = unique_service(tag);
    let (fs, rs) = (
        dir.join(format!("{tag}-sim.json")),
        dir.join(format!("{tag}-rt.json")),
    );
    let mut sim_args = sim_args.to_vec();
    sim_args.extend(["--final-state", fs.to_str().unwrap()]);
    let mut rt_args = rt_args.to_vec();
    rt_args.extend(["--summary-json", rs.to_str().unwrap()]);
    let sim = spawn_sim(task, &service, &sim_args);
    let rt = spawn_runtime(blob, &service, &rt_args);
    let (ok, err) = finish(rt);
    assert!(ok, "runtime failed: {err}");
    let (ok, err) = finish(sim);
    assert!(ok, "firmware-sim failed: {err}");
    (read_json(&fs), read_json(&rs))
}

/// The tool's speed in the simulator's final state, m/s.
fn tool_speed(sim: &serde_json::Value) -> f64 {
    sim["last_state"]["tool_twist"]
        .as_array()
        .unwrap()
        .iter()
        .take(3)
        .map(|v| v.as_f64().unwrap().powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn lockstep_hil_is_allocation_free_deterministic_and_equal_to_the_in_process_path() {
    for task in [TaskId::PandaUPush, TaskId::Scoop] {
        let dir = temp_dir(task.name());
        let bytes = blob_bytes(task, 1);
        let blob = dir.join("policy.blob");
        std::fs::write(&blob, &bytes).unwrap();
        let cycles = 1500;
        let (sim_a, rt_a) = hil_run(task, &blob, cycles, &dir, "a");
        let (sim_b, _) = hil_run(task, &blob, cycles, &dir, "b");
        assert_eq!(rt_a["allocations_in_loop"], 0, "{task}: {rt_a}");
        assert_eq!(rt_a["safe_stops"], 0, "{task}: {rt_a}");
        assert_eq!(rt_a["stale_cycles"], 0, "{task}: {rt_a}");
        assert_eq!(sim_a["commands"], cycles, "{task}: {sim_a}");
        assert_eq!(sim_a["missed"], 0, "{task}: {sim_a}");
        // The robot's budget ran out first: it braked and said so, and the runtime ended on it.
        assert_eq!(sim_a["end"], "cycles", "{task}: {sim_a}");
        assert_eq!(rt_a["end"], "robot-ended", "{task}: {rt_a}");
        // Two HIL runs end in the same state, bit for bit (serde_json prints shortest round-trip
        // decimals and, with `float_roundtrip`, parses them back exactly).
        assert_eq!(
            sim_a["last_state"], sim_b["last_state"],
            "{task}: HIL runs differ"
        );
        // ... and so does the same control path run in one process.
        let local = in_process(task, &bytes, 5, cycles);
        let s = &sim_a["last_state"];
        let same = |key: &str, v: &[f64]| {
            let w: Vec<f64> = s[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            w.iter().zip(v).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        assert_eq!(s["seq"], local.seq);
        assert!(
            same("object_pose", &local.object_pose),
            "{task}: object differs from in-process"
        );
        assert!(
            same("tool_pose", &local.tool_pose),
            "{task}: tool differs from in-process"
        );
        assert!(
            same("joints", &local.joints),
            "{task}: joints differ from in-process"
        );
        // The tool moved: the test exercised the path, not a robot at rest.
        let start = in_process(task, &bytes, 5, 1);
        assert_ne!(start.joints, local.joints, "{task}: nothing moved");
    }
}

#[test]
fn a_run_that_reaches_its_cycle_count_brings_the_arm_to_rest_and_ends_without_a_reflex() {
    for task in [TaskId::PandaUPush, TaskId::Scoop] {
        let dir = temp_dir(&format!("graceful-{}", task.name()));
        let blob = dir.join("policy.blob");
        std::fs::write(&blob, blob_bytes(task, 1)).unwrap();
        let cycles = 1500u64;
        // The robot has no budget of its own: the runtime ends the episode.
        let (sim, rt) = hil_run_with(task, &blob, &dir, "graceful", &[], &["--cycles", "1500"]);
        assert_eq!(rt["end"], "cycles", "{task}: {rt}");
        assert_eq!(
            rt["allocations_in_loop"], 0,
            "{task}: the ramp allocated: {rt}"
        );
        assert_eq!(sim["end"], "episode-done", "{task}: {sim}");
        assert_eq!(sim["reflex_stops"], 0, "{task}: {sim}");
        assert_eq!(sim["missed"], 0, "{task}: {sim}");
        assert_eq!(rt["safe_stops"], 0, "{task}: {rt}");
        let ramp = rt["ramp_cycles"].as_u64().unwrap();
        assert!(ramp > 0, "{task}: the tool was moving, yet no ramp: {rt}");
        assert_eq!(sim["ramp_cycles"], ramp, "{task}: {sim}");
        // Every state was answered: the policy's cycles, the ramp, and the EPISODE_DONE.
        assert_eq!(sim["commands"], cycles + ramp + 1, "{task}: {sim}");
        // The commands ramped to zero within the limits (`shared::control`'s test) and held it
        // until the arm, which lags its command, was still.
        let speed = tool_speed(&sim);
        eprintln!("{task}: ramp {ramp} cycles, tool speed at EPISODE_DONE {speed:.2e} m/s");
        assert!(
            speed < 5e-3,
            "{task}: the tool still moves at {speed} m/s: {sim}"
        );
    }
}

#[test]
fn a_frozen_robot_brings_a_safe_stop_and_resumes_when_allowed() {
    /// The freeze run, with or without resuming: (runtime summary, the robot's final state).
    fn frozen(resume: bool) -> (serde_json::Value, serde_json::Value) {
        let task = TaskId::PandaUPush;
        let dir = temp_dir("freeze");
        let blob = dir.join("policy.blob");
        std::fs::write(&blob, blob_bytes(task, 2)).unwrap();
        let service = unique_service("freeze");
        let (rs, fs) = (dir.join("rt.json"), dir.join("sim.json"));
        // The robot freezes for 1.5 s at cycle 300; the runtime times out every 20 ms.
        let sim = spawn_sim(
            task,
            &service,
            &[
                "--cycles",
                "800",
                "--freeze-at",
                "300",
                "--freeze-ms",
                "1500",
                "--final-state",
                fs.to_str().unwrap(),
            ],
        );
        let mut args = vec![
            "--cycles",
            "800",
            "--state-timeout-ms",
            "20",
            "--give-up-after",
            "1000",
            "--summary-json",
            rs.to_str().unwrap(),
        ];
        if resume {
            args.push("--resume-after-stop");
        }
        let rt = spawn_runtime(&blob, &service, &args);
        let (ok, err) = finish(sim);
        assert!(ok, "{err}");
        let (ok, err) = finish(rt);
        assert!(ok, "{err}");
        (read_json(&rs), read_json(&fs))
    }
    let speed = tool_speed;
    for resume in [true, false] {
        let (r, sim) = frozen(resume);
        assert!(r["safe_stops"].as_u64().unwrap() >= 1, "{r}");
        assert!(r["stale_cycles"].as_u64().unwrap() >= 20, "{r}");
        // Every robot cycle was answered to the end: the last state used is the robot's last.
        assert_eq!(r["last_state"]["seq"], 800, "{r}");
        let v = speed(&sim);
        if resume {
            // The policy drives the tool again after the freeze.
            assert!(v > 1e-2, "resumed, yet the tool ends at {v} m/s: {sim}");
        } else {
            // Without the operator's leave the tool stays at rest after its stop (the arm's
            // joint servo leaves micrometres per second).
            assert!(v < 1e-4, "not resumed, yet the tool ends at {v} m/s: {sim}");
        }
    }
}

#[test]
fn a_killed_runtime_leaves_the_robot_stopped_by_its_reflex_and_a_new_one_can_take_over() {
    use shared::wire::state_flags::REFLEX_STOP;
    let task = TaskId::Scoop;
    let dir = temp_dir("kill");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 3)).unwrap();
    let service = unique_service("kill");
    let fs = dir.join("sim.json");
    // A session longer than the test (the second runtime ends it); a cycle without a command
    // waits 5 ms, so the reflex comes 100 ms after the runtime dies. Each step waits for what the
    // robot reports, not for a guess of how long the other side takes.
    let mut sim = spawn_sim(
        task,
        &service,
        &[
            "--cycles",
            "100000000",
            "--cycle-timeout-ms",
            "5",
            "--final-state",
            fs.to_str().unwrap(),
        ],
    );
    let watch = StateWatch::open(&service).expect("watch the robot's states");
    let mut rt = spawn_runtime(&blob, &service, &[]);
    let driven = watch_until(&watch, &mut [&mut sim, &mut rt], "past cycle 100", |s| {
        s.seq >= 100
    });
    assert_eq!(driven.flags & REFLEX_STOP, 0, "{driven:?}");
    rt.kill().unwrap(); // SIGKILL: no cleanup of its iceoryx2 resources.
    let _ = rt.wait();
    let stopped = watch_until(&watch, &mut [&mut sim], "flagged REFLEX_STOP", |s| {
        s.flags & REFLEX_STOP != 0
    });
    drop(watch);
    // A new runtime on the same service starts without manual cleanup, drives 1,000 cycles
    // and ends the episode.
    let rs = dir.join("rt2.json");
    let rt2 = spawn_runtime(
        &blob,
        &service,
        &[
            "--cycles",
            "1000",
            "--give-up-after",
            "50",
            "--state-timeout-ms",
            "50",
            "--summary-json",
            rs.to_str().unwrap(),
        ],
    );
    let (ok2, err2) = finish(rt2);
    if !ok2 {
        let _ = sim.kill();
    }
    let (ok, err) = finish(sim);
    assert!(ok2, "second runtime: {err2}");
    assert!(ok, "{err}");
    let (s, r2) = (read_json(&fs), read_json(&rs));
    assert!(s["reflex_stops"].as_u64().unwrap() >= 1, "{s}");
    assert_eq!(s["end"], "episode-done", "{s}");
    // The second runtime drove the robot from after the reflex to the episode's end, and the
    // reflex cleared once its commands came.
    assert!(r2["robot_cycles"].as_u64().unwrap() >= 1000, "{r2}");
    assert!(
        r2["last_state"]["seq"].as_u64().unwrap() > stopped.seq,
        "{r2} {stopped:?}"
    );
    assert_eq!(s["last_state"]["seq"], r2["last_state"]["seq"], "{s} {r2}");
    let flags = s["last_state"]["flags"].as_u64().unwrap() as u32;
    assert_eq!(flags & REFLEX_STOP, 0, "the reflex did not clear: {s}");
}

#[test]
fn corrupted_and_wrong_task_blobs_are_refused() {
    let dir = temp_dir("refuse");
    let mut bytes = blob_bytes(TaskId::Scoop, 4);
    let good = dir.join("scoop.blob");
    std::fs::write(&good, &bytes).unwrap();
    bytes[100] ^= 1;
    let bad = dir.join("bad.blob");
    std::fs::write(&bad, &bytes).unwrap();
    let (ok, err) = finish(spawn_runtime(
        &bad,
        &unique_service("bad"),
        &["--cycles", "1"],
    ));
    assert!(!ok);
    assert!(
        err.contains("bad.blob") && err.contains("checksum"),
        "{err}"
    );
    // A Scoop blob against a Panda-UPush robot.
    let service = unique_service("wrong");
    let mut sim = spawn_sim(TaskId::PandaUPush, &service, &["--cycles", "5"]);
    let (ok, err) = finish(spawn_runtime(&good, &service, &["--cycles", "10"]));
    assert!(!ok);
    assert!(err.contains("refusing") && err.contains("scoop"), "{err}");
    // The robot still waits for its first command: stop it.
    sim.kill().unwrap();
    let _ = sim.wait();
}

#[test]
fn evaluate_blob_at_arm_fidelity_is_the_lockstep_hil_path() {
    use codesign::env::task::{TaskEnvConfig, episode_scene};
    use codesign::eval::controller_episode;
    // The episode `codesign evaluate --blob FILE --fidelity arm` runs for this seed, in process...
    let task = TaskId::Scoop;
    let dir = temp_dir("evaluate-blob");
    let bytes = blob_bytes(task, 3);
    let path = dir.join("policy.blob");
    std::fs::write(&path, &bytes).unwrap();
    let blob = shared::blob::decode(&bytes).unwrap();
    let mut config = TaskEnvConfig::new(task);
    config.fidelity = firmware_sim::Fidelity::Arm;
    let seed = 17;
    let episode = controller_episode(&blob, &config, seed).unwrap();
    config.morphology = Some(blob.morphology.clone());
    let (morphology, shape, scene) = episode_scene(&config, seed);
    // ... and the same episode served over iceoryx2 to `runtime run`, in lock-step.
    let service = unique_service("evaluate-blob");
    let final_state = dir.join("sim.json");
    let design: Vec<String> = morphology.values().iter().map(|v| v.to_string()).collect();
    let shape_name = task.spec().shapes[shape.0 as usize].name;
    let cycles = episode.cycles.to_string();
    let sim = std::process::Command::new(binary("firmware-sim"))
        .args([
            "serve",
            "--task",
            task.name(),
            "--service",
            &service,
            "--fidelity",
            "arm",
        ])
        .args([
            "--seed",
            &scene.seed.to_string(),
            "--sigma",
            &scene.sigma.to_string(),
        ])
        .args(["--morphology", &design.join(","), "--shape", shape_name])
        .args([
            "--cycles",
            &cycles,
            "--final-state",
            final_state.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn firmware-sim");
    let summary = dir.join("rt.json");
    let rt = spawn_runtime(
        &path,
        &service,
        &[
            "--shape",
            shape_name,
            "--cycles",
            &cycles,
            "--summary-json",
            summary.to_str().unwrap(),
        ],
    );
    let (ok, err) = finish(rt);
    assert!(ok, "runtime failed: {err}");
    let (ok, err) = finish(sim);
    assert!(ok, "firmware-sim failed: {err}");
    // The runtime judged the same states by the same rule as the in-process episode.
    let r = read_json(&summary);
    let period = u64::from(blob.period_cycles);
    assert_eq!(r["outcome"]["judged"], episode.cycles / period, "{r}");
    assert_eq!(r["outcome"]["success"], episode.success, "{r}");
    let s = &read_json(&final_state)["last_state"];
    let bits = |key: &str| -> Vec<u64> {
        s[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().to_bits())
            .collect()
    };
    let local = episode.last_state;
    assert_eq!(s["seq"], local.seq);
    let expect = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    assert_eq!(
        bits("object_pose"),
        expect(&local.object_pose),
        "object differs"
    );
    assert_eq!(bits("tool_pose"), expect(&local.tool_pose), "tool differs");
    assert_eq!(bits("joints"), expect(&local.joints), "joints differ");
    assert!(episode.cycles > 100, "the episode ran: {episode:?}");
}

#[test]
fn nan_states_bring_a_safe_stop_and_never_a_non_finite_command() {
    let task = TaskId::PandaUPush;
    let dir = temp_dir("nan");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 4)).unwrap();
    let service = unique_service("nan");
    let (fs, rs) = (dir.join("sim.json"), dir.join("rt.json"));
    // Five states with a NaN object pose from cycle 300, then sane ones again.
    let sim = spawn_sim(
        task,
        &service,
        &[
            "--cycles",
            "700",
            "--nan-at",
            "300",
            "--nan-cycles",
            "5",
            "--final-state",
            fs.to_str().unwrap(),
        ],
    );
    let rt = spawn_runtime(
        &blob,
        &service,
        &["--cycles", "700", "--summary-json", rs.to_str().unwrap()],
    );
    let (ok, err) = finish(rt);
    assert!(ok, "runtime failed: {err}");
    let (ok, err) = finish(sim);
    assert!(ok, "firmware-sim failed: {err}");
    let (sim, r) = (read_json(&fs), read_json(&rs));
    assert_eq!(sim["nan_states"], 5, "{sim}");
    assert!(r["safe_stops"].as_u64().unwrap() >= 1, "{r}");
    // Every state was answered (lock-step), and what the robot did with the answers stayed
    // finite: a NaN velocity would have put NaN into its joints.
    assert_eq!(sim["commands"], 700, "{sim}");
    assert_eq!(sim["missed"], 0, "{sim}");
    let finite = |key: &str| {
        sim["last_state"][key]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.as_f64().is_some_and(f64::is_finite))
    };
    assert!(
        finite("joints") && finite("tool_pose") && finite("tool_twist"),
        "{sim}"
    );
    // Without --resume-after-stop the robot is brought to rest and held there.
    let speed: f64 = sim["last_state"]["tool_twist"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().abs())
        .sum();
    // The arm's integrator leaves joint velocities of about 1e-6 rad/s once it has stopped; a
    // tool still moving goes at centimetres per second.
    assert!(speed < 1e-5, "still moving after the safe stop: {sim}");
}

#[test]
fn late_out_of_order_states_are_skipped_without_a_safe_stop() {
    let task = TaskId::PandaUPush;
    let dir = temp_dir("late");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 5)).unwrap();
    // One state in 20 comes 3 cycles late, after newer ones: the runtime must answer the newest,
    // ignore the old one when it turns up, and still stop at the robot's 600th cycle. The robot
    // waits 150 ms for a command, the runtime 20 ms for a state: a late state costs ~7 stale
    // turns, two late in a row ~14, under the 20 that make a safe stop.
    let (sim, r) = hil_run_with(
        task,
        &blob,
        &dir,
        "late",
        &[
            "--cycles",
            "600",
            "--delay",
            "0.05",
            "--delay-cycles",
            "3",
            "--fault-seed",
            "9",
            "--cycle-timeout-ms",
            "150",
        ],
        &["--cycles", "600", "--state-timeout-ms", "20"],
    );
    let delayed = sim["delayed"].as_u64().unwrap();
    assert!(delayed >= 10, "the fault fired: {sim}");
    // A delayed state costs the robot at most its own cycle's command; never a safe stop.
    assert!(sim["missed"].as_u64().unwrap() <= delayed, "{sim}");
    assert_eq!(sim["reflex_stops"], 0, "{sim}");
    assert_eq!(r["safe_stops"], 0, "{r}");
    assert_eq!(r["robot_cycles"], 600, "{r}");
    assert_eq!(r["last_state"]["seq"], 600, "{r}");
    assert!(
        sim["last_state"]["joints"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.as_f64().is_some_and(f64::is_finite)),
        "{sim}"
    );
}

#[test]
fn a_runtime_without_a_robot_says_so_and_one_whose_robot_goes_away_flags_it() {
    let task = TaskId::VPush;
    let dir = temp_dir("norobot");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 6)).unwrap();
    // Nobody serves this service: the runtime waits --connect-timeout, then names it.
    let service = unique_service("nobody");
    let (ok, err) = finish(spawn_runtime(
        &blob,
        &service,
        &["--connect-timeout", "0.3", "--cycles", "10"],
    ));
    assert!(!ok, "a runtime without a robot succeeded");
    assert!(err.contains(&service), "{err}");
    // A robot that serves 300 cycles and ends its session: it says so, and the runtime (no
    // --cycles) ends on it.
    let service = unique_service("ends");
    let rs = dir.join("rt-ends.json");
    let sim = spawn_sim(task, &service, &["--cycles", "300"]);
    let rt = spawn_runtime(&blob, &service, &["--summary-json", rs.to_str().unwrap()]);
    let (ok, err) = finish(sim);
    assert!(ok, "{err}");
    let (ok, err) = finish(rt);
    assert!(ok, "{err}");
    let r = read_json(&rs);
    assert_eq!(r["end"], "robot-ended", "{r}");
    assert_eq!(r["robot_lost"], false, "{r}");
    assert_eq!(r["robot_cycles"], 300, "{r}");
    assert!(err.contains("the robot ended the session"), "{err}");
    // A robot that dies mid-run (SIGKILL: no word): the runtime gives up after 20 stale
    // cycles and says the robot was lost, in its summary and its last line.
    let service = unique_service("goes-away");
    let rs = dir.join("rt.json");
    let mut sim = spawn_sim(task, &service, &[]);
    let mut rt = spawn_runtime(
        &blob,
        &service,
        &[
            "--give-up-after",
            "20",
            "--state-timeout-ms",
            "10",
            "--summary-json",
            rs.to_str().unwrap(),
        ],
    );
    wait_past_cycle(&service, 100, &mut [&mut sim, &mut rt]);
    sim.kill().expect("SIGKILL the simulator");
    let _ = sim.wait();
    let (ok, err) = finish(rt);
    assert!(ok, "{err}");
    let r = read_json(&rs);
    assert_eq!(r["robot_lost"], true, "{r}");
    assert_eq!(r["end"], "robot-lost", "{r}");
    assert!(r["robot_cycles"].as_u64().unwrap() > 0, "{r}");
    assert!(err.contains("the robot stopped answering"), "{err}");
}

#[test]
fn dropped_states_cost_stale_cycles_and_missed_commands_but_no_stop() {
    let task = TaskId::PandaUPush;
    let dir = temp_dir("drop");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 7)).unwrap();
    // 5 % of the states never reach the runtime; the robot waits 30 ms for each command, the
    // runtime 10 ms for each state, so a drop costs the robot that cycle's command.
    let (sim, r) = hil_run_with(
        task,
        &blob,
        &dir,
        "drop",
        &[
            "--cycles",
            "600",
            "--drop",
            "0.05",
            "--fault-seed",
            "3",
            "--cycle-timeout-ms",
            "30",
        ],
        &["--cycles", "600", "--state-timeout-ms", "10"],
    );
    let dropped = sim["dropped"].as_u64().unwrap();
    // 600 draws at 5 %: 30 expected, [10, 55] holds with odds of better than 1e-4 either side.
    assert!((10..=55).contains(&dropped), "{sim}");
    // Each drop costs the robot a command and the runtime stale turns, never a stop.
    assert!(sim["missed"].as_u64().unwrap() >= dropped, "{sim}");
    assert!(r["stale_cycles"].as_u64().unwrap() >= dropped, "{r}");
    assert_eq!(sim["reflex_stops"], 0, "{sim}");
    assert_eq!(r["safe_stops"], 0, "{r}");
}

#[test]
fn a_free_run_reports_its_period_error_and_command_success_and_ends_gracefully() {
    // Both sides at 1 kHz of wall-clock time: the summary's timing figures come from measured
    // periods (no bound on them here: these VMs wake late), and the run still ends by the
    // graceful ramp, the simulator with it.
    let task = TaskId::PandaUPush;
    let dir = temp_dir("free");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 8)).unwrap();
    let cycles = 1000u64;
    let (sim, r) = hil_run_with(
        task,
        &blob,
        &dir,
        "free",
        &["--mode", "free"],
        &["--mode", "free", "--cycles", &cycles.to_string()],
    );
    assert_eq!(r["end"], "cycles", "{r}");
    assert_eq!(sim["end"], "episode-done", "{sim}");
    // Free-run counts loop turns: exactly the cycles asked, plus the ramp's.
    let ramp = r["ramp_cycles"].as_u64().unwrap();
    assert!(r["cycles"].as_u64().unwrap() >= cycles + ramp, "{r}");
    let e = &r["period_error_ns"];
    let (p50, p99, max) = (
        e["p50"].as_u64().unwrap(),
        e["p99"].as_u64().unwrap(),
        e["max"].as_u64().unwrap(),
    );
    // The periods were measured: a 1 ms sleep never lands on the nanosecond every time.
    assert!(max > 0, "no period error recorded: {r}");
    assert!(p50 <= p99 && p99 <= max, "{r}");
    let rate = r["command_success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate), "{r}");
    assert!(r["robot_cycles"].as_u64().unwrap() > 0, "{r}");
    assert_eq!(r["allocations_in_loop"], 0, "{r}");
}

#[test]
fn runtime_monitor_prints_the_telemetry_of_a_run() {
    let task = TaskId::Scoop;
    let dir = temp_dir("monitor");
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(task, 9)).unwrap();
    let service = unique_service("monitor");
    let sim = spawn_sim(task, &service, &[]);
    let monitor = std::process::Command::new(binary("runtime"))
        .args(["monitor", "--service", &service, "--count", "5", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn runtime monitor");
    // The monitor subscribes before the runtime publishes its first message.
    std::thread::sleep(std::time::Duration::from_millis(500));
    let summary = dir.join("summary.json");
    let mut rt = spawn_runtime(
        &blob,
        &service,
        &[
            "--cycles",
            "4000",
            "--summary-json",
            summary.to_str().unwrap(),
        ],
    );
    // A second monitor joins mid-run: iceoryx2 connects it on the telemetry thread, and the
    // loop still allocates nothing.
    wait_past_cycle(&service, 1000, &mut [&mut rt]);
    let late = std::process::Command::new(binary("runtime"))
        .args(["monitor", "--service", &service, "--count", "3", "--json"])
        .output()
        .expect("run a late runtime monitor");
    assert!(
        late.status.success(),
        "{}",
        String::from_utf8_lossy(&late.stderr)
    );
    let out = monitor.wait_with_output().expect("monitor output");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (ok, err) = finish(rt);
    assert!(ok, "runtime failed: {err}");
    let r = read_json(&summary);
    assert_eq!(r["allocations_in_loop"], 0, "{r}");
    let (ok, err) = finish(sim);
    assert!(ok, "firmware-sim failed: {err}");
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(lines.len(), 5, "{lines:?}");
    for pair in lines.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        assert!(b["seq"].as_u64() > a["seq"].as_u64(), "{a} then {b}");
        assert!(b["cycles"].as_u64() > a["cycles"].as_u64(), "{a} then {b}");
    }
    for t in &lines {
        // A message every 100 cycles, the policy running, no stop.
        assert_eq!(t["cycles"].as_u64().unwrap() % 100, 0, "{t}");
        assert_eq!(t["mode"], "running", "{t}");
        assert_eq!(t["safe_stops"], 0, "{t}");
        let c = &t["compute_ns"];
        let (p50, p99, max) = (
            c["p50"].as_u64().unwrap(),
            c["p99"].as_u64().unwrap(),
            c["max"].as_u64().unwrap(),
        );
        assert!(0 < p50 && p50 <= p99 && p99 <= max, "{t}");
    }
    // Nobody publishing: the monitor says so and fails.
    let silent = std::process::Command::new(binary("runtime"))
        .args([
            "monitor",
            "--service",
            &unique_service("silent"),
            "--timeout",
            "0.3",
        ])
        .output()
        .expect("run runtime monitor");
    assert!(!silent.status.success());
    assert!(
        String::from_utf8_lossy(&silent.stderr).contains("no telemetry"),
        "{}",
        String::from_utf8_lossy(&silent.stderr)
    );
}

#[test]
fn the_cage_monitor_flags_an_object_knocked_out_of_the_cage_and_never_one_kept_in_it() {
    use firmware_sim::SceneConfig;
    use shared::task::{Morphology, ShapeId};
    use shared::wire::{pose, telemetry_events::OBJECT_LOST};
    let task = TaskId::PandaUPush;
    // Seed 2: the object starts in front of the mouth; at sigma 10 it is caged for most of the
    // first second, then knocked out for good (found by scanning seeds 1-15 at sigma 0-12 on this
    // control path).
    let seed = 2;
    let scene = SceneConfig::new(Morphology::midpoint(task), ShapeId(0), seed);
    // A scripted push: full speed in -y (where the U's mouth faces at the start), aimed at the
    // object from the tool's starting point.
    let start = firmware_sim::serve::Robot::new(scene.clone())
        .expect("scene")
        .state();
    let (dx, dy) = (
        start.object_pose[pose::X] - start.tool_pose[pose::X],
        start.object_pose[pose::Y] - start.tool_pose[pose::Y],
    );
    assert!(dy < 0.0 && dx.abs() < dy.abs(), "seed {seed}: {start:?}");
    let blob_bytes = constant_blob(task, &[dx / dy.abs(), -1.0, 0.0]);
    let dir = temp_dir("cage");
    let blob = dir.join("push.blob");
    std::fs::write(&blob, &blob_bytes).unwrap();
    // 3 s: the push stays inside the workspace; a loss needs 1 s out of the cage.
    let cycles = 3000;
    // The monitor's rule in cycles of 1 ms (in_process_with runs the default ControllerConfig).
    let lost_after = shared::control::ControllerConfig::new(ShapeId(0)).lost_after_ns / 1_000_000;
    // No disturbance: the object is pushed inside the U to the end. A large one (10 N, the
    // training value is 1.8): it is caged, knocked out, and stays out.
    for (sigma, knocked_out) in [(0.0, false), (10.0, true)] {
        let mut caged = Vec::new();
        let mut lost = Vec::new();
        in_process_with(
            scene.clone().sigma(sigma),
            &blob_bytes,
            cycles,
            |k, _, c| {
                if c.min_escape_energy() > 0.0 {
                    caged.push(k);
                }
                if c.take_events() & OBJECT_LOST != 0 {
                    lost.push(k);
                }
            },
        );
        // The cage was real: caged for at least half a second.
        assert!(
            caged.len() >= 500,
            "sigma {sigma}: caged {} cycles",
            caged.len()
        );
        let last_caged = *caged.last().unwrap();
        if knocked_out {
            // Out for good before the end, and flagged once, 1 s of robot time after the
            // first cycle out.
            assert!(
                last_caged + lost_after < cycles,
                "sigma {sigma}: {last_caged}"
            );
            assert_eq!(lost, [last_caged + 1 + lost_after], "sigma {sigma}");
        } else {
            assert_eq!(last_caged, cycles - 1, "sigma {sigma}");
            assert!(lost.is_empty(), "sigma {sigma}: {lost:?}");
        }
        // The runtime against the simulator says the same (lock-step is the in-process path,
        // bit for bit; the ramp to rest after --cycles is shorter than a loss).
        let (sim, r) = hil_run_with(
            task,
            &blob,
            &dir,
            &format!("cage-{sigma}"),
            &[
                "--cycles",
                "10000",
                "--seed",
                &seed.to_string(),
                "--sigma",
                &sigma.to_string(),
            ],
            &["--cycles", &cycles.to_string()],
        );
        assert_eq!(r["objects_lost"], lost.len(), "sigma {sigma}: {r}");
        assert_eq!(sim["end"], "episode-done", "sigma {sigma}: {sim}");
    }
}
