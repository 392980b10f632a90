//! Panda-UPush: a U-shaped tool on a Franka Panda pushes objects to a goal (table, friction).
//! Everything the kernel holds about the task in one place: its spec (timing, disturbance, reward
//! and score weights), its morphology schema, shapes, observation table, actions and actuated
//! degrees of freedom. Numbers and their sources: `docs/tasks.md`.

use core::f64::consts::PI;

use super::action::{ActionSpec, act};
use super::franka::{JOINTS, Q_MAX, Q_MIN, ROTATION_LIMITS, TRANSLATION_LIMITS};
use super::joints::{JointSpec, joint};
use super::morphology::{ParamSpec, param};
use super::observation::Read::*;
use super::observation::{ObsField, f};
use super::shape::{ShapeKind, ShapeSpec, shape, square};
use super::{Contact, Disturbance, DisturbanceKind, FrictionRule, TaskId, TaskSpec, Timing};
use crate::wire::pose::{X, Y, YAW};

/// Start yaw of the tool: its opening faces -y, toward the object and goal (the reference
/// resets put both at lower y than the end effector).
pub const START_YAW: f64 = -core::f64::consts::FRAC_PI_2;

/// Where the reference's resets put the flange, m: x in [0.3, 0.6], y in [0.2, 0.3] *(ref)*.
pub const START_RANGE: [(f64, f64); 2] = [(0.3, 0.6), (0.2, 0.3)];

pub(super) static SPEC: TaskSpec = TaskSpec {
    id: TaskId::PandaUPush,
    name: "panda-upush",
    summary: "a U-shaped tool on a Franka Panda pushes objects to a goal (table, friction)",
    paper_name: "Panda-UPush",
    morphology: &PARAMS,
    shapes: &SHAPES,
    observation: &OBSERVATION,
    actions: &ACTIONS,
    joints: &DOFS,
    disturbance: Disturbance {
        kind: DisturbanceKind::ForceXY,
        train_sigma: 1.8,
        // Once per policy action, for one of the reference's 1/500 s substeps *(ref)*.
        interval: 1.0 / 10.0,
        pulse: 1.0 / 500.0,
        sweep_max_sigma: 3.6,
        sweep_points: 10,
    },
    // PyBullet *(ref)*: table 40/77, tool 0.2, objects 40/77 (in SHAPES); so the object slides
    // on the table with 0.27 and on the tool with 0.10.
    contact: Contact {
        rule: FrictionRule::Product,
        floor: 40.0 / 77.0,
        tool: 0.2,
    },
    // Policy at 10 Hz for 500 actions, 50 s *(ref)*; the training world steps physics at
    // 200 Hz, 20 per action (the reference's panda-gym runs 500 Hz; `docs/tasks.md`); the arm
    // fidelity steps at 1 kHz.
    timing: Timing {
        physics_dt: 1.0 / 200.0,
        steps_per_action: 20,
        horizon_actions: 500,
        period_cycles: 100,
    },
    // The reference's Panda PPO training script (`experiments/run_rl_algo_panda.sh`, which
    // `experiments/train.py` always passes on): caging weight 5, success 100 *(ref)*. The
    // environment's own default caging weight, 100, is never used in training.
    mee_reward_weight: 5.0,
    success_reward: 100.0,
    score_mee_weight: 0.15,
    baseline_score_mee_weight: 0.3,
    design_iterations: 50,
};

/// Panda-UPush: the U tool *(ref)*.
const PARAMS: [ParamSpec; 4] = [
    param(
        "v_angle",
        "rad",
        PI / 6.0,
        5.0 * PI / 6.0,
        "opening angle between the two fingers",
    ),
    param("finger_length", "m", 0.05, 0.12, "length l1 of each finger"),
    param(
        "finger_angle",
        "rad",
        -PI / 3.0,
        PI / 3.0,
        "angle a2 of each distal segment to the tool axis",
    ),
    param(
        "distal_length",
        "m",
        0.0,
        0.08,
        "length l2 of each distal segment",
    ),
];

static UPUSH_SQUARE: [[f64; 2]; 4] = square(0.04);

/// Narrow rectangle 0.12 x 0.06 m: area 7.2e-3 m^2, so at the density of the reference square
/// (0.104 kg / (0.08^2 x 0.064) m^3 = 254 kg/m^3) it weighs 0.117 kg, the reference's ~0.116.
static UPUSH_RECTANGLE: [[f64; 2]; 4] =
    [[0.06, -0.03], [0.06, 0.03], [-0.06, 0.03], [-0.06, -0.03]];

