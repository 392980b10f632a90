//! Scoop: a scoop gripper lifts a small cube (3-D, gravity). Everything the kernel holds about the
//! task in one place: its spec (timing, disturbance, reward and score weights), its morphology
//! schema, shapes, observation table, actions and actuated degrees of freedom. Numbers and their
//! sources: `docs/tasks.md`.

use core::f64::consts::PI;

use super::action::{ActionSpec, act, quick};
use super::joints::{JointSpec, joint};
use super::morphology::{ParamSpec, param};
use super::observation::Read::*;
use super::observation::{ObsField, f};
use super::shape::{ShapeKind, ShapeSpec, shape};
use super::{Contact, Disturbance, DisturbanceKind, FrictionRule, TaskId, TaskSpec, Timing};
use crate::wire::pose::{PITCH, Z};

/// The lift that counts as success *(paper)*: at least 0.06 m within [`LIFT_WITHIN`], m.
pub const SUCCESS_LIFT: f64 = 0.06;
/// The time within which the cube must be lifted *(paper)*, s.
pub const LIFT_WITHIN: f64 = 1.0;

pub(super) static SPEC: TaskSpec = TaskSpec {
    id: TaskId::Scoop,
    name: "scoop",
    summary: "a scoop gripper lifts a small cube (3-D, gravity)",
    paper_name: "Scoop",
    morphology: &PARAMS,
    shapes: &SHAPES,
    observation: &OBSERVATION,
    actions: &ACTIONS,
    joints: &DOFS,
    disturbance: Disturbance {
        kind: DisturbanceKind::ForceXYZ,
        train_sigma: 0.1,
        // A fresh force every 1/240 s physics step of the reference's world *(ref)*.
        interval: 1.0 / 240.0,
        pulse: 1.0 / 240.0,
        sweep_max_sigma: 2.4,
        sweep_points: 9,
    },
    // PyBullet *(ref)*: its plane's 1.0; the gripper's links name no friction, so Bullet's
    // default 0.5; the cube's 0.8 is in SHAPES. So the cube slides on the table with 0.8 and on
    // the tips with 0.4.
    contact: Contact {
        rule: FrictionRule::Product,
        floor: 1.0,
        tool: 0.5,
    },
    // Policy at 100 Hz, physics at 1 kHz (the paper). 2.0 s: the paper's 1.0 s to lift, then
    // the reference's 100 policy steps (1.0 s here) with the cube held up (`docs/tasks.md`).
    timing: Timing {
        physics_dt: 1.0 / 1000.0,
        steps_per_action: 10,
        horizon_actions: 200,
        period_cycles: 10,
    },
    // MEE here is m g h with m = 0.1 kg and h about 0.01 m, so about 0.01 J: a weight of 10
    // makes the caging term about 0.1 per step, 10 over an episode, below the lift's 60 and the
    // success's 100. At 100 (about 3 per step, 300 over an episode, with the force-limited
    // gripper) one seed in three learnt to cradle the cube on the table and never lift it
    // (BENCHMARKS.md, "Scoop with a force-limited gripper").
    mee_reward_weight: 10.0,
    success_reward: 100.0,
    // The authors' caging score counts the steps a cube survives random shaking, weighted
    // 1/2000 (`optimizer/mtbo.py`): a tie-breaker beside success. It is not an energy, so it has
    // no conversion; ours keeps its role by scoring a cube cradled 2 cm below the rim
    // (0.1 kg x 9.81 x 0.02 = 0.0196 J) at 0.1.
    score_mee_weight: 5.0,
    baseline_score_mee_weight: 5.0,
    design_iterations: 30,
};

/// Scoop: the fingertip. The curvature is in 1/m; over `[10, 50]` the tip of `[0.03, 0.06]` m
/// bends through 0.3 to 3.0 rad, from a nearly straight blade to a deep hook, which spans the
/// reference's mesh family (curvature grid 2..8 in its own units).
const PARAMS: [ParamSpec; 2] = [
    param(
        "tip_length",
        "m",
        0.03,
        0.06,
        "arc length l6 of each fingertip",
    ),
    param(
        "tip_curvature",
        "1/m",
        10.0,
        50.0,
        "curvature kappa of each fingertip arc",
    ),
];

const fn cube(name: &'static str, half: f64) -> ShapeSpec {
    shape(name, ShapeKind::Cube { half }, 0.1, 0.8, 2.0 * half)
}

/// Scoop: cubes of half side 0.010 to 0.020 m in 11 steps (the reference's 11 values of the
/// continuous range), mass 0.1 kg, friction 0.8. Discrete so that MTBO's coregionalisation has a
/// task index per size.
static SHAPES: [ShapeSpec; 11] = [
    cube("cube-10mm", 0.010),
    cube("cube-11mm", 0.011),
    cube("cube-12mm", 0.012),
    cube("cube-13mm", 0.013),
    cube("cube-14mm", 0.014),
    cube("cube-15mm", 0.015),
    cube("cube-16mm", 0.016),
    cube("cube-17mm", 0.017),
    cube("cube-18mm", 0.018),
    cube("cube-19mm", 0.019),
    cube("cube-20mm", 0.020),
];

/// Scoop (ours): lengths over 0.1 m (the gripper's scale), angles over pi, velocities as
/// they are.
const OBSERVATION: [ObsField; 12] = [
    f(
        "lift_z",
        Tool(Z),
        0.1,
        "gripper height above the table",
        "m",
    ),
    f("pitch", Tool(PITCH), PI, "wrist pitch", ""),
    f("opening", Joint(2), 0.1, "finger opening", "m"),
    f("flex", Joint(3), PI, "tip flex", ""),
    f(
        "cube_rel_x",
        CubeInGripper(0),
        0.1,
        "cube x in the gripper frame",
        "m",
    ),
    f(
        "cube_rel_z",
        CubeInGripper(1),
        0.1,
        "cube z in the gripper frame",
        "m",
    ),
    f(
        "cube_rel_pitch",
        CubePitchInGripper,
        PI,
        "cube pitch relative to the gripper",
        "",
    ),
    f("cube_vx", ObjectVelocity(0), 1.0, "cube vx", "m/s"),
    f("cube_vz", ObjectVelocity(2), 1.0, "cube vz", "m/s"),
    f("tip_length", TipLength, 0.06, "tip length", "m"),
    f(
        "tip_curvature",
        TipCurvature,
        50.0,
        "tip curvature",
        "per m",
    ),
    f("cube_half", CubeHalf, 0.02, "cube half side", "m"),
];

/// Scoop *(paper)*: gripper vertical velocity, wrist pitch rate, finger closing velocity, tip flex
/// rate. Scales: 0.3 m/s lifts the cube the required 0.06 m in 0.2 s; pi rad/s turns the wrist or
/// the tip a quarter turn in 0.5 s; 0.1 m/s closes a 0.06 m opening in 0.3 s; all within a 1 s
/// episode.
const ACTIONS: [ActionSpec; 4] = [
    act("v_lift", "m/s", 0.3, quick(0.3)),
    act("omega_pitch", "rad/s", PI, quick(PI)),
    act("v_close", "m/s", 0.1, quick(0.1)),
    act("omega_flex", "rad/s", PI, quick(PI)),
];

/// Scoop: the gripper's height above the table, wrist pitch, finger opening (distance between
/// the fingers) and tip flex.
const DOFS: [JointSpec; 4] = [
    joint("lift_z", "m", 0.0, 0.3),
    joint("pitch", "rad", -PI / 2.0, PI / 2.0),
    joint("opening", "m", 0.0, 0.1),
    joint("flex", "rad", -0.5, 1.0),
];
