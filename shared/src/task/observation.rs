//! Observation layouts: how the policy's input vector is built from a [`RobotState`], the
//! design (morphology) and the object's shape. The layouts of Catch and VPush are the reference's
//! entry for entry; Panda-UPush adds the object and goal relative to the tool (`docs/tasks.md`);
//! Scoop's is this project's (the reference has none for it).
//!
//! The policy is universal: every observation carries the morphology and the shape.

use core::f64::consts::PI;

use libm::{cos, sin};

use super::geometry::ScoopTip;
use super::{Morphology, ShapeId, TaskId};
use crate::wire::RobotState;

/// One observation entry (name and meaning, for reports and `inspect`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsField {
    /// Short name.
    pub name: &'static str,
    /// What it is, with its scaling.
    pub doc: &'static str,
}

const fn f(name: &'static str, doc: &'static str) -> ObsField {
    ObsField { name, doc }
}

pub(super) const CATCH: [ObsField; 12] = [
    f("obj_x", "object x / 40"),
    f("obj_y", "object y / 60"),
    f("basket_x", "basket x / 40"),
    f("basket_y", "basket y / 60"),
    f("obj_vx", "object vx / 50"),
    f("obj_vy", "object vy / 50"),
    f("shape", "shape index"),
    f("d0", "d0 / 10"),
    f("d1", "d1 / 10"),
    f("d2", "d2 / 10"),
    f("alpha0", "alpha0 / pi"),
    f("alpha1", "alpha1 / pi"),
];

pub(super) const VPUSH: [ObsField; 10] = [
    f("obj_x", "object x / 5"),
    f("obj_y", "object y / 5"),
    f("obj_yaw", "object yaw / pi"),
    f("tool_x", "tool x / 5"),
    f("tool_y", "tool y / 5"),
    f("tool_yaw", "tool yaw / pi"),
    f("goal_x", "goal x / 5"),
    f("goal_y", "goal y / 5"),
    f("shape", "shape index"),
    f("theta", "theta / pi"),
];

pub(super) const PANDA_UPUSH: [ObsField; 18] = [
    f("ee_x", "end-effector x, m"),
    f("ee_y", "end-effector y, m"),
    f("ee_yaw", "end-effector yaw, rad"),
    f("v_angle", "morphology v_angle, rad"),
    f("finger_length", "morphology finger_length, m"),
    f("finger_angle", "morphology finger_angle, rad"),
    f("distal_length", "morphology distal_length, m"),
    f("obj_yaw", "object yaw, rad"),
    f("shape", "shape index"),
    f("obj_radius", "object bounding radius, m"),
    f("goal_x", "goal x, m"),
    f("goal_y", "goal y, m"),
    f("obj_x", "object x, m"),
    f("obj_y", "object y, m"),
    f("obj_rel_x", "object x in the tool frame, m"),
    f("obj_rel_y", "object y in the tool frame, m"),
    f("goal_rel_x", "goal x in the tool frame, m"),
    f("goal_rel_y", "goal y in the tool frame, m"),
];

pub(super) const SCOOP: [ObsField; 12] = [
    f("lift_z", "gripper height above the table / 0.1 m"),
    f("pitch", "wrist pitch / pi"),
    f("opening", "finger opening / 0.1 m"),
    f("flex", "tip flex / pi"),
    f("cube_rel_x", "cube x in the gripper frame / 0.1 m"),
    f("cube_rel_z", "cube z in the gripper frame / 0.1 m"),
    f("cube_rel_pitch", "cube pitch relative to the gripper / pi"),
    f("cube_vx", "cube vx, m/s"),
    f("cube_vz", "cube vz, m/s"),
    f("tip_length", "tip length / 0.06 m"),
    f("tip_curvature", "tip curvature / 50 per m"),
    f("cube_half", "cube half side / 0.02 m"),
];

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
    let d = morphology.values();
    let (o, t, g) = (&state.object_pose, &state.tool_pose, &state.goal);
    let sh = shape.0 as f64;
    let mut tmp = [0.0f64; 18];
    match morphology.task() {
        TaskId::Catch => {
            let v = &state.object_twist;
            tmp[..12].copy_from_slice(&[
                o[0] / 40.0,
                o[1] / 60.0,
                t[0] / 40.0,
                t[1] / 60.0,
                v[0] / 50.0,
                v[1] / 50.0,
                sh,
                d[0] / 10.0,
                d[1] / 10.0,
                d[2] / 10.0,
                d[3] / PI,
                d[4] / PI,
            ]);
        }
        TaskId::VPush => {
            tmp[..10].copy_from_slice(&[
                o[0] / 5.0,
                o[1] / 5.0,
                o[5] / PI,
                t[0] / 5.0,
                t[1] / 5.0,
                t[5] / PI,
                g[0] / 5.0,
                g[1] / 5.0,
                sh,
                d[0] / PI,
            ]);
        }
        TaskId::PandaUPush => {
            let obj_rel = to_frame([o[0], o[1]], [t[0], t[1]], t[5]);
            let goal_rel = to_frame([g[0], g[1]], [t[0], t[1]], t[5]);
            tmp.copy_from_slice(&[
                t[0],
                t[1],
                t[5],
                d[0],
                d[1],
                d[2],
                d[3],
                o[5],
                sh,
                shape_spec.kind.bounding_radius(),
                g[0],
                g[1],
                o[0],
                o[1],
                obj_rel[0],
                obj_rel[1],
                goal_rel[0],
                goal_rel[1],
            ]);
        }
        TaskId::Scoop => {
            let j = &state.joints;
            let pitch = t[4];
            let rel = scoop_relative(state);
            let half = match shape_spec.kind {
                super::ShapeKind::Cube { half } => half,
                _ => shape_spec.kind.bounding_radius(),
            };
            let tip = ScoopTip::from_values(d);
            tmp[..12].copy_from_slice(&[
                t[2] / 0.1,
                pitch / PI,
                j[2] / 0.1,
                j[3] / PI,
                rel[0] / 0.1,
                rel[1] / 0.1,
                (o[4] - pitch) / PI,
                state.object_twist[0],
                state.object_twist[2],
                tip.length / 0.06,
                tip.curvature / 50.0,
                half / 0.02,
            ]);
        }
    }
    for (dst, src) in out.iter_mut().zip(&tmp[..n]) {
        *dst = *src as f32;
    }
    Ok(n)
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
