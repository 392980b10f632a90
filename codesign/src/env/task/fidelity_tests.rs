//! Where a gap between the training world and the HIL world comes from, with the cage tests'
//! hand-written pushers (no policy, so nothing learnt reacts to the difference): the same
//! episodes in the training world (`kinematic`), in its tool at the HIL world's 1 ms step and
//! policy period (`kinematic-fine`), and on the robot (`arm`). Between the first two only the
//! integration step differs; between the last two only the robot (the Panda's joints under
//! their limits, or the planar tasks' action limiter).
//!
//! The fast test checks that the fine world's tool is the training world's; the diagnostics print
//! success per fidelity, the episodes lost and gained between them, and how the tool followed its
//! commands on the robot (`cargo test -p codesign --release --lib fidelity_gap -- --ignored
//! --nocapture`; BENCHMARKS.md, "Panda-UPush's HIL gap").

use std::f64::consts::PI;

use firmware_sim::Fidelity;
use shared::task::success::in_workspace;
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::state_flags;

use super::cage_tests::{UPUSH_NAMES, VPUSH_NAMES, pusher};
use super::{TaskEnv, TaskEnvConfig, wrap};
use crate::env::Env;

const FIDELITIES: [Fidelity; 3] = [Fidelity::Kinematic, Fidelity::KinematicFine, Fidelity::Arm];

/// How the tool followed its commands over an episode, per policy action: the commanded planar
/// displacement (twist times the action's duration) against the one the tool made.
#[derive(Default)]
struct Tracking {
    actions: u64,
    /// Sums of squared position (m^2) and yaw (rad^2) errors.
    position_sq: f64,
    yaw_sq: f64,
    /// Worst position error, m.
    position_max: f64,
    /// Actions whose last physics step clipped a joint or Cartesian limit.
    clipped: u64,
    /// Largest change of the tool's height over an action, m, and largest roll or pitch, rad
    /// (the planar tasks' commands leave all three alone).
    height_max: f64,
    tilt_max: f64,
    /// Where the largest tilt was: the episode's seed, the action's index in it, whether that
    /// action ended clipped, the tool's pose and the joints then.
    tilt_at: (u64, u32, bool, [f64; 6], [f64; 7]),
}

impl Tracking {
    fn rms_mm(&self) -> f64 {
        1e3 * (self.position_sq / self.actions.max(1) as f64).sqrt()
    }

    fn rms_mrad(&self) -> f64 {
        1e3 * (self.yaw_sq / self.actions.max(1) as f64).sqrt()
    }
}

/// How an episode ended.
#[derive(Clone, Copy, Debug)]
struct End {
    success: bool,
    /// Policy actions taken.
    actions: u32,
    /// Ended before the horizon (the task's termination rule), and why: the tool out of the
    /// workspace, the object out of it (Panda-UPush's and VPush's rules; both may hold).
    terminated: bool,
    tool_out: bool,
    object_out: bool,
}

/// One episode of `controller` from `seed`, with the tool's tracking added to `tracking`.
fn episode(
    config: &TaskEnvConfig,
    seed: u64,
    controller: &dyn Fn(&[f64]) -> Vec<f64>,
    tracking: &mut Tracking,
) -> End {
    let spec = config.task.spec();
    let seconds = config.fidelity.action_period(config.task);
    let mut env = TaskEnv::new(config.clone());
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(seed, &mut obs);
    let mut before = env.scene_state().expect("reset builds the scene").tool_pose;
    let mut actions = 0;
    loop {
        let action = controller(&obs);
        let s = env.step(&action, &mut obs);
        let state = env.scene_state().expect("the scene stays");
        let after = state.tool_pose;
        let command: Vec<f64> = action
            .iter()
            .zip(spec.actions)
            .map(|(a, f)| a.clamp(-1.0, 1.0) * f.scale * seconds)
            .collect();
        let (ex, ey) = (
            after[0] - before[0] - command[0],
            after[1] - before[1] - command[1],
        );
        let e = ex.hypot(ey);
        actions += 1;
        tracking.actions += 1;
        tracking.position_sq += e * e;
        tracking.position_max = tracking.position_max.max(e);
        tracking.yaw_sq += wrap(after[5] - before[5] - command[2]).powi(2);
        tracking.height_max = tracking.height_max.max((after[2] - before[2]).abs());
        let limits = state_flags::JOINT_LIMIT_CLIPPED | state_flags::CARTESIAN_LIMIT_CLIPPED;
        let clipped = state.flags & limits != 0;
        let tilt = after[3].abs().max(after[4].abs());
        if tilt > tracking.tilt_max {
            tracking.tilt_max = tilt;
            tracking.tilt_at = (seed, actions, clipped, after, state.joints);
        }
        tracking.clipped += clipped as u64;
        before = after;
        if s.terminated || s.truncated {
            let out = |p| !in_workspace(config.task, p);
            return End {
                success: s.success,
                actions,
                terminated: s.terminated,
                tool_out: out(state.tool_xy()),
                object_out: out(state.object_xy()),
            };
        }
    }
}

