//! What a training episode's reset costs: building each task's scene at kinematic fidelity (the
//! training world); Panda-UPush's inverse kinematics placing the arm at the start pose, and one
//! physics step of its arm in each fidelity, which every step of an episode pays.
//!
//! `cargo bench -p firmware-sim --bench reset`. Each iteration builds from the next seed, so the
//! mean is over start poses; Panda-UPush's poses are spread over its whole start range.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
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
    // One physics step of each fidelity's arm from the start poses, moving and turning.
    let command = [0.05, -0.05, 0.5];
    for (name, dt, unlimited) in [
        ("Panda::step_unlimited (training, 5 ms)", 0.005, true),
        ("Panda::step (arm fidelity, 1 ms)", 0.001, false),
    ] {
        c.bench_function(&format!("{name}/panda-upush start"), |b| {
            b.iter_batched_ref(
                || {
                    k = (k + 1) % placed.len();
                    placed[k].clone()
                },
                |arm| {
                    if unlimited {
                        arm.step_unlimited(dt, black_box(command))
                    } else {
                        arm.step(dt, black_box(command))
                    }
                },
                BatchSize::SmallInput,
            )
        });
    }
}

criterion_group!(benches, scene_reset, upush_arm);
criterion_main!(benches);
