//! Hardware-in-the-loop tests: `runtime run` against `firmware-sim serve` as separate processes
//! over iceoryx2, in lock-step, with unique service names. This library holds what the tests
//! share: finding the two binaries, making blobs, watching the robot's states, running the same
//! control path in-process.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, Ordering};

use codesign::export::quantise;
use codesign::ppo::agent::Agent;
use codesign::ppo::normalize::RunningStats;
use firmware_sim::serve::Robot;
use firmware_sim::{Fidelity, SceneConfig};
use shared::blob::{Provenance, decode};
use shared::control::{Controller, ControllerConfig};
pub use shared::ports::StateWatch;
use shared::rng::Rng;
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

/// The workspace's binary `name`, built (or brought up to date) by `cargo build` once per test
/// process: a binary left from an older build would test old code.
pub fn binary(name: &str) -> PathBuf {
    static BUILT: Mutex<bool> = Mutex::new(false);
    // The test executable is target/<profile>/deps/<test>: the binaries are in target/<profile>.
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    let path = dir.join(name);
    // Every workspace binary with the features `cargo test --workspace` unifies (its tests'
    // dev-dependencies included): after that command has compiled the suite this is a check,
    // where `cargo build -p NAME` would compile the dependencies again with a feature set of
    // their own (about ten minutes on a 2-core CI machine).
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !*built {
        let release = dir.file_name().is_some_and(|d| d == "release");
        let mut cmd = Command::new(env!("CARGO"));
        cmd.args(["build", "--workspace", "--bins", "--tests"]);
        if release {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(
            status.success(),
            "cargo build --workspace --bins --tests failed"
        );
        *built = true;
    }
    path
}

static NEXT: AtomicU32 = AtomicU32::new(0);

/// A service prefix no other test uses.
pub fn unique_service(tag: &str) -> String {
    format!(
        "cagecoopt-hil/{tag}-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

/// A temporary folder for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "cagecoopt-hil-{tag}-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A blob of an untrained (random, trained-size) policy for `task` at its midpoint design: the
/// control path is the same whatever the weights.
pub fn blob_bytes(task: TaskId, seed: u64) -> Vec<u8> {
    let spec = task.spec();
    let (obs, act) = (spec.observation.len(), spec.actions.len());
    let mut rng = Rng::new(seed);
    let mut agent = Agent::new(obs, act, &[64, 64], &mut rng);
    // Output weights of a trained size (the 0.01 initial gain barely moves the tool).
    for w in &mut agent.actor.layers[2].w {
        *w *= 60.0;
    }
    encode_blob(task, &agent, &mut rng, seed)
}

/// A blob whose policy commands `action` (in [-1, 1] per component) whatever it observes, for
/// `task` at its midpoint design: a scripted motion through the real control path.
pub fn constant_blob(task: TaskId, action: &[f64]) -> Vec<u8> {
    let spec = task.spec();
    let (obs, act) = (spec.observation.len(), spec.actions.len());
    assert_eq!(action.len(), act, "one value per action");
    let mut rng = Rng::new(1);
    let mut agent = Agent::new(obs, act, &[64, 64], &mut rng);
    let out = &mut agent.actor.layers[2];
    out.w.iter_mut().for_each(|w| *w = 0.0);
    out.b.copy_from_slice(action);
    encode_blob(task, &agent, &mut rng, 0)
}

/// `agent` as a blob for `task` at its midpoint design, quantised over 2,000 standard normal
/// observations drawn from `rng`, without observation normalisation.
fn encode_blob(task: TaskId, agent: &Agent, rng: &mut Rng, seed: u64) -> Vec<u8> {
    let obs = task.spec().observation.len();
    let stats = RunningStats::new(obs);
    let states: Vec<Vec<f64>> = (0..2000)
        .map(|_| (0..obs).map(|_| rng.normal(0.0, 1.0)).collect())
        .collect();
    let q = quantise(agent, &stats, &states).expect("quantise");
    q.encode(
        &Morphology::midpoint(task),
        Provenance {
            seed,
            training_steps: 0,
            success_rate: 0.0,
        },
    )
    .expect("encode")
}

/// `firmware-sim serve` for `task` at the arm fidelity, lock-step, with extra arguments (seed 5
/// unless they give one).
pub fn spawn_sim(task: TaskId, service: &str, extra: &[&str]) -> Child {
    Command::new(binary("firmware-sim"))
        .args([
            "serve",
            "--task",
            task.name(),
            "--service",
            service,
            "--fidelity",
            "arm",
        ])
        .args(if extra.contains(&"--seed") {
            &[][..]
        } else {
            &["--seed", "5"][..]
        })
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn firmware-sim")
}

/// Watches the robot's states until one satisfies `done` (at most 30 s: these VMs wake threads
/// tens of milliseconds late, never seconds). On a timeout, kills `children` and panics with
/// `what`.
pub fn watch_until(
    watch: &StateWatch,
    children: &mut [&mut Child],
    what: &str,
    done: impl Fn(&RobotState) -> bool,
) -> RobotState {
    let start = std::time::Instant::now();
    let mut last = None;
    while start.elapsed() < std::time::Duration::from_secs(30) {
        if let Some(s) = watch.newest_state().expect("read robot states") {
            if done(&s) {
                return s;
            }
            last = Some(s);
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    for c in children.iter_mut() {
        let _ = c.kill();
        let _ = c.wait();
    }
    panic!("no robot state {what} within 30 s; the last one: {last:?}");
}

/// Waits until the robot on `service` is past `cycle` (a runtime is driving it), as
/// [`watch_until`] does.
pub fn wait_past_cycle(service: &str, cycle: u64, children: &mut [&mut Child]) {
    let watch = StateWatch::open(service).expect("watch the robot's states");
    watch_until(&watch, children, &format!("past cycle {cycle}"), |s| {
        s.seq >= cycle
    });
}

/// `runtime run` of `blob` on `service`, with extra arguments.
pub fn spawn_runtime(blob: &Path, service: &str, extra: &[&str]) -> Child {
    Command::new(binary("runtime"))
        .args([
            "run",
            "--blob",
            blob.to_str().expect("utf-8 path"),
            "--service",
            service,
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn runtime")
}

/// How long [`finish`] waits for a child: far beyond any HIL test's run (the longest take a few
/// seconds), so that only a hang reaches it.
pub const FINISH_WITHIN: std::time::Duration = std::time::Duration::from_secs(120);

/// Waits for a child and returns (success, stderr). A child still running after
/// [`FINISH_WITHIN`] is killed and counts as failed, its stderr saying so: a hung peer fails
/// the test instead of stalling the suite. The stderr pipe is read while the child runs, so a
/// child that writes more than a pipe holds never blocks on it.
pub fn finish(mut child: Child) -> (bool, String) {
    use std::io::Read;
    let reader = child.stderr.take().map(|mut e| {
        std::thread::spawn(move || {
            let mut err = String::new();
            let _ = e.read_to_string(&mut err);
            err
        })
    });
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if start.elapsed() >= FINISH_WITHIN {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let err = reader.and_then(|r| r.join().ok()).unwrap_or_default();
    match status {
        Some(status) => (status.success(), err),
        None => (
            false,
            format!("still running after {FINISH_WITHIN:?}, killed; its stderr:\n{err}"),
        ),
    }
}

/// The HIL control path in one process: the robot of `firmware-sim serve` and the runtime's
/// controller, cycle by cycle, exactly as lock-step serves them. Returns the last state.
pub fn in_process(task: TaskId, blob: &[u8], seed: u64, cycles: u64) -> RobotState {
    let mut config = SceneConfig::new(Morphology::midpoint(task), ShapeId(0), seed);
    config.fidelity = Fidelity::Arm;
    in_process_with(config, blob, cycles, |_, _, _| {})
}

/// [`in_process`] on any scene (at arm fidelity), calling `each` with the cycle, the state and
/// the controller after every step. Returns the last state.
pub fn in_process_with(
    mut config: SceneConfig,
    blob: &[u8],
    cycles: u64,
    mut each: impl FnMut(u64, &RobotState, &mut Controller),
) -> RobotState {
    let blob = decode(blob).expect("blob");
    config.fidelity = Fidelity::Arm;
    let shape = config.shape;
    let mut robot = Robot::new(config).expect("scene");
    let mut controller = Controller::new(&blob, ControllerConfig::new(shape)).expect("controller");
    let mut last = RobotState::ZERO;
    for cycle in 0..cycles {
        let s = robot.state();
        let cmd = controller.step(Some(&s), s.stamp_ns);
        robot.finish_cycle(Some(&cmd));
        each(cycle, &s, &mut controller);
        last = s;
    }
    last
}

/// Reads a JSON file written by `--final-state` or `--summary-json`.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}
