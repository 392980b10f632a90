//! Action layouts: what each entry of the policy's action in `[-1, 1]` commands, its scale to SI
//! units, and the rate limits under which the 1 kHz path smooths it.

use core::f64::consts::PI;

use super::franka::{ROTATION_LIMITS, RateLimits, TRANSLATION_LIMITS};

/// One action entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionSpec {
    /// Name.
    pub name: &'static str,
    /// SI unit of the scaled command.
    pub unit: &'static str,
    /// Command = clamp(action, -1, 1) * scale.
    pub scale: f64,
    /// Rate limits of the commanded velocity on the real-time path.
    pub limits: RateLimits,
}

/// Limits for a simulated-only axis: full speed within 10 ms, full acceleration within 5 ms, so
/// that the 1 kHz path barely differs from the training world's instant velocity changes.
const fn quick(velocity: f64) -> RateLimits {
    RateLimits {
        velocity,
        acceleration: velocity / 0.01,
        jerk: velocity / 0.01 / 0.005,
    }
}

const fn act(name: &'static str, unit: &'static str, scale: f64, limits: RateLimits) -> ActionSpec {
    ActionSpec {
        name,
        unit,
        scale,
        limits,
    }
}

/// Catch: basket horizontal velocity, scaled by 20 *(ref)*.
pub(super) const CATCH: [ActionSpec; 1] = [act("vx", "u/s", 20.0, quick(20.0))];

/// VPush: tool velocity in `[-1, 1] x [-1, 1] x [-0.4, 0.4]` *(ref)*.
pub(super) const VPUSH: [ActionSpec; 3] = [
    act("vx", "m/s", 1.0, quick(1.0)),
    act("vy", "m/s", 1.0, quick(1.0)),
    act("omega", "rad/s", 0.4, quick(0.4)),
];

/// Panda-UPush: end-effector planar twist up to (0.2 m/s, 0.2 m/s, 1 rad/s) (ours,
/// `docs/tasks.md`), under
/// Franka's Cartesian acceleration and jerk limits.
pub(super) const PANDA_UPUSH: [ActionSpec; 3] = [
    act("vx", "m/s", 0.2, TRANSLATION_LIMITS),
    act("vy", "m/s", 0.2, TRANSLATION_LIMITS),
    act("omega_z", "rad/s", 1.0, ROTATION_LIMITS),
];

/// Scoop *(paper)*: gripper vertical velocity, wrist pitch rate, finger closing velocity, tip flex
/// rate. Scales: 0.3 m/s lifts the cube the required 0.06 m in 0.2 s; pi rad/s turns the wrist or
/// the tip a quarter turn in 0.5 s; 0.1 m/s closes a 0.06 m opening in 0.3 s; all within a 1 s
/// episode.
pub(super) const SCOOP: [ActionSpec; 4] = [
    act("v_lift", "m/s", 0.3, quick(0.3)),
    act("omega_pitch", "rad/s", PI, quick(PI)),
    act("v_close", "m/s", 0.1, quick(0.1)),
    act("omega_flex", "rad/s", PI, quick(PI)),
];

/// Scales a policy action (any real numbers) into SI commands: each entry clamped to `[-1, 1]`
/// and multiplied by its scale; a NaN entry becomes 0 (no motion). Writes `specs.len()` entries.
pub fn scale_action(specs: &[ActionSpec], action: &[f32], out: &mut [f64]) {
    for ((o, a), spec) in out.iter_mut().zip(action).zip(specs) {
        let a = if a.is_nan() {
            0.0
        } else {
            a.clamp(-1.0, 1.0) as f64
        };
        *o = a * spec.scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;

    #[test]
    fn scaling_clamps_and_silences_nan() {
        let specs = TaskId::VPush.spec().actions;
        let mut out = [9.0; 3];
        scale_action(specs, &[2.0, f32::NAN, -0.5], &mut out);
        assert_eq!(out, [1.0, 0.0, -0.2]);
    }

    #[test]
    fn panda_commands_stay_inside_franka_limits() {
        for a in TaskId::PandaUPush.spec().actions {
            assert!(a.scale <= a.limits.velocity);
        }
    }
}
