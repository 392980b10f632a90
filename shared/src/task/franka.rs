//! The Franka arms, from Franka's published documentation (see `docs/tasks.md` and
//! `docs/franka.md`): the modified (Craig) DH table both the Panda (FER) and the FR3 share, each
//! arm's joint and Cartesian limits ([`ArmSpec`]: [`PANDA`], [`FR3`]), the ready pose and the
//! communication reflex. `firmware-sim` simulates a Panda with these numbers; `runtime` limits its
//! commands to the numbers of the arm the robot reports.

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

/// The FR3's numbers (Franka's FR3 datasheet and libfranka's `rate_limiting.h` for FCI v10).
pub mod fr3 {
    use super::{JOINTS, RateLimits, VelocityEnvelope};

    /// Joint position lower limits, rad (datasheet).
    pub const Q_MIN: [f64; JOINTS] = [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159];
    /// Joint position upper limits, rad (datasheet).
    pub const Q_MAX: [f64; JOINTS] = [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159];
    /// libfranka's `kLimitEps`: its rate limiter aims this far inside every robot threshold, so
    /// that a limited signal never trips the robot's check by a rounding.
    pub const LIMIT_EPS: f64 = 1e-3;
    /// Joint speed limits, rad/s, one [`LIMIT_EPS`] inside the robot's 2.62 / 5.26 / 4.18.
    pub const DQ_MAX: [f64; JOINTS] = [
        2.62 - LIMIT_EPS,
        2.62 - LIMIT_EPS,
        2.62 - LIMIT_EPS,
        2.62 - LIMIT_EPS,
        5.26 - LIMIT_EPS,
        4.18 - LIMIT_EPS,
        5.26 - LIMIT_EPS,
    ];
    /// Joint acceleration limits, rad/s^2, inside the robot's 10.
    pub const DDQ_MAX: [f64; JOINTS] = [10.0 - LIMIT_EPS; JOINTS];
    /// Joint jerk limits, rad/s^3, inside the robot's 5000.
    pub const DDDQ_MAX: [f64; JOINTS] = [5000.0 - LIMIT_EPS; JOINTS];
    /// Cartesian translation limits (robot: 3 m/s, 9 m/s^2, 4500 m/s^3), inside by [`LIMIT_EPS`].
    pub const TRANSLATION_LIMITS: RateLimits = RateLimits {
        velocity: 3.0 - LIMIT_EPS,
        acceleration: 9.0 - LIMIT_EPS,
        jerk: 4500.0 - LIMIT_EPS,
    };
    /// Cartesian rotation limits (robot: 2.5 rad/s, 17 rad/s^2, 8500 rad/s^3).
    pub const ROTATION_LIMITS: RateLimits = RateLimits {
        velocity: 2.5 - LIMIT_EPS,
        acceleration: 17.0 - LIMIT_EPS,
        jerk: 8500.0 - LIMIT_EPS,
    };
    /// The position-based joint speed limits of the FR3 (libfranka's
    /// `computeUpperLimitsJointVelocity`, from the robot's URDF): the allowed speed falls to zero
    /// toward each joint limit.
    pub const VELOCITY_ENVELOPE: [VelocityEnvelope; JOINTS] = [
        VelocityEnvelope::new(-2.7501, 2.7501, 2.62, 0.30, 6.0),
        VelocityEnvelope::new(-1.7918, 1.7918, 2.62, 0.20, 2.585),
        VelocityEnvelope::new(-2.9065, 2.9065, 2.62, 0.20, 3.5),
        VelocityEnvelope::new(-3.0481, -0.1458, 2.62, 0.30, 4.0),
        VelocityEnvelope::new(-2.8101, 2.8101, 5.26, 0.35, 17.0),
        VelocityEnvelope::new(0.54092, 4.5205, 4.18, 0.35, 5.5),
        VelocityEnvelope::new(-3.0196, 3.0196, 5.26, 0.35, 17.0),
    ];
}

/// One joint's position-based speed limit (the FR3's): moving toward a limit `d` away, the speed
/// is at most `sqrt(2 deceleration d) - offset`, and never above `max_velocity`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityEnvelope {
    /// Lower joint limit the envelope is measured from, rad.
    pub q_min: f64,
    /// Upper joint limit, rad.
    pub q_max: f64,
    /// Speed cap, rad/s.
    pub max_velocity: f64,
    /// Offset subtracted from the braking speed, rad/s.
    pub offset: f64,
    /// Deceleration the braking speed assumes, rad/s^2.
    pub deceleration: f64,
}

impl VelocityEnvelope {
    /// An envelope from its five numbers.
    pub const fn new(
        q_min: f64,
        q_max: f64,
        max_velocity: f64,
        offset: f64,
        deceleration: f64,
    ) -> Self {
        VelocityEnvelope {
            q_min,
            q_max,
            max_velocity,
            offset,
            deceleration,
        }
    }

    /// The same envelope with its deceleration at most half `acceleration`: one a joint limited
    /// to `acceleration` follows as it closes, staying inside this one wherever this allows any
    /// speed (the servo's; the robot judges by this one).
    pub fn trackable(&self, acceleration: f64) -> VelocityEnvelope {
        VelocityEnvelope {
            deceleration: self.deceleration.min(acceleration) / 2.0,
            ..*self
        }
    }

