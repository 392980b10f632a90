//! The kernel allocates nothing: decoding a blob, 10,000 inferences, observations and MEE
//! evaluations, controller steps, the arm's servo and kinematics, counted by a global allocator
//! that counts on this thread only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use shared::blob::{self, MAX_BLOB_LEN, PolicyBlob, Provenance};
use shared::mee::min_escape_energy;
use shared::policy::{ACTIVATION_TABLE_LEN, Activation, LayerParams, Network, ObsNorm};
use shared::task::observation::observe;
use shared::task::{MAX_OBSERVATION, Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

struct Counting;

thread_local! {
    // Const-initialised and without destructors: touching them never allocates. Per thread, so
    // tests running in parallel do not count each other's allocations.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn add(n: usize) {
    ALLOCATIONS.with(|a| a.set(a.get() + 1));
    BYTES.with(|b| b.set(b.get() + n));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            add(layout.size());
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            add(new_size);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, usize, usize) {
    let (a0, b0) = (ALLOCATIONS.with(Cell::get), BYTES.with(Cell::get));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (
        r,
        ALLOCATIONS.with(Cell::get) - a0,
        BYTES.with(Cell::get) - b0,
    )
}

/// A 2 x 64 tanh network for `task` with patterned weights (setup: allocates freely).
fn encoded_blob(task: TaskId) -> Vec<u8> {
    let spec = task.spec();
    let widths = [spec.observation.len(), 64, 64, spec.actions.len()];
    let weights: Vec<Vec<u8>> = widths
        .windows(2)
        .map(|w| {
            (0..w[0] * w[1])
                .map(|i| ((i * 37 + 11) % 255) as u8)
                .collect()
        })
        .collect();
    let step = 0.004f32;
    let table: Vec<u8> = (0..ACTIVATION_TABLE_LEN)
        .map(|k| {
            let z = (k as f64 - 2048.0) * step as f64;
            (127.0 * z.tanh()).round() as i8 as u8
        })
        .collect();
    let scales = vec![0.001f32; 64];
    let biases = vec![10i32; 64];
    let params: Vec<LayerParams<'_, '_>> = (0..3)
        .map(|l| LayerParams {
            inputs: widths[l],
            outputs: widths[l + 1],
            weights: &weights[l],
            scales: &scales,
            biases: &biases,
            activation: if l < 2 {
                Activation::Table {
                    step,
                    table: &table,
                }
            } else {
                Activation::Linear
            },
        })
        .collect();
    let norm = ObsNorm {
        len: widths[0],
        mean: [0.1; MAX_OBSERVATION],
        gain: [20.0; MAX_OBSERVATION],
    };
    let blob = PolicyBlob {
        morphology: Morphology::midpoint(task),
        network: Network::new(norm, &params).unwrap(),
        action_scale: spec.actions.iter().map(|a| a.scale as f32).collect(),
        period_cycles: spec.timing.period_cycles,
        provenance: Provenance {
            seed: 1,
            training_steps: 2,
            success_rate: 0.5,
        },
    };
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = blob::encode(&blob, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

#[test]
fn decoding_inference_observation_and_mee_allocate_nothing() {
    for task in TaskId::ALL {
        let bytes = encoded_blob(task);
        let ((), allocations, bytes_allocated) = counted(|| {
            let blob = blob::decode(&bytes).expect("valid blob");
            let mut state = RobotState::ZERO;
            let mut obs = [0.0f32; MAX_OBSERVATION];
            let mut action = [0.0f32; 4];
            let mut total = 0.0f64;
            for i in 0..10_000u32 {
                state.object_pose[0] = 0.001 * i as f64;
                state.object_pose[1] = 0.5 + 0.0001 * i as f64;
                state.joints[2] = 0.05;
                let n = observe(&blob.morphology, ShapeId(0), &state, &mut obs).unwrap();
                blob.network.infer(&obs[..n], &mut action).unwrap();
                total += min_escape_energy(&blob.morphology, ShapeId(0), &state);
                total += action[0] as f64;
            }
            assert!(total.is_finite());
        });
        assert_eq!(
            (allocations, bytes_allocated),
            (0, 0),
            "{task}: the kernel allocated"
        );
    }
}

#[test]
fn a_hundred_thousand_controller_steps_allocate_nothing() {
    use shared::control::{Controller, ControllerConfig};
    for task in TaskId::ALL {
        let bytes = encoded_blob(task);
        let blob = blob::decode(&bytes).expect("valid blob");
        let mut cfg = ControllerConfig::new(ShapeId(0));
        cfg.resume = true;
        let mut controller = Controller::new(&blob, cfg).unwrap();
        let mut state = RobotState::ZERO;
        state.task = task as u16;
        if task == TaskId::PandaUPush {
            state.joints = shared::task::franka::READY_POSE;
        }
        let ((), allocations, _) = counted(|| {
            for seq in 1..=100_000u64 {
                state.seq = seq;
                state.stamp_ns = (seq - 1) * 1_000_000;
                state.object_pose[0] = 0.4 + 1e-6 * seq as f64;
                // Every 1000th cycle a gap of 30 missing states: safe stop and resume paths too.
                let fresh = seq % 1000 >= 30;
                let cmd = controller.step(fresh.then_some(&state), (seq - 1) * 1_000_000);
                assert!(cmd.velocity.iter().all(|v| v.is_finite()));
            }
        });
        assert_eq!(allocations, 0, "{task}: Controller::step allocated");
        assert!(controller.counters().safe_stops > 0);
    }
}

#[test]
fn the_arms_servo_and_kinematics_allocate_nothing() {
    use shared::arm::{self, Servo};
    use shared::task::franka::{FR3, PANDA, READY_POSE};
    for spec in [&PANDA, &FR3] {
        let mut servo = Servo::new(spec, 0.12);
        let mut q = arm::place(spec, READY_POSE, 0.45, 0.25, 0.12, -1.5).expect("reachable");
        let (sum, n, bytes) = counted(|| {
            let mut sum = 0.0;
            for k in 0..10_000 {
                let t = k as f64 * 1e-3;
                servo.step(&q, 1e-3, [0.1 * t.sin(), 0.05 * t.cos(), 0.2]);
                for (qi, v) in q.iter_mut().zip(servo.dq) {
                    *qi += v * 1e-3;
                }
                sum += arm::tool_pose(&arm::forward(&q))[5] + arm::twist(&q, &servo.dq)[0];
            }
            sum
        });
        assert!(sum.is_finite());
        assert_eq!(
            (n, bytes),
            (0, 0),
            "{}: {n} allocations, {bytes} bytes",
            spec.name
        );
    }
}

#[test]
fn the_counter_sees_an_allocation() {
    // Without this, a broken counter would make the test above pass vacuously.
    let (v, allocations, _) = counted(|| std::hint::black_box(vec![1u8; 100]));
    assert_eq!(v.len(), 100);
    assert!(allocations >= 1);
}
