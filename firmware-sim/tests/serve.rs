//! `firmware-sim serve` against a small test client over iceoryx2: lock-step round trips, the
//! reflex after 20 missing commands, determinism, and a restart after a crash.

use std::process::{Child, Command as Process, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shared::task::TaskId;
use shared::wire::{Command, RobotState, service, state_flags};

static NEXT: AtomicU32 = AtomicU32::new(0);

fn unique_service() -> String {
    format!(
        "cagecoopt-test/serve-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

fn spawn(service: &str, extra: &[&str]) -> Child {
    Process::new(env!("CARGO_BIN_EXE_firmware-sim"))
        .args([
            "serve",
            "--task",
            "vpush",
            "--service",
            service,
            "--seed",
            "3",
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn firmware-sim")
}

struct Client {
    _node: Node<ipc::Service>,
    states: iceoryx2::port::subscriber::Subscriber<ipc::Service, RobotState, ()>,
    commands: iceoryx2::port::publisher::Publisher<ipc::Service, Command, ()>,
}

impl Client {
    fn new(name: &str) -> Client {
        set_log_level_from_env_or(LogLevel::Error);
        let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
        let svc = |suffix: &str| ServiceName::new(&format!("{name}/{suffix}")).unwrap();
        let states = node
            .service_builder(&svc(service::STATE_SUFFIX))
            .publish_subscribe::<RobotState>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .unwrap()
            .subscriber_builder()
            .create()
            .unwrap();
        let commands = node
            .service_builder(&svc(service::COMMAND_SUFFIX))
            .publish_subscribe::<Command>()
            .history_size(service::HISTORY)
            .subscriber_max_buffer_size(service::SUBSCRIBER_BUFFER)
            .open_or_create()
            .unwrap()
            .publisher_builder()
            .create()
            .unwrap();
        Client {
            _node: node,
            states,
            commands,
        }
    }

    /// The next state newer than `after`, waiting up to 20 s.
    fn next_state(&self, after: u64) -> RobotState {
        let start = Instant::now();
        loop {
            while let Some(s) = self.states.receive().unwrap() {
                if s.seq > after {
                    return *s;
                }
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "no state after seq {after}"
            );
            std::thread::sleep(Duration::from_micros(50));
        }
    }

    fn answer(&self, state: &RobotState, velocity: [f64; 4]) {
        let c = Command {
            seq: state.seq,
            task: TaskId::VPush as u16,
            velocity,
            ..Command::ZERO
        };
        self.commands.send_copy(c).unwrap();
    }
}

fn finish(mut child: Child) -> String {
    let status = child.wait().unwrap();
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "firmware-sim failed: {status}\n{err}");
    err
}

/// Runs `cycles` lock-step cycles answering each state with a fixed velocity pattern; returns
/// every state seen.
fn lockstep_run(cycles: u64, path: &std::path::Path) -> Vec<RobotState> {
    let name = unique_service();
    let client = Client::new(&name);
    let p = path.to_str().unwrap();
    let child = spawn(
        &name,
        &["--cycles", &cycles.to_string(), "--final-state", p],
    );
    let mut seen = Vec::new();
    let mut last = 0;
    for k in 0..cycles {
        let s = client.next_state(last);
        last = s.seq;
        let v = 0.3 * ((k as f64) * 0.01).sin();
        client.answer(&s, [v, 0.2, 0.1, 0.0]);
        seen.push(s);
    }
    finish(child);
    seen
}

#[test]
fn lockstep_round_trips_every_cycle_in_order_and_repeats_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("fsim-serve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (a, b) = (dir.join("a.json"), dir.join("b.json"));
    let states = lockstep_run(300, &a);
    for (k, s) in states.iter().enumerate() {
        assert_eq!(s.seq, k as u64 + 1, "lock-step skipped or repeated a state");
        assert_eq!(s.stamp_ns, k as u64 * 1_000_000);
        assert_eq!(s.task, TaskId::VPush as u16);
    }
    // The commanded velocity reached the tool (VPush at the arm fidelity rate-limits it).
    assert!(states.last().unwrap().tool_twist[1] > 0.15);
    lockstep_run(300, &b);
    let (ja, jb) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
    );
    assert_eq!(
        ja, jb,
        "two lock-step runs of the same scene and commands differ"
    );
    let v: serde_json::Value = serde_json::from_str(&ja).unwrap();
    assert_eq!(v["commands"], 300);
    assert_eq!(v["missed"], 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn twenty_missing_commands_trigger_the_reflex_and_commands_clear_it() {
    let name = unique_service();
    let client = Client::new(&name);
    let child = spawn(&name, &["--cycles", "120", "--cycle-timeout-ms", "3"]);
    let mut last = 0;
    let mut reflex_at = None;
    for _ in 0..120 {
        let s = client.next_state(last);
        last = s.seq;
        let silent = (40..70).contains(&s.seq);
        if s.flags & state_flags::REFLEX_STOP != 0 && reflex_at.is_none() {
            reflex_at = Some(s.seq);
            // The robot stopped: no tool motion once the reflex is up.
            assert!(
                s.tool_twist[0].abs() < 1e-6 && s.tool_twist[1].abs() < 1e-6,
                "{:?}",
                s.tool_twist
            );
        }
        if s.seq >= 75 {
            assert_eq!(
                s.flags & state_flags::REFLEX_STOP,
                0,
                "reflex not cleared at {}",
                s.seq
            );
        }
        if !silent {
            client.answer(&s, [0.5, 0.5, 0.0, 0.0]);
        }
    }
    // States 40 to 59 went unanswered: 20 misses in a row, so the next state reports the reflex.
    assert_eq!(reflex_at, Some(60));
    let err = finish(child);
    assert!(err.contains("1 reflex stops"), "{err}");
}

#[test]
fn a_crashed_server_can_be_replaced_without_manual_cleanup() {
    let name = unique_service();
    {
        let client = Client::new(&name);
        let mut child = spawn(&name, &["--abort-at", "5"]);
        let mut last = 0;
        for _ in 0..5 {
            let s = client.next_state(last);
            last = s.seq;
            client.answer(&s, [0.0; 4]);
        }
        let status = child.wait().unwrap();
        assert!(!status.success(), "the abort fault did not abort");
    }
    // A new server on the same name starts, serves and exits cleanly.
    let client = Client::new(&name);
    let child = spawn(&name, &["--cycles", "10"]);
    let mut last = 0;
    for _ in 0..10 {
        let s = client.next_state(last);
        last = s.seq;
        client.answer(&s, [0.0; 4]);
    }
    finish(child);
}

#[test]
fn bad_arguments_are_refused_with_a_message() {
    for (args, needle) in [
        (
            &["--task", "vpush", "--shape", "hexagon"][..],
            "--shape 'hexagon'",
        ),
        (&["--task", "vpush", "--morphology", "9"][..], "theta"),
        (&["--task", "vpush", "--drop", "1.5"][..], "--drop"),
        (&["--task", "catch", "--sigma", "-1"][..], "--sigma"),
    ] {
        let out = Process::new(env!("CARGO_BIN_EXE_firmware-sim"))
            .arg("serve")
            .args(args)
            .args(["--service", &unique_service(), "--cycles", "1"])
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
