//! Escape problems: a task's scene state as `shared::mee` reads it, and the 2-D U-cage
//! benchmark.

use firmware_sim::scene::geometry::CageGeometry;
use parry3d::math::{Pose, Vector};
use parry3d::shape::SharedShape;
use shared::task::geometry::{Basket, ScoopTip, UTool, VTool};
use shared::task::observation::{scoop_relative, to_frame};
use shared::task::{GRAVITY, Morphology, ShapeId, ShapeKind, TaskId};
use shared::wire::RobotState;

use super::{Energy, Goal, MeeError, Problem};

/// The escape problem of the object in `state` against the tool of `morphology`, in the same
/// coordinates as [`shared::mee::min_escape_energy`] and with the same mass and friction, so
/// that the two differ only in how they find the escape. The goal region is the polygon that
/// `shared::mee` calls "inside" (Catch's basket, the V's triangle, the U's outline, the scoop
/// tips' cup).
pub fn from_state(
    morphology: &Morphology,
    shape: ShapeId,
    state: &RobotState,
) -> Result<Problem, MeeError> {
    let task = morphology.task();
    let spec = task.spec();
    let Some(s) = spec.shape(shape) else {
        return Err(MeeError::Scene(firmware_sim::SceneError::UnknownShape {
            task,
            shape: shape.0,
            count: spec.shapes.len(),
        }));
    };
    let d = morphology.values();
    let (o, t) = (&state.object_pose, &state.tool_pose);
    let weight = s.mass * GRAVITY;
    let friction = Energy::Friction {
        force: shared::mee::sliding_weight(task, s),
        lever: s.kind.mean_radius(),
    };
    let planar = |yaw_rel: f64| {
        let rel = to_frame([o[0], o[1]], [t[0], t[1]], t[5]);
        [rel[0], rel[1], yaw_rel]
    };
    let (start, energy, region, gripper) = match task {
        TaskId::Catch => (
            [o[0] - t[0], o[1] - t[1], o[5]],
            Energy::Gravity {
                weight,
                up: [0.0, 1.0],
            },
            Basket::from_values(d).polygon().to_vec(),
            [0.0; 2],
        ),
        TaskId::VPush => (
            planar(o[5] - t[5]),
            friction,
            VTool::from_values(d).triangle().to_vec(),
            [0.0; 2],
        ),
        TaskId::PandaUPush => {
            let [apex, knee, tip] = UTool::from_values(d).upper_polyline();
            (
                planar(o[5] - t[5]),
                friction,
                vec![apex, [knee[0], -knee[1]], [tip[0], -tip[1]], tip, knee],
                [0.0; 2],
            )
        }
        TaskId::Scoop => {
            let (opening, flex) = (state.joints[2], state.joints[3]);
            let rel = scoop_relative(state);
            let pitch = t[4];
            let right = ScoopTip::from_values(d).polyline(opening, flex);
            let mut cup: Vec<[f64; 2]> = right.to_vec();
            cup.extend(right.iter().rev().map(|p| [-p[0], p[1]]));
            (
                [rel[0], rel[1], o[4] - t[4]],
                // World up seen in the pitched gripper frame.
                Energy::Gravity {
                    weight,
                    up: [-pitch.sin(), pitch.cos()],
                },
                cup,
                [opening, flex],
            )
        }
    };
    let cage = CageGeometry::new(morphology, shape, gripper)?;
    Problem::new(cage, start, energy, Goal::Outside(region), s.kind)
}

/// The analytic MEE of [`u_cage_benchmark`]: the disk's centre rises from 0.5 to 2.1, the wall
/// tops plus its radius (height units, m g = 1).
pub const UCAGE_ANALYTIC: f64 = 1.6;

/// The 2-D U-cage escape problem of the BIT* comparison: a disk of radius 0.1 at (0, 0.5) in a
/// U (bottom slab x in [-1.2, 1.2], y in [-0.2, 0]; walls |x| in [1.0, 1.2] up to y = 2.0) under
/// gravity (m g = 1, so energy is height), goal (2.5, 0.5).
pub fn u_cage_benchmark() -> Problem {
    let slab = |x0: f32, x1: f32, y0: f32, y1: f32| {
        (
            Pose::from_translation(Vector::new((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0)),
            SharedShape::cuboid((x1 - x0) / 2.0, (y1 - y0) / 2.0, 1.0),
        )
    };
    let tool = vec![
        slab(-1.2, 1.2, -0.2, 0.0),
        slab(1.0, 1.2, 0.0, 2.0),
        slab(-1.2, -1.0, 0.0, 2.0),
    ];
    let radius = 0.1;
    let cage = CageGeometry::planar(tool, SharedShape::ball(radius as f32));
    Problem::new(
        cage,
        [0.0, 0.5, 0.0],
        Energy::Gravity {
            weight: 1.0,
            up: [0.0, 1.0],
        },
        Goal::Near {
            at: [2.5, 0.5],
            radius: 0.05,
        },
        ShapeKind::Disk { radius },
    )
    .expect("the benchmark's numbers are finite")
}
