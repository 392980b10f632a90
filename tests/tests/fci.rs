//! The runtime on a Franka's own interface (FCI), against franka-sim: an independent FCI
//! simulator from PyPI (MuJoCo behind the libfranka network protocol, version 10, with the real
//! robot's motion-limit and communication checks), started on the loopback address with the
//! project's FR3 model (`firmware-sim fr3-model`) and perception from `firmware-sim perceive`.
//!
//! Ignored by default: they need franka-sim, which `.ci/run` installs into a virtual environment
//! and names in `CCO_FRANKA_SIM_PYTHON` (that environment's `python`). Run them with
//! `CCO_FRANKA_SIM_PYTHON=/path/to/venv/bin/python cargo test --workspace --test fci -- --ignored`.
//! One at a time (a lock): each is a 1 kHz simulator and a 1 kHz runtime on two cores.

use std::io::Read;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use hil_tests::*;
use shared::task::TaskId;
use shared::task::geometry::U_TIP_HEIGHT;
use shared::task::upush::START_RANGE;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// franka-sim on a free loopback port, with the project's FR3 model; killed on drop.
struct FrankaSim {
    child: Child,
    port: u16,
    log: PathBuf,
}

impl Drop for FrankaSim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl FrankaSim {
    fn start(dir: &Path, enforce_comm_constraints: bool) -> FrankaSim {
        let python = std::env::var("CCO_FRANKA_SIM_PYTHON").expect(
            "CCO_FRANKA_SIM_PYTHON must name the python of a virtual environment with franka-sim \
             installed (`.ci/run` makes one: target/fci-venv)",
        );
        let model = dir.join("fr3.xml");
        let status = Command::new(binary("firmware-sim"))
            .args(["fr3-model", "--out", model.to_str().expect("utf-8")])
            .status()
            .expect("run firmware-sim fr3-model");
        assert!(status.success(), "firmware-sim fr3-model failed");
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let log = dir.join("franka-sim.log");
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("fci/franka_sim_server.py");
        let mut cmd = Command::new(python);
        cmd.arg(script)
            .arg(port.to_string())
            .env("FR3_MJCF", &model)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).expect("log file"));
        if enforce_comm_constraints {
            cmd.arg("--enforce-comm-constraints");
        }
        let child = cmd.spawn().expect("spawn franka-sim");
        let sim = FrankaSim { child, port, log };
        let start = Instant::now();
        while !sim
            .log_text()
            .contains("Server ready for new client connection")
        {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "franka-sim did not come up within 60 s:\n{}",
                sim.log_text()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        sim
    }

    fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn robot(&self) -> String {
        format!("fci:127.0.0.1:{}", self.port)
    }
}

/// One test's set-up: the lock (one test at a time), a folder, franka-sim, a service prefix of
/// its own and, when `perceiving`, `firmware-sim perceive` of a Panda-UPush scene on it. The
/// perception process is killed on drop, a failing test's too.
struct Bench {
    dir: PathBuf,
    sim: FrankaSim,
    service: String,
    eyes: Option<Child>,
    _one: std::sync::MutexGuard<'static, ()>,
}

impl Bench {
    fn new(tag: &str, enforce_comm_constraints: bool, perceiving: bool) -> Bench {
        let one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let dir = temp_dir(tag);
        let sim = FrankaSim::start(&dir, enforce_comm_constraints);
        let service = unique_service(tag);
        let eyes = perceiving.then(|| {
            Command::new(binary("firmware-sim"))
                .args(["perceive", "--task", "panda-upush", "--seed", "3"])
                .args(["--service", &service])
                .stdout(Stdio::null())
                .stderr(std::fs::File::create(dir.join("perceive.log")).expect("log file"))
                .spawn()
                .expect("spawn firmware-sim perceive")
        });
        Bench {
            dir,
            sim,
            service,
            eyes,
            _one: one,
        }
    }

    /// What `firmware-sim perceive` has said on stderr.
    fn perceive_log(&self) -> String {
        std::fs::read_to_string(self.dir.join("perceive.log")).unwrap_or_default()
    }
}

impl Drop for Bench {
    fn drop(&mut self) {
        if let Some(eyes) = &mut self.eyes {
            let _ = eyes.kill();
            let _ = eyes.wait();
        }
    }
}

/// `runtime run --robot <sim>` of a trained-size Panda-UPush blob with `extra` arguments; returns
/// (success, stderr, the summary JSON if written).
fn runtime(
    sim: &FrankaSim,
    dir: &Path,
    service: &str,
    extra: &[&str],
) -> (bool, String, Option<serde_json::Value>) {
    finish_runtime(spawn_fci_runtime(sim, dir, service, extra), dir)
}

