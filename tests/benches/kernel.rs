//! The runtime's kernel under criterion: int8 inference, each task's fast MEE and one whole
//! `Controller::step` per task, Panda-UPush's fast MEE over poses inside the U (where it searches
//! turning ways out), and the iceoryx2 round trip of our protocol (a `Command` out,
//! the robot's `RobotState` answering it back) between two threads of one process.
//!
//! `cargo bench -p hil-tests --bench kernel`. The blobs are untrained networks of the trained size
//! (2 x 64, as `codesign export` writes them: the cost does not depend on the weights); the
//! states come from the simulated robot after 200 cycles of that policy at arm fidelity.

use std::hint::black_box;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use criterion::{Criterion, criterion_group, criterion_main};
use shared::blob::decode;
use shared::control::{Controller, ControllerConfig};
use shared::task::observation::observe;
use shared::task::{MAX_ACTION, MAX_OBSERVATION, ShapeId, TaskId};
use shared::wire::{Command, RobotState};

fn kernel(c: &mut Criterion) {
    for task in TaskId::ALL {
        let bytes = hil_tests::blob_bytes(task, 1);
        let blob = decode(&bytes).expect("blob");
        let shape = ShapeId(0);
        let state = hil_tests::in_process(task, &bytes, 5, 200);
        let mut obs = [0.0f32; MAX_OBSERVATION];
        let n = observe(&blob.morphology, shape, &state, &mut obs).expect("observation");
        let mut out = [0.0f32; MAX_ACTION];
        c.bench_function(&format!("int8 inference/{task}"), |b| {
            b.iter(|| blob.network.infer(black_box(&obs[..n]), &mut out))
        });
        c.bench_function(&format!("fast MEE/{task}"), |b| {
            b.iter(|| shared::mee::min_escape_energy(&blob.morphology, shape, black_box(&state)))
        });
        let mut controller =
            Controller::new(&blob, ControllerConfig::new(shape)).expect("controller");
        let mut s = state;
        c.bench_function(&format!("Controller::step/{task}"), |b| {
            b.iter(|| {
                // A fresh state every cycle: the policy runs every `period` calls, as on the robot.
                s.seq += 1;
                s.stamp_ns += shared::task::CONTROL_PERIOD_NS;
                controller.step(Some(black_box(&s)), s.stamp_ns)
            })
        });
    }
}

fn round_trip(c: &mut Criterion) {
    let service = format!("cagecoopt-bench/rt-{}", std::process::id());
    let stop = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(AtomicBool::new(false));
    // The robot side: every command is answered by a state carrying its sequence number.
    let robot = {
        let (service, stop, ready) = (service.clone(), stop.clone(), ready.clone());
        std::thread::spawn(move || {
            let ports = shared::ports::RobotPorts::open(&service).expect("robot ports");
            ready.store(true, Ordering::Release);
            let mut state = RobotState::ZERO;
            while !stop.load(Ordering::Acquire) {
                ports
                    .drain_commands(|cmd| state.seq = cmd.seq)
                    .expect("receive");
                if state.seq != 0 {
                    ports.publish(&state).expect("publish");
                    state.seq = 0;
                }
            }
        })
    };
    while !ready.load(Ordering::Acquire) {
        std::thread::yield_now();
    }
    let ports = shared::ports::RuntimePorts::open(&service).expect("runtime ports");
    // Until both sides see each other, a command may go unanswered: resend until one comes back.
    let mut seq = 0u64;
    let send = |seq: u64| {
        let cmd = Command {
            seq,
            ..Command::ZERO
        };
        loop {
            ports.update_connections().expect("connect");
            ports.publish(&cmd).expect("publish");
            for _ in 0..100_000 {
                if let Some(s) = ports.newest_state().expect("receive")
                    && s.seq == seq
                {
                    return;
                }
            }
        }
    };
    seq += 1;
    send(seq);
    c.bench_function("iceoryx2 round trip (command -> state)", |b| {
        b.iter(|| {
            seq += 1;
            send(seq)
        })
    });
    stop.store(true, Ordering::Release);
    robot.join().expect("robot thread");
}

/// Panda-UPush's fast MEE where it searches turning ways out: each polygon at 300 poses inside
/// the U of the midpoint design (centres on a 10 x 5 grid across it, six yaws over a half turn), one pose
/// per call in turn, so the mean is over the poses.
fn upush_inside(c: &mut Criterion) {
    let task = TaskId::PandaUPush;
    let m = shared::task::Morphology::midpoint(task);
    let u = shared::task::geometry::UTool::from_values(m.values());
    let [_, knee, _] = u.upper_polyline();
    let poses: Vec<([f64; 2], f64)> = (0..300)
        .map(|k| {
            let (i, j, l) = (k % 10, (k / 10) % 5, k / 50);
            let x = u.depth() * (0.1 + 0.08 * i as f64);
            let y = knee[1] * (j as f64 - 2.0) * 0.2;
            ([x, y], std::f64::consts::PI * (l as f64 / 6.0 - 0.5))
        })
        .collect();
    for (index, shape) in task.spec().shapes.iter().enumerate() {
        if !matches!(shape.kind, shared::task::ShapeKind::Polygon { .. }) {
            continue;
        }
        let mut k = 0;
        c.bench_function(
            &format!("fast MEE/panda-upush, shape {index} in the U"),
            |b| {
                b.iter(|| {
                    k = (k + 1) % poses.len();
                    let (rel, yaw) = poses[k];
                    shared::mee::upush(&u, shape, black_box(rel), black_box(yaw))
                })
            },
        );
    }
}

criterion_group!(benches, kernel, upush_inside, round_trip);
criterion_main!(benches);
