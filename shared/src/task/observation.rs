//! Observation layouts: how the policy's input vector is built from a [`RobotState`], the
//! design (morphology) and the object's shape. The layouts of Catch and VPush are the reference's
//! entry for entry; Panda-UPush adds the object and goal relative to the tool (`docs/tasks.md`);
//! Scoop's is this project's (the reference has none for it).
//!
//! The policy is universal: every observation carries the morphology and the shape.

use core::f64::consts::PI;

use libm::{cos, sin};

use super::geometry::ScoopTip;
use super::{MAX_MORPHOLOGY, Morphology, ShapeId, ShapeKind, TaskId};
use crate::wire::RobotState;

/// Where an observation entry's value is read from, before its scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Read {
    /// A coordinate of the object's pose ([`crate::wire::pose`] index).
    Object(usize),
    /// A coordinate of the object's twist (vx, vy, vz, wx, wy, wz).
    ObjectVelocity(usize),
    /// A coordinate of the tool's pose ([`crate::wire::pose`] index).
    Tool(usize),
    /// A coordinate of the goal (x, y, z).
    Goal(usize),
    /// An actuated degree of freedom (`RobotState::joints`).
    Joint(usize),
    /// Design (morphology) parameter `i`, in schema order.
    Design(usize),
    /// The shape's index in the task's set.
    Shape,
    /// The shape's bounding radius, m.
    ShapeRadius,
    /// Scoop: the cube's half side, m.
    CubeHalf,
    /// The object's position in the tool's planar frame, x (0) or y (1), m.
    ObjectInTool(usize),
    /// The goal's position in the tool's planar frame, x (0) or y (1), m.
    GoalInTool(usize),
    /// Scoop: the cube's centre in the gripper frame, across (0) or up (1), m.
    CubeInGripper(usize),
    /// Scoop: the cube's pitch relative to the wrist's, rad.
    CubePitchInGripper,
    /// Scoop: the fingertip's length, m.
    TipLength,
    /// Scoop: the fingertip's curvature, 1/m.
    TipCurvature,
}

/// One observation entry: its name, what it reads, and the scale it is divided by. The
/// description (`Display`) and [`observe`] both come from these fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsField {
    /// Short name.
    pub name: &'static str,
    /// Where the value comes from.
    pub read: Read,
    /// The entry is the value divided by this (1: the value itself).
    pub scale: f64,
    /// What the value is, in words.
    pub what: &'static str,
    /// The value's unit before scaling ("" for world units or an index).
    pub unit: &'static str,
}

impl core::fmt::Display for ObsField {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.what)?;
        if self.scale == PI {
            f.write_str(" / pi")
        } else if self.scale != 1.0 {
            write!(f, " / {}", self.scale)?;
            if !self.unit.is_empty() {
                write!(f, " {}", self.unit)?;
            }
            Ok(())
        } else if !self.unit.is_empty() {
            write!(f, ", {}", self.unit)
        } else {
            Ok(())
        }
    }
}

pub(super) const fn f(
    name: &'static str,
    read: Read,
    scale: f64,
    what: &'static str,
    unit: &'static str,
) -> ObsField {
    ObsField {
        name,
        read,
        scale,
        what,
        unit,
    }
}

use Read::*;

/// Why an observation could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserveError {
    /// The shape index is not one of the task's shapes.
    UnknownShape {
        /// The index given.
        shape: u8,
        /// Shapes the task has.
        count: usize,
    },
    /// The output buffer is shorter than the task's observation.
    BufferTooShort {
        /// Needed length.
        needed: usize,
    },
}

impl core::fmt::Display for ObserveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            ObserveError::UnknownShape { shape, count } => {
                write!(
                    f,
                    "shape index {shape} is not one of the task's {count} shapes"
                )
            }
            ObserveError::BufferTooShort { needed } => {
                write!(f, "observation buffer too short: {needed} entries needed")
            }
        }
    }
}

impl core::error::Error for ObserveError {}

/// `(x, y)` of `p` in the planar frame at `origin` turned by `yaw`.
pub fn to_frame(p: [f64; 2], origin: [f64; 2], yaw: f64) -> [f64; 2] {
    let (dx, dy) = (p[0] - origin[0], p[1] - origin[1]);
    let (c, s) = (cos(yaw), sin(yaw));
    [c * dx + s * dy, -s * dx + c * dy]
}

/// Writes the observation of `morphology`'s task into `out` and returns its length.
pub fn observe(
    morphology: &Morphology,
    shape: ShapeId,
    state: &RobotState,
    out: &mut [f32],
) -> Result<usize, ObserveError> {
    let spec = morphology.task().spec();
    let shape_spec = spec.shape(shape).ok_or(ObserveError::UnknownShape {
        shape: shape.0,
        count: spec.shapes.len(),
    })?;
    let n = spec.observation.len();
    if out.len() < n {
        return Err(ObserveError::BufferTooShort { needed: n });
    }
    let kind = shape_spec.kind;
    for (dst, field) in out.iter_mut().zip(spec.observation) {
        *dst = (read(field.read, morphology.values(), shape, kind, state) / field.scale) as f32;
    }
    Ok(n)
}

