//! What [`crate::wire::RobotState::joints`] holds for each task, with the limits that the
//! runtime's sanity check and the simulator enforce.

use core::f64::consts::PI;

use super::franka::{JOINTS, Q_MAX, Q_MIN};

/// One joint or actuated degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec {
    /// Name.
    pub name: &'static str,
    /// SI unit (Catch: world units).
    pub unit: &'static str,
    /// Inclusive lower limit.
    pub lower: f64,
    /// Inclusive upper limit.
    pub upper: f64,
}

const fn joint(name: &'static str, unit: &'static str, lower: f64, upper: f64) -> JointSpec {
    JointSpec {
        name,
        unit,
        lower,
        upper,
    }
}

/// Catch: the basket's x, inside the world's bounds *(ref)*.
pub(super) const CATCH: [JointSpec; 1] = [joint("basket_x", "u", -40.0, 40.0)];

/// VPush: the tool's pose on the workspace `[0, 5]^2` *(ref)*, yaw wrapped to `[-pi, pi]`.
pub(super) const VPUSH: [JointSpec; 3] = [
    joint("tool_x", "m", 0.0, 5.0),
    joint("tool_y", "m", 0.0, 5.0),
    joint("tool_yaw", "rad", -PI, PI),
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
pub(super) const PANDA_UPUSH: [JointSpec; JOINTS] = panda();

/// Scoop: the gripper's height above the table, wrist pitch, finger opening (distance between
/// the fingers) and tip flex.
pub(super) const SCOOP: [JointSpec; 4] = [
    joint("lift_z", "m", 0.0, 0.3),
    joint("pitch", "rad", -PI / 2.0, PI / 2.0),
    joint("opening", "m", 0.0, 0.1),
    joint("flex", "rad", -0.5, 1.0),
];

/// Whether every entry of `values` is inside the limits of its joint (entries past
/// `specs.len()` are ignored).
pub fn inside_limits(specs: &[JointSpec], values: &[f64]) -> bool {
    specs
        .iter()
        .zip(values)
        .all(|(s, &v)| v >= s.lower && v <= s.upper)
}
