//! Action layouts: what each entry of the policy's action in `[-1, 1]` commands, its scale to SI
//! units, and the rate limits under which the 1 kHz path smooths it.

use super::franka::RateLimits;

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
pub(super) const fn quick(velocity: f64) -> RateLimits {
    RateLimits {
        velocity,
        acceleration: velocity / 0.01,
        jerk: velocity / 0.01 / 0.005,
    }
}

pub(super) const fn act(
    name: &'static str,
    unit: &'static str,
    scale: f64,
    limits: RateLimits,
) -> ActionSpec {
    ActionSpec {
        name,
        unit,
        scale,
        limits,
    }
}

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
