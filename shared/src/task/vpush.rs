//! VPush: a V-shaped tool pushes an object into a goal (planar, friction). Everything the kernel
//! holds about the task in one place: its spec (timing, disturbance, reward and score weights), its
//! morphology schema, shapes, observation table, actions and actuated degrees of freedom. Numbers
//! and their sources: `docs/tasks.md`.

use core::f64::consts::PI;

use super::action::{ActionSpec, act, quick};
use super::joints::{JointSpec, joint};
use super::morphology::{ParamSpec, param};
use super::observation::Read::*;
use super::observation::{ObsField, f};
use super::shape::{ShapeKind, ShapeSpec, shape, square};
use super::{Contact, Disturbance, DisturbanceKind, FrictionRule, TaskId, TaskSpec, Timing};
use crate::wire::pose::{X, Y, YAW};

pub(super) static SPEC: TaskSpec = TaskSpec {
    id: TaskId::VPush,
    name: "vpush",
    summary: "a V-shaped tool pushes an object into a goal (planar, friction)",
    paper_name: "VPush",
    morphology: &PARAMS,
    shapes: &SHAPES,
    observation: &OBSERVATION,
    actions: &ACTIONS,
    joints: &DOFS,
    disturbance: Disturbance {
        kind: DisturbanceKind::ForceXY,
        train_sigma: 0.5,
        interval: 1.0 / 240.0,
        pulse: 1.0 / 240.0,
        sweep_max_sigma: 0.9,
        sweep_points: 10,
    },
    // PyBullet *(ref)*: plane 40/77, fingers 0.47, objects 40/77 (in SHAPES); so the object
    // slides on the plane with 0.27 and on the fingers with 0.24.
    contact: Contact {
        rule: FrictionRule::Product,
        floor: 40.0 / 77.0,
        tool: 0.47,
    },
    // The reference truncates at 10,000 actions; we train on 1,000 for speed (`docs/tasks.md`).
    timing: Timing {
        physics_dt: 1.0 / 240.0,
        steps_per_action: 5,
        horizon_actions: 1000,
        period_cycles: 21,
    },
    mee_reward_weight: 1.0,
    success_reward: 100.0,
    score_mee_weight: 1.0,
    baseline_score_mee_weight: 1.0,
    design_iterations: 50,
};

/// VPush: the opening angle of the V *(ref)*.
const PARAMS: [ParamSpec; 1] = [param(
    "theta",
    "rad",
    PI / 12.0,
    11.0 * PI / 12.0,
    "opening angle between the two fingers",
)];

static VPUSH_SQUARE: [[f64; 2]; 4] = square(0.15);

/// VPush *(ref)*: height 0.1 m, mass 0.05 kg; friction with the plane is the world's 40/77.
static SHAPES: [ShapeSpec; 2] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 0.15 },
        0.05,
        40.0 / 77.0,
        0.1,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &VPUSH_SQUARE,
        },
        0.05,
        40.0 / 77.0,
        0.1,
    ),
];

/// VPush *(ref)*: positions over the 5 m workspace, angles over pi.
const OBSERVATION: [ObsField; 10] = [
    f("obj_x", Object(X), 5.0, "object x", ""),
    f("obj_y", Object(Y), 5.0, "object y", ""),
    f("obj_yaw", Object(YAW), PI, "object yaw", ""),
    f("tool_x", Tool(X), 5.0, "tool x", ""),
    f("tool_y", Tool(Y), 5.0, "tool y", ""),
    f("tool_yaw", Tool(YAW), PI, "tool yaw", ""),
    f("goal_x", Goal(0), 5.0, "goal x", ""),
    f("goal_y", Goal(1), 5.0, "goal y", ""),
    f("shape", Shape, 1.0, "shape index", ""),
    f("theta", Design(0), PI, "theta", ""),
];

/// VPush: tool velocity in `[-1, 1] x [-1, 1] x [-0.4, 0.4]` *(ref)*.
const ACTIONS: [ActionSpec; 3] = [
    act("vx", "m/s", 1.0, quick(1.0)),
    act("vy", "m/s", 1.0, quick(1.0)),
    act("omega", "rad/s", 0.4, quick(0.4)),
];

/// VPush: the tool's pose on the workspace `[0, 5]^2` *(ref)*, yaw wrapped to `[-pi, pi]`.
const DOFS: [JointSpec; 3] = [
    joint("tool_x", "m", 0.0, 5.0),
    joint("tool_y", "m", 0.0, 5.0),
    joint("tool_yaw", "rad", -PI, PI),
];