/// The range `[low, high]` of observation entry `field` of `task` over every design within the
/// schema's bounds and every shape of the set, as [`observe`] writes it (rounded to f32, so an
/// entry at a bound lies within it); `None` for an entry that reads the scene's state, which
/// nothing bounds.
pub fn static_range(task: TaskId, field: &ObsField) -> Option<(f32, f32)> {
    match field.read {
        Object(_) | ObjectVelocity(_) | Tool(_) | Goal(_) | Joint(_) | ObjectInTool(_)
        | GoalInTool(_) | CubeInGripper(_) | CubePitchInGripper => return None,
        Design(_) | Shape | ShapeRadius | CubeHalf | TipLength | TipCurvature => {}
    }
    let spec = task.spec();
    let n = spec.morphology.len();
    let (mut lower, mut upper) = ([0.0; MAX_MORPHOLOGY], [0.0; MAX_MORPHOLOGY]);
    for (i, p) in spec.morphology.iter().enumerate() {
        (lower[i], upper[i]) = (p.lower, p.upper);
    }
    let state = RobotState::ZERO;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    // Every entry that depends on the design is one of its values, so the bounds' corners
    // bound it.
    for design in [&lower[..n], &upper[..n]] {
        for (k, shape) in spec.shapes.iter().enumerate() {
            let v = (read(field.read, design, ShapeId(k as u8), shape.kind, &state) / field.scale)
                as f32;
            (lo, hi) = (lo.min(v), hi.max(v));
        }
    }
    Some((lo, hi))
}

/// The value `what` reads from the state, the design's values and the shape, before its scale.
fn read(what: Read, design: &[f64], shape: ShapeId, kind: ShapeKind, s: &RobotState) -> f64 {
    let tool_frame = |p: [f64; 2]| to_frame(p, s.tool_xy(), s.tool_yaw());
    match what {
        Object(i) => s.object_pose[i],
        ObjectVelocity(i) => s.object_twist[i],
        Tool(i) => s.tool_pose[i],
        Goal(i) => s.goal[i],
        Joint(i) => s.joints[i],
        Design(i) => design[i],
        Shape => shape.0 as f64,
        ShapeRadius => kind.bounding_radius(),
        CubeHalf => match kind {
            ShapeKind::Cube { half } => half,
            _ => kind.bounding_radius(),
        },
        ObjectInTool(i) => tool_frame(s.object_xy())[i],
        GoalInTool(i) => tool_frame(s.goal_xy())[i],
        CubeInGripper(i) => scoop_relative(s)[i],
        CubePitchInGripper => s.object_pitch() - s.tool_pitch(),
        TipLength => ScoopTip::from_values(design).length,
        TipCurvature => ScoopTip::from_values(design).curvature,
    }
}

