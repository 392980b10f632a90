//! The cage as parry shapes: the tool's solid parts in the tool's frame, the object's shape, and
//! the map from the object's planar configuration (the coordinates `shared::mee` reads) to its
//! 3-D pose in that frame. The scene builders make their colliders with the same part functions,
//! so what `codesign`'s reference MEE checks collisions against is the simulator's geometry.

use rapier3d::prelude::*;
use shared::task::geometry::{Basket, ScoopTip, U_TIP_HEIGHT, UTool, VTool};
use shared::task::{Morphology, ShapeId, TaskId};

use super::SceneError;

/// How a planar configuration `(u, v, angle)` sits in the tool's 3-D frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Plane {
    /// `(u, v)` are the tool frame's `(x, y)` at height `z`; `angle` turns about z.
    Xy { z: f32 },
    /// `(u, v)` are the gripper frame's `(x, z)`; `angle` turns about y (Scoop).
    Xz,
}

/// One task's cage at one design (and, for Scoop, one gripper opening and flex).
#[derive(Clone)]
pub struct CageGeometry {
    /// The tool's parts, each with its pose in the tool frame.
    pub tool: Vec<(Pose, SharedShape)>,
    /// The object's shape and its pose in the object's frame.
    pub object: (Pose, SharedShape),
    plane: Plane,
}

impl core::fmt::Debug for CageGeometry {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CageGeometry")
            .field("tool_parts", &self.tool.len())
            .field("plane", &self.plane)
            .finish()
    }
}

impl CageGeometry {
    /// The cage of `morphology` around object `shape`. `gripper` is Scoop's `[opening, flex]`
    /// (the tool's shape depends on them); the other tasks ignore it.
    pub fn new(
        morphology: &Morphology,
        shape: ShapeId,
        gripper: [f64; 2],
    ) -> Result<CageGeometry, SceneError> {
        let task = morphology.task();
        let spec = task.spec();
        let Some(s) = spec.shape(shape) else {
            return Err(SceneError::UnknownShape {
                task,
                shape: shape.0,
                count: spec.shapes.len(),
            });
        };
        let d = morphology.values();
        let h = (s.height / 2.0) as f32;
        let g = match task {
            TaskId::Catch => CageGeometry {
                tool: super::catch::basket_parts(&Basket::from_values(d)),
                object: (Pose::IDENTITY, super::catch::object_shape(s.kind)),
                plane: Plane::Xy { z: 0.0 },
            },
            TaskId::VPush => CageGeometry {
                tool: super::vpush::fingers(&VTool::from_values(d)),
                object: super::standing_object(s, h),
                plane: Plane::Xy {
                    z: h - super::vpush::TOOL_Z as f32,
                },
            },
            TaskId::PandaUPush => CageGeometry {
                tool: super::upush::plates(&UTool::from_values(d)),
                object: super::standing_object(s, h),
                plane: Plane::Xy {
                    z: h - U_TIP_HEIGHT as f32,
                },
            },
            TaskId::Scoop => {
                let [opening, flex] = gripper;
                let poses = super::scoop::part_poses([0.0, 0.0, opening, flex]);
                let (right, left) = super::scoop::tip_parts(&ScoopTip::from_values(d));
                let finger = super::scoop::finger_part();
                let mut tool = vec![(poses[0] * finger.0, finger.1.clone())];
                tool.push((poses[1] * finger.0, finger.1));
                tool.extend(right.into_iter().map(|(p, s)| (poses[2] * p, s)));
                tool.extend(left.into_iter().map(|(p, s)| (poses[3] * p, s)));
                let half = super::scoop::cube_half(s.kind) as f32;
                CageGeometry {
                    tool,
                    object: (Pose::IDENTITY, SharedShape::cuboid(half, half, half)),
                    plane: Plane::Xz,
                }
            }
        };
        Ok(g)
    }

    /// A planar cage of any parts (the tool frame's (x, y) plane at z = 0): for test problems
    /// that are not one of the tasks.
    pub fn planar(tool: Vec<(Pose, SharedShape)>, object: SharedShape) -> CageGeometry {
        CageGeometry {
            tool,
            object: (Pose::IDENTITY, object),
            plane: Plane::Xy { z: 0.0 },
        }
    }

    /// The 3-D point of the planar point `p` in the tool frame, at the object's plane.
    pub fn point(&self, p: [f64; 2]) -> Vector {
        self.object_pose([p[0], p[1], 0.0]).translation
    }

    /// The pose, in the tool frame, of the object's frame at planar configuration
    /// `[u, v, angle]`.
    pub fn object_pose(&self, q: [f64; 3]) -> Pose {
        let [u, v, a] = q.map(|x| x as f32);
        match self.plane {
            Plane::Xy { z } => Pose::new(Vector::new(u, v, z), Vector::new(0.0, 0.0, a)),
            Plane::Xz => Pose::new(Vector::new(u, 0.0, v), Vector::new(0.0, a, 0.0)),
        }
    }

    /// The counter-clockwise turn, in the `(u, v)` plane, of the object's outline at
    /// configuration angle `angle`: the angle itself where it turns about z, its negative in
    /// Scoop's gripper plane, where a turn about y takes x toward -z.
    pub fn planar_turn(&self, angle: f64) -> f64 {
        match self.plane {
            Plane::Xy { .. } => angle,
            Plane::Xz => -angle,
        }
    }

    /// The object's shape posed at `q`: its pose in the tool frame and the shape.
    pub fn object_at(&self, q: [f64; 3]) -> (Pose, &SharedShape) {
        (self.object_pose(q) * self.object.0, &self.object.1)
    }
}
