//! What a training episode's reset costs: building each task's scene at kinematic fidelity (the
//! training world), and the parts of Panda-UPush's that solve the arm's inverse kinematics
//! (placing the arm at the start pose, then its yaw reach, which bounds the training tool's
//! turn).
//!
//! `cargo bench -p firmware-sim --bench reset`. Each iteration builds from the next seed, so the
//! mean is over start poses; Panda-UPush's poses are spread over its whole start range.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use firmware_sim::arm::panda::Panda;
use firmware_sim::{Scene, SceneConfig};
use shared::task::geometry::U_TIP_HEIGHT;
use shared::task::upush::{START_RANGE, START_YAW};
use shared::task::{Morphology, ShapeId, TaskId};

fn scene_reset(c: &mut Criterion) {
    for task in TaskId::ALL {
        let morphology = Morphology::midpoint(task);
        let mut seed = 0;
        c.bench_function(&format!("Scene::new/{task}"), |b| {
            b.iter(|| {
                seed += 1;
                Scene::new(SceneConfig::new(morphology.clone(), ShapeId(0), seed))
                    .expect("a midpoint design's scene builds")
            })
        });
    }
}

/// Start positions on a 5 x 5 grid over Panda-UPush's start range.
fn upush_starts() -> Vec<[f64; 2]> {
    let [(x0, x1), (y0, y1)] = START_RANGE;
    (0..25)
        .map(|k| {
            let (i, j) = ((k % 5) as f64 / 4.0, (k / 5) as f64 / 4.0);
            [x0 + (x1 - x0) * i, y0 + (y1 - y0) * j]
        })
        .collect()
}

fn upush_arm(c: &mut Criterion) {
    let starts = upush_starts();
    let placed: Vec<Panda> = starts
        .iter()
        .map(|&[x, y]| {
            let mut arm = Panda::ready();
            assert!(arm.place(x, y, U_TIP_HEIGHT, START_YAW), "start ({x}, {y})");
            arm
        })
        .collect();
    let mut k = 0;
    c.bench_function("Panda::place from ready/panda-upush start", |b| {
        b.iter(|| {
            k = (k + 1) % starts.len();
            let [x, y] = starts[k];
            let mut arm = Panda::ready();
            arm.place(black_box(x), black_box(y), U_TIP_HEIGHT, START_YAW)
        })
    });
    c.bench_function("Panda::yaw_reach/panda-upush start", |b| {
        b.iter(|| {
            k = (k + 1) % placed.len();
            black_box(&placed[k]).yaw_reach()
        })
    });
}

criterion_group!(benches, scene_reset, upush_arm);
criterion_main!(benches);
