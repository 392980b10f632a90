//! Catch: a basket catches a falling object (planar, gravity). Everything the kernel holds about
//! the task in one place: its spec (timing, disturbance, reward and score weights), its morphology
//! schema, shapes, observation table, actions and actuated degrees of freedom. Numbers and their
//! sources: `docs/tasks.md`.

use core::f64::consts::PI;

use super::action::{ActionSpec, act, quick};
use super::joints::{JointSpec, joint};
use super::morphology::{ParamSpec, param};
use super::observation::Read::*;
use super::observation::{ObsField, f};
use super::shape::{ShapeKind, ShapeSpec, shape, square};
use super::{Contact, Disturbance, DisturbanceKind, FrictionRule, TaskId, TaskSpec, Timing};
use crate::wire::pose::{X, Y};

pub(super) static SPEC: TaskSpec = TaskSpec {
    id: TaskId::Catch,
    name: "catch",
    summary: "a basket catches a falling object (planar, gravity)",
    paper_name: "Catch",
    morphology: &PARAMS,
    shapes: &SHAPES,
    observation: &OBSERVATION,
    actions: &ACTIONS,
    joints: &DOFS,
    disturbance: Disturbance {
        kind: DisturbanceKind::VelocityKickX,
        train_sigma: 0.5,
        interval: 1.0 / 60.0,
        pulse: 0.0,
        sweep_max_sigma: 0.9,
        sweep_points: 10,
    },
    // Box2D *(ref)*: plates (table and basket) 0.6; the objects' own 1 is in SHAPES.
    contact: Contact {
        rule: FrictionRule::GeometricMean,
        floor: 0.6,
        tool: 0.6,
    },
    timing: Timing {
        physics_dt: 1.0 / 60.0,
        steps_per_action: 1,
        horizon_actions: 700,
        period_cycles: 17,
    },
    mee_reward_weight: 0.25,
    success_reward: 100.0,
    score_mee_weight: 0.1,
    baseline_score_mee_weight: 0.1,
    design_iterations: 50,
};

/// Catch: the basket of three plates *(ref)*.
const PARAMS: [ParamSpec; 5] = [
    param("d0", "u", 5.0, 10.0, "length of the bottom plate"),
    param("d1", "u", 5.0, 10.0, "length of the right wall"),
    param("d2", "u", 5.0, 10.0, "length of the left wall"),
    param("alpha0", "rad", PI / 2.0, PI, "angle of the right wall"),
    param("alpha1", "rad", PI / 2.0, PI, "angle of the left wall"),
];

static CATCH_SQUARE: [[f64; 2]; 4] = square(3.0);

/// Catch *(ref)*: density 0.01, friction 1; masses are density times area.
static SHAPES: [ShapeSpec; 2] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 3.0 },
        0.01 * core::f64::consts::PI * 9.0,
        1.0,
        0.0,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &CATCH_SQUARE,
        },
        0.01 * 36.0,
        1.0,
        0.0,
    ),
];

/// Catch *(ref)*: positions over the world's size, velocities over 50, the design over its
/// largest values.
const OBSERVATION: [ObsField; 12] = [
    f("obj_x", Object(X), 40.0, "object x", ""),
    f("obj_y", Object(Y), 60.0, "object y", ""),
    f("basket_x", Tool(X), 40.0, "basket x", ""),
    f("basket_y", Tool(Y), 60.0, "basket y", ""),
    f("obj_vx", ObjectVelocity(0), 50.0, "object vx", ""),
    f("obj_vy", ObjectVelocity(1), 50.0, "object vy", ""),
    f("shape", Shape, 1.0, "shape index", ""),
    f("d0", Design(0), 10.0, "d0", ""),
    f("d1", Design(1), 10.0, "d1", ""),
    f("d2", Design(2), 10.0, "d2", ""),
    f("alpha0", Design(3), PI, "alpha0", ""),
    f("alpha1", Design(4), PI, "alpha1", ""),
];

/// Catch: basket horizontal velocity, scaled by 20 *(ref)*.
const ACTIONS: [ActionSpec; 1] = [act("vx", "u/s", 20.0, quick(20.0))];

/// Catch: the basket's x, inside the world's bounds *(ref)*.
const DOFS: [JointSpec; 1] = [joint("basket_x", "u", -40.0, 40.0)];