/// `controller` from each of `seeds` in every fidelity of `base` (its fidelity replaced), printed
/// per fidelity with its success, how its episodes ended and how the tool followed its commands,
/// then the episodes lost and gained between the fidelities; the trackings in [`FIDELITIES`]
/// order.
fn gap(
    base: &TaskEnvConfig,
    seeds: &[u64],
    controller: &dyn Fn(&[f64]) -> Vec<f64>,
) -> Vec<Tracking> {
    let task = base.task;
    let n = seeds.len();
    let mut ends = Vec::new();
    let mut trackings = Vec::new();
    for fidelity in FIDELITIES {
        let config = TaskEnvConfig {
            fidelity,
            ..base.clone()
        };
        let mut tracking = Tracking::default();
        let e: Vec<End> = seeds
            .iter()
            .map(|&seed| episode(&config, seed, controller, &mut tracking))
            .collect();
        let count = |f: &dyn Fn(&End) -> bool| e.iter().filter(|x| f(x)).count();
        let wins = count(&|x| x.success);
        eprintln!(
            "{task} {fidelity:>14}: success {wins}/{n} = {:.3}; {} ended early ({} of them \
             successes; tool out {}, object out {}), mean length {:.0} actions; tool against its \
             command per action: position rms {:.2} mm (max {:.2}), yaw rms {:.2} mrad, height \
             change max {:.3} mm, tilt max {:.2} mrad; {} of {} actions end clipped",
            wins as f64 / n as f64,
            count(&|x| x.terminated),
            count(&|x| x.terminated && x.success),
            count(&|x| x.terminated && x.tool_out),
            count(&|x| x.terminated && x.object_out),
            e.iter().map(|x| x.actions as f64).sum::<f64>() / n as f64,
            tracking.rms_mm(),
            1e3 * tracking.position_max,
            tracking.rms_mrad(),
            1e3 * tracking.height_max,
            1e3 * tracking.tilt_max,
            tracking.clipped,
            tracking.actions
        );
        let (seed, action, clipped, pose, joints) = tracking.tilt_at;
        eprintln!(
            "{task} {fidelity:>14}: largest tilt in the episode of seed {seed}, action {action} \
             (clipped: {clipped}), tool pose {pose:.4?}, joints {joints:.4?}"
        );
        ends.push(e);
        trackings.push(tracking);
    }
    for (i, j) in [(0, 1), (1, 2), (0, 2)] {
        let pairs = || ends[i].iter().zip(&ends[j]);
        let lost = pairs().filter(|(a, b)| a.success && !b.success).count();
        let gained = pairs().filter(|(a, b)| !a.success && b.success).count();
        let shorter = pairs().filter(|(a, b)| b.actions < a.actions).count();
        eprintln!(
            "{task} {} -> {}: {lost} episodes lost, {gained} gained; {shorter} shorter",
            FIDELITIES[i], FIDELITIES[j]
        );
    }
    trackings
}

/// `task` with the design and shape pinned, at the training sigma.
fn pinned(task: TaskId, design: &[f64], shape: u8) -> TaskEnvConfig {
    TaskEnvConfig {
        morphology: Some(Morphology::new(task, design).expect("a valid design")),
        shape: Some(ShapeId(shape)),
        ..TaskEnvConfig::new(task)
    }
}

/// The cage test's U (v_angle pi/2, l1 0.1 m, straight distal segments of 0.05 m) and circle.
const UPUSH_DESIGN: [f64; 4] = [PI / 2.0, 0.1, 0.0, 0.05];

fn upush_pusher(obs: &[f64]) -> Vec<f64> {
    pusher(
        TaskId::PandaUPush,
        obs,
        UPUSH_NAMES,
        true,
        0.064,
        0.05,
        2.0,
        0.02,
    )
}