/// The runtime of [`runtime`], started.
fn spawn_fci_runtime(sim: &FrankaSim, dir: &Path, service: &str, extra: &[&str]) -> Child {
    let blob = dir.join("policy.blob");
    std::fs::write(&blob, blob_bytes(TaskId::PandaUPush, 3)).expect("write blob");
    let summary = dir.join("summary.json");
    let _ = std::fs::remove_file(&summary);
    Command::new(binary("runtime"))
        .args(["run", "--blob", blob.to_str().expect("utf-8")])
        .args(["--robot", &sim.robot(), "--realtime", "ignore"])
        .args(["--perception", service, "--service", service])
        .args(if extra.contains(&"--connect-timeout") {
            &[][..]
        } else {
            &["--connect-timeout", "10"][..]
        })
        .args(["--summary-json", summary.to_str().expect("utf-8")])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn runtime")
}

/// Waits for a runtime of [`spawn_fci_runtime`]: (success, stderr, the summary JSON if written).
fn finish_runtime(mut child: Child, dir: &Path) -> (bool, String, Option<serde_json::Value>) {
    let summary = dir.join("summary.json");
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    let ok = child.wait().expect("wait runtime").success();
    let json = summary.exists().then(|| read_json(&summary));
    (ok, err, json)
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
#[ignore = "needs franka-sim (CCO_FRANKA_SIM_PYTHON); .ci/run runs it"]
fn a_policy_drives_the_fr3_for_10_s_with_motion_limits_enforced_and_finishes_at_rest() {
    let bench = Bench::new("fci-drive", false, true);
    let (sim, dir, service) = (&bench.sim, &bench.dir, &bench.service);
    // Telemetry: `runtime monitor` watches the FCI run as it watches an iceoryx2 one.
    let monitor = Command::new(binary("runtime"))
        .args(["monitor", "--service", service, "--count", "5", "--json"])
        .args(["--timeout", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn runtime monitor");
    let child = spawn_fci_runtime(sim, dir, service, &["--cycles", "10000"]);
    let out = monitor.wait_with_output().expect("monitor output");
    // A second monitor joins once the first has read its five messages (500 cycles into the
    // episode): it is connected off the callback's thread, which still allocates nothing.
    let late = Command::new(binary("runtime"))
        .args(["monitor", "--service", service, "--count", "3", "--json"])
        .args(["--timeout", "20"])
        .output()
        .expect("run a late runtime monitor");
    let (ok, err, json) = finish_runtime(child, dir);
    assert!(
        late.status.success(),
        "late monitor: {}\nruntime (ok {ok}):\n{err}",
        String::from_utf8_lossy(&late.stderr)
    );
    // A monitor that heard nothing: the runtime's, perception's and franka-sim's words say why.
    assert!(
        out.status.success(),
        "monitor: {}\nruntime (ok {ok}):\n{err}\nperception:\n{}\nfranka-sim:\n{}",
        String::from_utf8_lossy(&out.stderr),
        bench.perceive_log(),
        sim.log_text()
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(lines.len(), 5, "{lines:?}");
    for (i, t) in lines.iter().enumerate() {
        // The first five messages: every 100 cycles of the episode, the policy running.
        assert_eq!(t["cycles"], 100 * (i as u64 + 1), "{t}");
        assert_eq!(t["mode"], "running", "{t}");
    }
    let s = json.unwrap_or_else(|| panic!("no summary; runtime said:\n{err}"));
    eprintln!("{err}");
    assert!(
        ok,
        "runtime failed:\n{err}\nfranka-sim:\n{}",
        sim.log_text()
    );
    assert_eq!(s["arm"], "fr3", "{s}");
    assert_eq!(s["end"], "cycles", "{s}");
    assert_eq!(s["reflex"], serde_json::Value::Null, "{s}");
    // 10 s of robot time driven by the policy, then the ramp to rest.
    assert!(f(&s["robot_ms"]) >= 10_000.0, "{s}");
    assert!(f(&s["ramp_cycles"]) >= 1.0, "{s}");
    assert_eq!(s["allocations_in_callback"], 0, "{s}");
    assert_eq!(s["safe_stops"], 0, "{s}");
    // The robot measured every command in time once its window was full (no packet loss on
    // loopback is expected; the figure is reported either way).
    let rate = f(&s["command_success_rate"]["min"]);
    eprintln!("fci drive: command success rate min {rate}");
    assert!(rate > 0.0 && rate <= 1.0, "{s}");
    // The tool moved in the plane from the start and stayed at the working height.
    let pose = &s["last_state"]["tool_pose"];
    let [(x0, x1), (y0, y1)] = START_RANGE;
    let moved = (f(&pose[0]) - (x0 + x1) / 2.0).hypot(f(&pose[1]) - (y0 + y1) / 2.0);
    assert!(moved > 0.02, "the tool moved {moved} m: {s}");
    assert!(
        (f(&pose[2]) - U_TIP_HEIGHT).abs() < 0.005,
        "height {}",
        pose[2]
    );
    let log = sim.log_text();
    assert!(!log.contains("motion limit violated"), "franka-sim:\n{log}");
}

#[test]
#[ignore = "needs franka-sim (CCO_FRANKA_SIM_PYTHON); .ci/run runs it"]
fn with_communication_constraints_enforced_a_run_ends_at_rest_or_on_the_named_reflex() {
    // These VMs wake threads tens of milliseconds late, so 20 lost cycles in a row can happen
    // here that a real-time lab PC would not lose: the run's figures are reported, and all it
    // may end on besides a clean finish is the robot's communication reflex, by name.
    let bench = Bench::new("fci-comm", true, true);
    let (sim, dir, service) = (&bench.sim, &bench.dir, &bench.service);
    let (ok, err, json) = runtime(sim, dir, service, &["--cycles", "10000"]);
    eprintln!("fci with communication constraints: {err}");
    let s = json.unwrap_or_else(|| panic!("no summary; runtime said:\n{err}"));
    match s["end"].as_str() {
        Some("cycles") => assert!(ok && f(&s["robot_ms"]) >= 10_000.0, "{s}"),
        Some("reflex: communication_constraints_violation") => assert!(!ok, "{s}"),
        other => panic!("ended on {other:?}: {s}\n{err}"),
    }
}

#[test]
#[ignore = "needs franka-sim (CCO_FRANKA_SIM_PYTHON); .ci/run runs it"]
fn a_velocity_jump_is_refused_by_the_robot_with_its_reflex_and_the_runtime_names_it() {
    let bench = Bench::new("fci-jump", false, true);
    let (sim, dir, service) = (&bench.sim, &bench.dir, &bench.service);
    // 0.5 rad/s added to joint 4 within one cycle: 500 rad/s^2 against the FR3's 10.
    let (ok, err, json) = runtime(
        sim,
        dir,
        service,
        &["--cycles", "10000", "--fault-velocity-step", "2000:4:0.5"],
    );
    let s = json.unwrap_or_else(|| panic!("no summary; runtime said:\n{err}"));
    assert!(!ok, "the runtime must fail on a reflex: {s}");
    let reflex = "joint_motion_generator_acceleration_discontinuity";
    assert_eq!(s["reflex"], reflex, "{s}");
    assert!(err.contains(&format!("reflex: {reflex}")), "{err}");
    // It stopped at the jump, not before and not after.
    assert!((f(&s["cycles"]) - 2000.0).abs() <= 1.0, "{s}");
    let log = sim.log_text();
    assert!(
        log.contains(&format!("{reflex}: dq_c joint 4")),
        "franka-sim:\n{log}"
    );
}

#[test]
#[ignore = "needs franka-sim (CCO_FRANKA_SIM_PYTHON); .ci/run runs it"]
fn a_dry_run_reads_the_arm_and_moves_nothing_and_a_wrong_arm_or_no_perception_is_refused() {
    let bench = Bench::new("fci-dry", false, false);
    let (sim, dir, service) = (&bench.sim, &bench.dir, &bench.service);
    let (ok, err, json) = runtime(sim, dir, service, &["--dry-run"]);
    assert!(ok, "{err}");
    assert!(err.contains("dry run: nothing moved"), "{err}");
    let first = json.expect("summary")["connected_q"].clone();
    // franka-sim's initial pose, held.
    let home = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785];
    for (i, h) in home.iter().enumerate() {
        assert!((f(&first[i]) - h).abs() < 1e-3, "joint {i}: {first}");
    }
    let (ok, err, json) = runtime(sim, dir, service, &["--dry-run", "--arm", "fr3"]);
    assert!(ok, "{err}");
    let second = json.expect("summary")["connected_q"].clone();
    for i in 0..7 {
        assert!(
            (f(&second[i]) - f(&first[i])).abs() < 1e-6,
            "a dry run moved joint {i}"
        );
    }

    let (ok, err, _) = runtime(sim, dir, service, &["--arm", "panda"]);
    assert!(!ok);
    assert!(
        err.contains("reports FCI v10 (fr3), but --arm panda was given"),
        "{err}"
    );
    // Nobody publishes perception on this service.
    let (ok, err, _) = runtime(sim, dir, service, &["--connect-timeout", "1"]);
    assert!(!ok);
    assert!(err.contains("no perception sample on"), "{err}");
}

#[test]
#[ignore = "needs franka-sim (CCO_FRANKA_SIM_PYTHON); .ci/run runs it"]
fn a_signal_during_the_move_to_the_start_pose_brings_it_to_rest_and_ends_the_run() {
    let bench = Bench::new("fci-signal", false, true);
    let (sim, dir, service) = (&bench.sim, &bench.dir, &bench.service);
    let child = spawn_fci_runtime(sim, dir, service, &["--cycles", "10000"]);
    // The start motion takes about 11 s; interrupt it once the robot reports it under way.
    let start = Instant::now();
    while !sim
        .log_text()
        .contains("Switching control mode to: velocity")
    {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no motion started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_secs(1));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let (ok, err, json) = finish_runtime(child, dir);
    let s = json.unwrap_or_else(|| panic!("no summary; runtime said:\n{err}"));
    assert!(ok, "{err}");
    assert_eq!(s["end"], "signal-before-episode", "{s}");
    assert_eq!(s["reflex"], serde_json::Value::Null, "{s}");
    // Interrupted part-way: the approach did not run to its end.
    assert!(f(&s["start_cycles"]) < 9000.0, "{s}");
    let log = sim.log_text();
    assert!(!log.contains("motion limit violated"), "franka-sim:\n{log}");
}