/// Scoop: the cube's centre in the gripper frame (x across, z up, turned by the wrist pitch
/// about y), m.
pub fn scoop_relative(state: &RobotState) -> [f64; 2] {
    let (o, t) = (&state.object_pose, &state.tool_pose);
    // Pitch turns x toward -z (right-handed about y); the inverse rotation maps world to gripper.
    let (dx, dz) = (o[0] - t[0], o[2] - t[2]);
    let (c, s) = (cos(t[4]), sin(t[4]));
    [c * dx - s * dz, s * dx + c * dz]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;
    use std::string::ToString;

    #[test]
    fn catch_observation_is_the_reference_layout() {
        let m = Morphology::new(TaskId::Catch, &[5.0, 6.0, 7.0, PI / 2.0, PI]).unwrap();
        let mut s = RobotState::ZERO;
        s.object_pose[0] = -30.0;
        s.object_pose[1] = 50.0;
        s.tool_pose[0] = 25.0;
        s.tool_pose[1] = 5.0;
        s.object_twist[0] = 10.0;
        let mut out = [0.0f32; 32];
        let n = observe(&m, ShapeId(1), &s, &mut out).unwrap();
        assert_eq!(n, 12);
        let want = [
            -0.75,
            50.0 / 60.0,
            0.625,
            5.0 / 60.0,
            0.2,
            0.0,
            1.0,
            0.5,
            0.6,
            0.7,
            0.5,
            1.0,
        ];
        for (a, b) in out[..n].iter().zip(want) {
            assert!((a - b as f32).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn upush_relative_entries_are_in_the_tool_frame() {
        let m = Morphology::midpoint(TaskId::PandaUPush);
        let mut s = RobotState::ZERO;
        s.tool_pose[0] = 0.4;
        s.tool_pose[1] = 0.2;
        s.tool_pose[5] = PI / 2.0;
        s.object_pose[0] = 0.4;
        s.object_pose[1] = 0.3;
        let mut out = [0.0f32; 18];
        observe(&m, ShapeId(0), &s, &mut out).unwrap();
        // The object is 0.1 m along world +y, which is the tool's +x after a quarter turn.
        assert!((out[14] - 0.1).abs() < 1e-6 && out[15].abs() < 1e-6);
        assert!((out[9] - 0.04).abs() < 1e-7);
    }

    #[test]
    fn descriptions_come_from_the_table() {
        let spec = TaskId::Catch.spec();
        assert_eq!(spec.observation[0].to_string(), "object x / 40");
        assert_eq!(spec.observation[10].to_string(), "alpha0 / pi");
        assert_eq!(spec.observation[6].to_string(), "shape index");
        let spec = TaskId::PandaUPush.spec();
        assert_eq!(spec.observation[0].to_string(), "end-effector x, m");
        let spec = TaskId::Scoop.spec();
        assert_eq!(
            spec.observation[0].to_string(),
            "gripper height above the table / 0.1 m"
        );
    }

    #[test]
    fn every_entry_is_its_read_value_over_its_scale() {
        // A state whose every field differs, so a wrong source or scale shows.
        let mut s = RobotState::ZERO;
        for (k, v) in s.object_pose.iter_mut().enumerate() {
            *v = 0.11 + 0.01 * k as f64;
        }
        for (k, v) in s.tool_pose.iter_mut().enumerate() {
            *v = 0.21 + 0.01 * k as f64;
        }
        for (k, v) in s.object_twist.iter_mut().enumerate() {
            *v = 0.31 + 0.01 * k as f64;
        }
        s.goal = [0.41, 0.42, 0.43];
        for (k, v) in s.joints.iter_mut().enumerate() {
            *v = 0.51 + 0.01 * k as f64;
        }
        for task in TaskId::ALL {
            let m = Morphology::midpoint(task);
            let mut out = [0.0f32; 32];
            let n = observe(&m, ShapeId(0), &s, &mut out).unwrap();
            let spec = task.spec();
            assert_eq!(n, spec.observation.len());
            for (k, field) in spec.observation.iter().enumerate() {
                let want = match field.read {
                    Object(i) => s.object_pose[i],
                    ObjectVelocity(i) => s.object_twist[i],
                    Tool(i) => s.tool_pose[i],
                    Goal(i) => s.goal[i],
                    Joint(i) => s.joints[i],
                    Design(i) => m.values()[i],
                    Shape => 0.0,
                    _ => continue,
                };
                assert_eq!(out[k], (want / field.scale) as f32, "{task} {}", field.name);
            }
        }
    }

    #[test]
    fn design_and_shape_entries_lie_in_their_static_ranges_and_state_entries_have_none() {
        for task in TaskId::ALL {
            let spec = task.spec();
            let mut s = RobotState::ZERO;
            s.object_pose = [0.3, -0.2, 0.1, 0.0, 0.2, 1.0];
            for (k, _) in spec.shapes.iter().enumerate() {
                let m = Morphology::midpoint(task);
                let mut out = [0.0f32; 32];
                observe(&m, ShapeId(k as u8), &s, &mut out).unwrap();
                for (j, field) in spec.observation.iter().enumerate() {
                    match (static_range(task, field), field.read) {
                        (Some((lo, hi)), _) => assert!(
                            lo <= out[j] && out[j] <= hi,
                            "{task} {}: {} outside [{lo}, {hi}]",
                            field.name,
                            out[j]
                        ),
                        (None, Design(_) | Shape | TipLength | TipCurvature) => {
                            panic!("{task} {}: a design entry has no range", field.name)
                        }
                        (None, _) => {}
                    }
                    if let Design(i) = field.read {
                        let p = &spec.morphology[i];
                        let want = (
                            (p.lower / field.scale) as f32,
                            (p.upper / field.scale) as f32,
                        );
                        assert_eq!(static_range(task, field), Some(want), "{task}");
                    }
                }
            }
        }
    }

    #[test]
    fn bad_shape_and_short_buffer_are_errors() {
        let m = Morphology::midpoint(TaskId::VPush);
        let mut out = [0.0f32; 10];
        assert_eq!(
            observe(&m, ShapeId(2), &RobotState::ZERO, &mut out),
            Err(ObserveError::UnknownShape { shape: 2, count: 2 })
        );
        assert_eq!(
            observe(&m, ShapeId(0), &RobotState::ZERO, &mut out[..9]),
            Err(ObserveError::BufferTooShort { needed: 10 })
        );
    }
}
