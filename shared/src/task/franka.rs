//! The Franka Panda, from Franka's published documentation (see `docs/tasks.md`): the modified
//! (Craig) DH table, joint and Cartesian limits, the ready pose and the communication reflex.
//! `firmware-sim` simulates an arm with these numbers; `runtime` limits its commands to them.

use core::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// One row of the modified (Craig) DH table: `a` (m), `d` (m), `alpha` (rad) of a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRow {
    /// Link length, m.
    pub a: f64,
    /// Link offset, m.
    pub d: f64,
    /// Link twist, rad.
    pub alpha: f64,
}

const fn dh(a: f64, d: f64, alpha: f64) -> DhRow {
    DhRow { a, d, alpha }
}

/// Joints 1 to 7, then the flange (a fixed transform).
pub const DH: [DhRow; 8] = [
    dh(0.0, 0.333, 0.0),
    dh(0.0, 0.0, -FRAC_PI_2),
    dh(0.0, 0.316, FRAC_PI_2),
    dh(0.0825, 0.0, FRAC_PI_2),
    dh(-0.0825, 0.384, -FRAC_PI_2),
    dh(0.0, 0.0, FRAC_PI_2),
    dh(0.088, 0.0, FRAC_PI_2),
    dh(0.0, 0.107, 0.0),
];

/// Number of arm joints.
pub const JOINTS: usize = 7;

/// Joint position lower limits, rad.
pub const Q_MIN: [f64; JOINTS] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
/// Joint position upper limits, rad.
pub const Q_MAX: [f64; JOINTS] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Joint speed limits, rad/s.
pub const DQ_MAX: [f64; JOINTS] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// Joint acceleration limits, rad/s^2.
pub const DDQ_MAX: [f64; JOINTS] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
/// Joint jerk limits, rad/s^3.
pub const DDDQ_MAX: [f64; JOINTS] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];

/// Cartesian translation limits: velocity m/s, acceleration m/s^2, jerk m/s^3.
pub const TRANSLATION_LIMITS: RateLimits = RateLimits {
    velocity: 1.7,
    acceleration: 13.0,
    jerk: 6500.0,
};
/// Cartesian rotation limits: velocity rad/s, acceleration rad/s^2, jerk rad/s^3.
pub const ROTATION_LIMITS: RateLimits = RateLimits {
    velocity: 2.5,
    acceleration: 25.0,
    jerk: 12500.0,
};

/// The usual start ("ready") pose, rad.
pub const READY_POSE: [f64; JOINTS] = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

/// After this many consecutive 1 ms cycles without a command the robot stops with a
/// communication-constraints reflex.
pub const REFLEX_MISSED_COMMANDS: u32 = 20;

/// Velocity, acceleration and jerk bounds of one commanded axis (libfranka's `limitRate` model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimits {
    /// |v| bound.
    pub velocity: f64,
    /// |dv/dt| bound.
    pub acceleration: f64,
    /// |d2v/dt2| bound.
    pub jerk: f64,
}

impl RateLimits {
    /// One step of rate limiting, after libfranka's `limitRate` for velocities: the commanded
    /// jerk is clamped, then the acceleration, to a range that still lets the velocity stop inside
    /// its bound, and the velocity follows. `last_v` and `last_a` are the previous output and its
    /// acceleration; returns the new velocity and acceleration. A non-finite command is taken as
    /// a command to stop. Never exceeds any of the three bounds when started inside them.
    pub fn limit(&self, dt: f64, commanded: f64, last_v: f64, last_a: f64) -> (f64, f64) {
        let target = if commanded.is_finite() {
            commanded.clamp(-self.velocity, self.velocity)
        } else {
            0.0
        };
        let jerk = (((target - last_v) / dt - last_a) / dt).clamp(-self.jerk, self.jerk);
        // The acceleration allowed so that the jerk limit can still bring it to zero before the
        // velocity bound is reached.
        let k = self.jerk / self.acceleration;
        let max_a = (k * (self.velocity - last_v)).min(self.acceleration);
        let min_a = (k * (-self.velocity - last_v)).max(-self.acceleration);
        let a = (last_a + jerk * dt).clamp(min_a.min(max_a), max_a.max(min_a));
        let v = (last_v + a * dt).clamp(-self.velocity, self.velocity);
        (v, (v - last_v) / dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_limiting_never_exceeds_a_bound_and_reaches_the_command() {
        let dt = 1e-3;
        for limits in [TRANSLATION_LIMITS, ROTATION_LIMITS] {
            let (mut v, mut a) = (0.0f64, 0.0f64);
            let mut seed = 1u64;
            for k in 0..20_000 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                // Commands jump around wildly, including beyond the bound and NaN.
                let cmd = match k % 1000 {
                    0..=399 => ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 8.0,
                    400..=699 => 0.3,
                    700 => f64::NAN,
                    _ => -5.0,
                };
                let (nv, na) = limits.limit(dt, cmd, v, a);
                assert!(nv.abs() <= limits.velocity + 1e-12, "v {nv}");
                assert!(na.abs() <= limits.acceleration + 1e-9, "a {na}");
                assert!(
                    ((na - a) / dt).abs() <= limits.jerk * (1.0 + 1e-9) + 1e-6,
                    "jerk at {k}"
                );
                v = nv;
                a = na;
                if k % 1000 == 699 {
                    assert!((v - 0.3).abs() < 1e-9, "did not settle on the command: {v}");
                }
            }
        }
    }

    #[test]
    fn ready_pose_is_inside_the_joint_limits() {
        for i in 0..JOINTS {
            assert!(
                Q_MIN[i] < READY_POSE[i] && READY_POSE[i] < Q_MAX[i],
                "joint {i}"
            );
        }
    }
}
