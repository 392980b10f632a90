//! The cage matters in our worlds: per task, a hand-written controller that cages the object and
//! one that does not, run over the upper half of the paper's disturbance grid with the task's
//! own success rule. The caging controller must succeed more often, by a margin each test states
//! and with a two-proportion z of at least 3 (one-sided p < 0.0014), so that chance cannot
//! explain it over the episodes run.
//!
//! The pushing tasks push with the tool's mouth (the object in the V or the U) or with its back
//! (the object against the outer face of the apex); Catch catches in a deep basket or on a flat
//! plate with the same tracker; Scoop lifts with the tips turned in under the cube or with a side
//! pinch alone. Catch, VPush and Scoop take a few seconds each, Panda-UPush about 30 s; `cargo test -p codesign --lib cage_matters --
//! --nocapture` prints their figures (BENCHMARKS.md).

use std::f64::consts::PI;

use shared::task::observation::to_frame;
use shared::task::{Morphology, ShapeId, TaskId};

use super::{TaskEnv, TaskEnvConfig, wrap};
use crate::env::Env;

/// An observation entry by name, in world units (the observation divides by the field's scale).
fn raw(task: TaskId, obs: &[f64], name: &str) -> f64 {
    let fields = task.spec().observation;
    let i = fields
        .iter()
        .position(|f| f.name == name)
        .unwrap_or_else(|| panic!("{task} has no observation {name}"));
    obs[i] * fields[i].scale
}

/// A controller: the action for policy step `k` and observation `obs`.
type Controller<'a> = &'a dyn Fn(u32, &[f64]) -> Vec<f64>;

/// Whether the episode from `seed` ends in success under `controller`.
fn succeeds(config: &TaskEnvConfig, seed: u64, controller: Controller) -> bool {
    let mut env = TaskEnv::new(config.clone());
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(seed, &mut obs);
    for k in 0.. {
        let action = controller(k, &obs);
        let s = env.step(&action, &mut obs);
        if s.terminated || s.truncated {
            return s.success;
        }
    }
    unreachable!()
}

/// The upper half of `task`'s sweep grid, as grid indices.
fn upper(task: TaskId) -> std::ops::Range<u32> {
    let points = task.spec().disturbance.sweep_points;
    points / 2..points
}

/// Successes of `controller` over `per_sigma` episodes at each sigma of the task's sweep grid
/// with an index in `grid`, and the episodes run.
fn over_grid(
    task: TaskId,
    grid: std::ops::Range<u32>,
    design: &[f64],
    shape: u8,
    per_sigma: u64,
    controller: Controller,
) -> (u64, u64) {
    let spec = task.spec();
    let (mut wins, mut runs) = (0, 0);
    for k in grid {
        let config = TaskEnvConfig {
            sigma: spec.sweep_sigma(k),
            morphology: Some(Morphology::new(task, design).expect("a valid design")),
            shape: Some(ShapeId(shape)),
            ..TaskEnvConfig::new(task)
        };
        for e in 0..per_sigma {
            wins += succeeds(&config, 1000 * k as u64 + e, controller) as u64;
            runs += 1;
        }
    }
    (wins, runs)
}

/// Asserts that `caging` beats `free` by at least `margin` in success rate, with z >= 3.
fn assert_cage_matters(
    task: TaskId,
    grid: std::ops::Range<u32>,
    caging: (u64, u64),
    free: (u64, u64),
    margin: f64,
) {
    let (p1, p2) = (
        caging.0 as f64 / caging.1 as f64,
        free.0 as f64 / free.1 as f64,
    );
    let pooled = (caging.0 + free.0) as f64 / (caging.1 + free.1) as f64;
    let se = (pooled * (1.0 - pooled) * (1.0 / caging.1 as f64 + 1.0 / free.1 as f64)).sqrt();
    let z = if se > 0.0 { (p1 - p2) / se } else { 0.0 };
    let spec = task.spec();
    let (lo, hi) = (spec.sweep_sigma(grid.start), spec.sweep_sigma(grid.end - 1));
    eprintln!(
        "{task}, sigma {lo} to {hi}: caging {}/{} = {p1:.3}, not caging {}/{} = {p2:.3}, \
         difference {:.3}, z {z:.2}",
        caging.0,
        caging.1,
        free.0,
        free.1,
        p1 - p2
    );
    assert!(
        p1 - p2 >= margin && z >= 3.0,
        "{task}: the caging controller succeeds {p1:.3}, the other {p2:.3} (margin {margin}, z {z:.2})"
    );
}

/// Drives a planar tool (VPush, Panda-UPush) so that the object is pushed toward the goal: with
/// the mouth (`mouth`: the object sits `inside` m in front of the apex) or with the back of the
/// apex (the object `inside` m behind it). `push` is the pushing speed, `gain` the position gain
/// (1/s), `tol` the alignment within which it pushes; the result is in the action range.
#[allow(clippy::too_many_arguments)]
pub(super) fn pusher(
    task: TaskId,
    obs: &[f64],
    names: [&str; 7],
    mouth: bool,
    inside: f64,
    push: f64,
    gain: f64,
    tol: f64,
) -> Vec<f64> {
    let v = |n: &str| raw(task, obs, n);
    let (o, t, yaw, g) = (
        [v(names[0]), v(names[1])],
        [v(names[2]), v(names[3])],
        v(names[4]),
        [v(names[5]), v(names[6])],
    );
    let (dx, dy) = (g[0] - o[0], g[1] - o[1]);
    let d = dx.hypot(dy).max(1e-9);
    let u = [dx / d, dy / d];
    let heading = dy.atan2(dx);
    let face = if mouth { heading } else { wrap(heading + PI) };
    // Where the tool's origin should be: behind the object on the goal line.
    let target = [o[0] - u[0] * inside, o[1] - u[1] * inside];
    let e = [target[0] - t[0], target[1] - t[1]];
    // Pushing once lined up (the object in front, on the line, the tool turned).
    let rel = to_frame(o, t, heading);
    let lined = (rel[1].abs() < tol && rel[0] > 0.0) as u8 as f64
        * (1.0 - wrap(face - yaw).abs() / 0.5).clamp(0.0, 1.0);
    let spec = task.spec();
    let vel = [
        gain * e[0] + lined * push * u[0],
        gain * e[1] + lined * push * u[1],
        2.0 * wrap(face - yaw),
    ];
    vel.iter()
        .zip(spec.actions)
        .map(|(v, a)| (v / a.scale).clamp(-1.0, 1.0))
        .collect()
}