/// The fine world's tool is the training world's: it moves exactly as commanded (to f32's
/// precision) and, without a disturbance, a free tool ends its first actions where the training
/// world's does.
#[test]
fn the_fine_world_is_the_training_tool_at_one_millisecond() {
    let task = TaskId::PandaUPush;
    let mut poses = Vec::new();
    for fidelity in [Fidelity::Kinematic, Fidelity::KinematicFine] {
        assert_eq!(
            fidelity.action_period(task),
            0.1,
            "{fidelity}: Panda-UPush acts at 10 Hz"
        );
        let config = TaskEnvConfig {
            sigma: 0.0,
            morphology: Some(Morphology::new(task, &UPUSH_DESIGN).unwrap()),
            shape: Some(ShapeId(0)),
            fidelity,
            ..TaskEnvConfig::new(task)
        };
        let mut env = TaskEnv::new(config);
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(3, &mut obs);
        let start = env.scene_state().unwrap().tool_pose;
        // Away from the object (it starts in front of the tool, at lower y).
        for _ in 0..3 {
            env.step(&[0.0, 1.0, 0.5], &mut obs);
        }
        let end = env.scene_state().unwrap().tool_pose;
        poses.push((start, end));
    }
    let (k, f) = (poses[0], poses[1]);
    for i in [0, 1, 5] {
        assert_eq!(k.0[i], f.0[i], "pose {i}: both worlds start the tool alike");
        assert!(
            (k.1[i] - f.1[i]).abs() < 1e-4,
            "pose {i}: the training world's tool at {}, the fine world's at {}",
            k.1[i],
            f.1[i]
        );
    }
    assert!(k.1[1] - k.0[1] > 0.025, "the tool moved: {:?}", k);
}

/// Panda-UPush: 200 episodes of the mouth pusher at the training sigma in the three fidelities.
#[test]
#[ignore = "diagnostic, about a minute in release: --ignored --nocapture"]
fn fidelity_gap_panda_upush() {
    let seeds: Vec<u64> = (0..200).collect();
    let base = pinned(TaskId::PandaUPush, &UPUSH_DESIGN, 0);
    let trackings = gap(&base, &seeds, &upush_pusher);
    assert!(
        trackings[1].rms_mm() < 0.01,
        "the fine world's tool follows its command exactly ({:.4} mm)",
        trackings[1].rms_mm()
    );
}

/// VPush: 200 episodes of the mouth pusher (V of pi/3, the disk) at the training sigma. Its
/// commanded twist is the V's centre of mass's, as Box2D's body velocity is in the authors'
/// world, so the tool's origin (the apex) is off the command by the turn about that centre.
#[test]
#[ignore = "diagnostic, about a minute in release: --ignored --nocapture"]
fn fidelity_gap_vpush() {
    let task = TaskId::VPush;
    let control = |o: &[f64]| pusher(task, o, VPUSH_NAMES, true, 0.4, 0.3, 2.0, 0.1);
    let seeds: Vec<u64> = (0..200).collect();
    gap(&pinned(task, &[PI / 3.0], 0), &seeds, &control);
}

/// A trained policy's gap: `CCO_GAP_POLICY` (a checkpoint) at the design `CCO_GAP_DESIGN`
/// (comma-separated), its mean action, on `codesign evaluate`'s 200 episodes (seed 12345,
/// random shapes, the sigma it trained with).
#[test]
#[ignore = "diagnostic of a trained policy: CCO_GAP_POLICY=CKPT CCO_GAP_DESIGN=v1,v2,.. --ignored --nocapture"]
fn fidelity_gap_of_a_policy() {
    use crate::eval::{FloatPolicy, Policy, Sampling};
    let path = std::env::var("CCO_GAP_POLICY").expect("CCO_GAP_POLICY: a checkpoint");
    let design: Vec<f64> = std::env::var("CCO_GAP_DESIGN")
        .expect("CCO_GAP_DESIGN: the design's values")
        .split(',')
        .map(|v| v.trim().parse().expect("a number"))
        .collect();
    let c = crate::runs::train::load_checkpoint(std::path::Path::new(&path)).expect("a checkpoint");
    let task = c.task().expect("a task");
    let policy = FloatPolicy::of(&c, Sampling::Mean);
    let base = TaskEnvConfig {
        morphology: Some(Morphology::new(task, &design).expect("a valid design")),
        ..TaskEnvConfig::trained(task, &c.env)
    };
    let seeds: Vec<u64> = (0..200)
        .map(|i| shared::rng::derive_seed(12345, 0, i))
        .collect();
    let act = |obs: &[f64]| {
        let mut a = Vec::new();
        policy.act(obs, &mut a);
        a
    };
    gap(&base, &seeds, &act);
}