    /// The allowed speed range `(lower, upper)` at joint position `q`, rad/s, one
    /// [`fr3::LIMIT_EPS`] inside the robot's (libfranka's `kJointVelocityLimitsTolerance`).
    pub fn range(&self, q: f64) -> (f64, f64) {
        let brake = |d: f64| libm::sqrt((2.0 * self.deceleration * d).max(0.0)) - self.offset;
        let upper = brake(self.q_max - q).max(0.0).min(self.max_velocity) - fr3::LIMIT_EPS;
        let lower = -(brake(q - self.q_min).max(0.0).min(self.max_velocity)) + fr3::LIMIT_EPS;
        (lower, upper)
    }
}

/// The numbers of one arm the servo and the runtime limit commands to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSpec {
    /// The arm's name on the command line: `panda` or `fr3`.
    pub name: &'static str,
    /// Joint position lower limits, rad.
    pub q_min: [f64; JOINTS],
    /// Joint position upper limits, rad.
    pub q_max: [f64; JOINTS],
    /// Joint speed limits, rad/s.
    pub dq_max: [f64; JOINTS],
    /// Joint acceleration limits, rad/s^2.
    pub ddq_max: [f64; JOINTS],
    /// Joint jerk limits, rad/s^3.
    pub dddq_max: [f64; JOINTS],
    /// Cartesian translation limits.
    pub translation: RateLimits,
    /// Cartesian rotation limits.
    pub rotation: RateLimits,
    /// Position-based speed limits, where the arm has them (the FR3).
    pub envelope: Option<[VelocityEnvelope; JOINTS]>,
}

/// The Franka Panda (FER, FCI v5); also the arm `firmware-sim` simulates.
pub const PANDA: ArmSpec = ArmSpec {
    name: "panda",
    q_min: Q_MIN,
    q_max: Q_MAX,
    dq_max: DQ_MAX,
    ddq_max: DDQ_MAX,
    dddq_max: DDDQ_MAX,
    translation: TRANSLATION_LIMITS,
    rotation: ROTATION_LIMITS,
    envelope: None,
};

/// The Franka Research 3 (FCI v10).
pub const FR3: ArmSpec = ArmSpec {
    name: "fr3",
    q_min: fr3::Q_MIN,
    q_max: fr3::Q_MAX,
    dq_max: fr3::DQ_MAX,
    ddq_max: fr3::DDQ_MAX,
    dddq_max: fr3::DDDQ_MAX,
    translation: fr3::TRANSLATION_LIMITS,
    rotation: fr3::ROTATION_LIMITS,
    envelope: Some(fr3::VELOCITY_ENVELOPE),
};

/// The arms by name.
pub const ARMS: [&ArmSpec; 2] = [&PANDA, &FR3];

impl ArmSpec {
    /// The arm called `name` (`panda`, `fr3`).
    pub fn by_name(name: &str) -> Option<&'static ArmSpec> {
        ARMS.into_iter().find(|a| a.name == name)
    }
}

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
    fn ready_pose_is_inside_the_joint_limits_of_both_arms() {
        for arm in ARMS {
            for (i, r) in READY_POSE.iter().enumerate() {
                assert!(
                    arm.q_min[i] < *r && *r < arm.q_max[i],
                    "{} joint {i}",
                    arm.name
                );
            }
        }
    }

    #[test]
    fn the_fr3_envelope_is_libfrankas_formula_and_closes_at_the_limits() {
        // libfranka's computeUpperLimitsJointVelocity for joint 2 at q = 1.0: min(2.62,
        // max(0, -0.2 + sqrt(5.17 (1.7918 - 1.0)))) - 1e-3.
        let (lo, hi) = fr3::VELOCITY_ENVELOPE[1].range(1.0);
        let expected = (-0.2f64 + (5.17f64 * (1.7918 - 1.0)).sqrt()).min(2.62) - 1e-3;
        assert!((hi - expected).abs() < 1e-12, "{hi} {expected}");
        // Mid-range the cap binds; at a limit the speed toward it is (about) zero.
        assert!((lo + 2.62 - 1e-3).abs() < 1e-12, "{lo}");
        for e in fr3::VELOCITY_ENVELOPE {
            let (_, at_max) = e.range(e.q_max);
            let (at_min, _) = e.range(e.q_min);
            assert!(at_max <= 0.0 && at_min >= 0.0, "{e:?}");
        }
        // The datasheet's limits lie inside the URDF's the envelope is measured from.
        for i in 0..JOINTS {
            let e = fr3::VELOCITY_ENVELOPE[i];
            assert!(
                e.q_min <= fr3::Q_MIN[i] && fr3::Q_MAX[i] <= e.q_max,
                "joint {i}"
            );
        }
        assert_eq!(ArmSpec::by_name("fr3"), Some(&FR3));
        assert_eq!(ArmSpec::by_name("panda"), Some(&PANDA));
        assert_eq!(ArmSpec::by_name("ur5"), None);
    }
}