pub(super) const VPUSH_NAMES: [&str; 7] = [
    "obj_x", "obj_y", "tool_x", "tool_y", "tool_yaw", "goal_x", "goal_y",
];
pub(super) const UPUSH_NAMES: [&str; 7] = [
    "obj_x", "obj_y", "ee_x", "ee_y", "ee_yaw", "goal_x", "goal_y",
];

/// VPush, a V of pi/3 (depth 0.87 m) and the disk (r 0.15 m, at the walls 0.4 m from the apex),
/// 24 episodes per sigma over 0.5 to 0.9.
#[test]
fn cage_matters_vpush() {
    let task = TaskId::VPush;
    let design = [PI / 3.0];
    let with_mouth = |_: u32, o: &[f64]| pusher(task, o, VPUSH_NAMES, true, 0.4, 0.3, 2.0, 0.1);
    let with_back = |_: u32, o: &[f64]| pusher(task, o, VPUSH_NAMES, false, 0.2, 0.3, 2.0, 0.1);
    let caging = over_grid(task, upper(task), &design, 0, 24, &with_mouth);
    let free = over_grid(task, upper(task), &design, 0, 24, &with_back);
    assert_cage_matters(task, upper(task), caging, free, 0.15);
}

/// Panda-UPush, a U of v_angle pi/2, l1 0.1 m, straight distal segments of 0.05 m (depth
/// 0.12 m) and the circle (r 0.04 m, at the walls 0.064 m from the apex), 100 episodes per sigma
/// over 2.0 to 3.6 N. Since the training world's tool turns about the flange as the arm's does
/// (2026-12-18), pushing with the back succeeds about 0.50 here (it was 0.32 when the tool turned
/// about its centre of mass, which swung the back across the object) and the mouth about 0.63:
/// the margin is 0.08, with the episodes to tell it from chance.
#[test]
fn cage_matters_panda_upush() {
    let task = TaskId::PandaUPush;
    let design = [PI / 2.0, 0.1, 0.0, 0.05];
    let with_mouth = |_: u32, o: &[f64]| pusher(task, o, UPUSH_NAMES, true, 0.064, 0.05, 2.0, 0.02);
    let with_back = |_: u32, o: &[f64]| pusher(task, o, UPUSH_NAMES, false, 0.05, 0.05, 2.0, 0.02);
    let caging = over_grid(task, upper(task), &design, 0, 100, &with_mouth);
    let free = over_grid(task, upper(task), &design, 0, 100, &with_back);
    assert_cage_matters(task, upper(task), caging, free, 0.08);
}

/// Catch, the same tracker under a deep basket (walls of 10 standing straight up) and a flat
/// plate (walls lying along the table, no rim: MEE 0), the circle, 24 episodes per sigma over
/// 0.5 to 0.9.
#[test]
fn cage_matters_catch() {
    let task = TaskId::Catch;
    let tracker = |_: u32, o: &[f64]| {
        let mut a = Vec::new();
        crate::eval::tests::TRACKER.act(o, &mut a);
        a
    };
    use crate::eval::Policy;
    let deep = [10.0, 10.0, 10.0, PI / 2.0, PI / 2.0];
    let flat = [10.0, 10.0, 10.0, PI, PI];
    let caging = over_grid(task, upper(task), &deep, 0, 24, &tracker);
    let free = over_grid(task, upper(task), &flat, 0, 24, &tracker);
    assert_cage_matters(task, upper(task), caging, free, 0.15);
}

/// Scoop, the 15 mm cube and one script: come down with the fingers open and the tips turned
/// out, close for 0.5 s while the tips turn back to straight, then lift at full speed (0.06 m in
/// 0.2 s, within the 1.0 s the rule allows). Hooked tips (0.045 m bent 1.35 rad) close under the
/// cube and cradle it; nearly straight ones (0.06 m bent 0.6 rad) only pinch it, with the soft
/// fingers' 2.5 N. Over the grid's middle, sigma 0.3 to 1.2 (where the paper's own success falls
/// from 0.92 to 0.51): above it the paper's policies succeed 0.26 and less, and ours 0.20 and
/// less (RESULTS.md), so the upper half leaves little to tell apart. 30 episodes per sigma.
#[test]
fn cage_matters_scoop() {
    let task = TaskId::Scoop;
    let script = |k: u32, o: &[f64]| -> Vec<f64> {
        match k {
            0..20 => vec![-1.0, 0.0, -1.0, -1.0],
            20..70 => vec![
                0.0,
                0.0,
                1.0,
                (-10.0 * raw(task, o, "flex")).clamp(-1.0, 1.0),
            ],
            _ => vec![1.0, 0.0, 0.0, 0.0],
        }
    };
    let grid = 1..5;
    let caging = over_grid(task, grid.clone(), &[0.045, 30.0], 5, 30, &script);
    let free = over_grid(task, grid.clone(), &[0.06, 10.0], 5, 30, &script);
    assert_cage_matters(task, grid, caging, free, 0.15);
}
