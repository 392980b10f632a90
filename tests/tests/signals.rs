//! Both binaries end on SIGINT and SIGTERM, with their summary printed, in every mode and state:
//! waiting for their first peer, mid-run (the runtime then brings the motion to rest and ends
//! the episode, and the simulator ends with it, without a reflex), and after the peer died. (Before the ports latched
//! the signal, `firmware-sim serve --mode lockstep` lost a Ctrl-C that came while it waited for
//! its first command and ran on: iceoryx2 reports a signal to one `Node::wait` only.)
//!
//! The bound is generous (these VMs wake threads tens of milliseconds late); what it tells
//! apart is ending from never ending. `docs/realtime.md` has the figures.

use std::process::{Child, Command};
use std::time::{Duration, Instant};

use hil_tests::*;
use shared::task::TaskId;

/// How long a binary may take to end after a signal here.
const BOUND: Duration = Duration::from_secs(5);

fn signal(child: &Child, sig: &str) {
    let status = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(status.success(), "kill -{sig} failed");
}

/// Sends `sig` to `child` and waits for it to end: its exit success and stderr.
fn end_with(child: Child, sig: &str, what: &str) -> (bool, String) {
    signal(&child, sig);
    ends_by_itself(child, &format!("{what}, after SIG{sig},"))
}

/// Waits, at most [`BOUND`], for `child` to end: its exit success and stderr.
fn ends_by_itself(mut child: Child, what: &str) -> (bool, String) {
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > BOUND {
            let _ = child.kill();
            panic!("{what} still running {BOUND:?} later");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    finish(child)
}

#[test]
fn the_simulator_ends_on_either_signal_while_waiting_for_its_first_peer() {
    for mode in ["lockstep", "free"] {
        for sig in ["INT", "TERM"] {
            let service = unique_service(&format!("sig-sim-{mode}-{sig}"));
            let sim = spawn_sim(TaskId::VPush, &service, &["--mode", mode]);
            std::thread::sleep(Duration::from_millis(500));
            let (ok, err) = end_with(sim, sig, &format!("firmware-sim --mode {mode}"));
            assert!(ok, "{mode} SIG{sig}: {err}");
            assert!(
                err.contains("firmware-sim:"),
                "{mode} SIG{sig}: no summary: {err}"
            );
        }
    }
}

#[test]
fn the_runtime_ends_on_either_signal_while_waiting_for_its_robot() {
    let dir = temp_dir("sig-rt");
    let blob = dir.join("p.blob");
    std::fs::write(&blob, blob_bytes(TaskId::VPush, 3)).unwrap();
    for sig in ["INT", "TERM"] {
        let service = unique_service(&format!("sig-rt-{sig}"));
        let rt = spawn_runtime(&blob, &service, &["--connect-timeout", "60"]);
        std::thread::sleep(Duration::from_millis(500));
        let (ok, err) = end_with(rt, sig, "runtime");
        assert!(ok, "SIG{sig}: {err}");
    }
}

#[test]
fn a_signal_mid_run_ends_the_episode_gracefully_and_the_simulator_with_it() {
    let dir = temp_dir("sig-mid");
    let blob = dir.join("p.blob");
    std::fs::write(&blob, blob_bytes(TaskId::PandaUPush, 3)).unwrap();
    for sig in ["INT", "TERM"] {
        let service = unique_service(&format!("sig-mid-{sig}"));
        let mut sim = spawn_sim(TaskId::PandaUPush, &service, &["--mode", "lockstep"]);
        let mut rt = spawn_runtime(&blob, &service, &["--mode", "lockstep"]);
        wait_past_cycle(&service, 100, &mut [&mut sim, &mut rt]);
        let (ok, err) = end_with(rt, sig, "runtime mid-run");
        assert!(ok, "runtime SIG{sig}: {err}");
        assert!(
            err.contains("runtime:") && err.contains("ended on a signal: motion brought to rest"),
            "runtime SIG{sig}: {err}"
        );
        // The runtime's last command said EPISODE_DONE: the simulator ends with it, its arm
        // at rest without a reflex.
        let (ok, err) = ends_by_itself(sim, "firmware-sim after EPISODE_DONE");
        assert!(ok, "firmware-sim SIG{sig}: {err}");
        assert!(
            err.contains("0 reflex stops") && err.contains("ended by episode-done"),
            "firmware-sim SIG{sig}: {err}"
        );
    }
}

#[test]
fn the_simulator_ends_on_a_signal_after_its_peer_died() {
    let dir = temp_dir("sig-left");
    let blob = dir.join("p.blob");
    std::fs::write(&blob, blob_bytes(TaskId::VPush, 3)).unwrap();
    for sig in ["INT", "TERM"] {
        let service = unique_service(&format!("sig-left-{sig}"));
        let sim = spawn_sim(TaskId::VPush, &service, &["--mode", "lockstep"]);
        let mut rt = spawn_runtime(&blob, &service, &["--mode", "lockstep"]);
        std::thread::sleep(Duration::from_millis(1500));
        rt.kill().expect("SIGKILL the runtime");
        let _ = rt.wait();
        // The runtime has gone without a word; the simulator waits for commands that do not
        // come.
        std::thread::sleep(Duration::from_millis(300));
        let (ok, err) = end_with(sim, sig, "firmware-sim after its peer died");
        assert!(ok, "firmware-sim SIG{sig}: {err}");
        assert!(
            err.contains("firmware-sim:") && err.contains("ended by signal"),
            "{err}"
        );
    }
}