/// Oval: a 12-gon inscribed in the ellipse of semi-axes 0.061 x 0.038 m, area 3ab = 6.95e-3 m^2
/// (0.113 kg at 254 kg/m^3, the reference's ~0.111).
static UPUSH_OVAL: [[f64; 2]; 12] = [
    [0.061, 0.0],
    [0.052828, 0.019],
    [0.0305, 0.032909],
    [0.0, 0.038],
    [-0.0305, 0.032909],
    [-0.052828, 0.019],
    [-0.061, 0.0],
    [-0.052828, -0.019],
    [-0.0305, -0.032909],
    [0.0, -0.038],
    [0.0305, -0.032909],
    [0.052828, -0.019],
];

/// Irregular convex pentagon, area 5.17e-3 m^2 (0.084 kg at 254 kg/m^3, the reference's ~0.084).
static UPUSH_IRREGULAR: [[f64; 2]; 5] = [
    [0.0472, 0.0],
    [0.0189, 0.0425],
    [-0.0378, 0.033],
    [-0.0425, -0.0189],
    [0.0094, -0.0425],
];

/// Panda-UPush *(ref)*: prisms 0.064 m high on a table of friction 40/77.
static SHAPES: [ShapeSpec; 5] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 0.04 },
        0.079,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &UPUSH_SQUARE,
        },
        0.104,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "rectangle",
        ShapeKind::Polygon {
            vertices: &UPUSH_RECTANGLE,
        },
        0.116,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "oval",
        ShapeKind::Polygon {
            vertices: &UPUSH_OVAL,
        },
        0.111,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "irregular",
        ShapeKind::Polygon {
            vertices: &UPUSH_IRREGULAR,
        },
        0.084,
        40.0 / 77.0,
        0.064,
    ),
];

/// Panda-UPush *(ref)*, unscaled, plus the object and the goal in the tool frame (ours).
const OBSERVATION: [ObsField; 18] = [
    f("ee_x", Tool(X), 1.0, "end-effector x", "m"),
    f("ee_y", Tool(Y), 1.0, "end-effector y", "m"),
    f("ee_yaw", Tool(YAW), 1.0, "end-effector yaw", "rad"),
    f("v_angle", Design(0), 1.0, "morphology v_angle", "rad"),
    f(
        "finger_length",
        Design(1),
        1.0,
        "morphology finger_length",
        "m",
    ),
    f(
        "finger_angle",
        Design(2),
        1.0,
        "morphology finger_angle",
        "rad",
    ),
    f(
        "distal_length",
        Design(3),
        1.0,
        "morphology distal_length",
        "m",
    ),
    f("obj_yaw", Object(YAW), 1.0, "object yaw", "rad"),
    f("shape", Shape, 1.0, "shape index", ""),
    f(
        "obj_radius",
        ShapeRadius,
        1.0,
        "object bounding radius",
        "m",
    ),
    f("goal_x", Goal(0), 1.0, "goal x", "m"),
    f("goal_y", Goal(1), 1.0, "goal y", "m"),
    f("obj_x", Object(X), 1.0, "object x", "m"),
    f("obj_y", Object(Y), 1.0, "object y", "m"),
    f(
        "obj_rel_x",
        ObjectInTool(0),
        1.0,
        "object x in the tool frame",
        "m",
    ),
    f(
        "obj_rel_y",
        ObjectInTool(1),
        1.0,
        "object y in the tool frame",
        "m",
    ),
    f(
        "goal_rel_x",
        GoalInTool(0),
        1.0,
        "goal x in the tool frame",
        "m",
    ),
    f(
        "goal_rel_y",
        GoalInTool(1),
        1.0,
        "goal y in the tool frame",
        "m",
    ),
];

/// Panda-UPush: end-effector planar twist up to (0.1 m/s, 0.1 m/s, 0.5 rad/s), the reference's
/// largest step (0.01 m, 0.01 m, 0.05 rad) per 0.1 s action *(ref)* as a velocity, under
/// Franka's Cartesian acceleration and jerk limits.
const ACTIONS: [ActionSpec; 3] = [
    act("vx", "m/s", 0.1, TRANSLATION_LIMITS),
    act("vy", "m/s", 0.1, TRANSLATION_LIMITS),
    act("omega_z", "rad/s", 0.5, ROTATION_LIMITS),
];

const fn panda() -> [JointSpec; JOINTS] {
    const NAMES: [&str; JOINTS] = ["q1", "q2", "q3", "q4", "q5", "q6", "q7"];
    let mut out = [joint("", "rad", 0.0, 0.0); JOINTS];
    let mut i = 0;
    while i < JOINTS {
        out[i] = joint(NAMES[i], "rad", Q_MIN[i], Q_MAX[i]);
        i += 1;
    }
    out
}

/// Panda-UPush: the Panda's seven joints.
const DOFS: [JointSpec; JOINTS] = panda();
