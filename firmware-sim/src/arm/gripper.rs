//! The scoop gripper's actuated degrees of freedom (`docs/tasks.md`, Scoop): lift height z, wrist
//! pitch, finger opening and tip flex, integrated from commanded velocities inside their joint
//! limits.

use shared::task::TaskId;
use shared::task::action::ActionSpec;
use shared::task::joints::JointSpec;
use shared::wire::state_flags;

/// Lift z, pitch, opening, flex.
pub const DOF: usize = 4;

/// The gripper's joint state.
#[derive(Clone, Debug, PartialEq)]
pub struct Gripper {
    /// Positions: z (m), pitch (rad), opening (m), flex (rad).
    pub pos: [f64; DOF],
    /// Velocities.
    pub vel: [f64; DOF],
    acc: [f64; DOF],
    /// The motors' rate-limited velocity setpoints and their accelerations: what each joint
    /// moves at unless the object or an end stop blocks it.
    set_vel: [f64; DOF],
    set_acc: [f64; DOF],
    /// The lowest allowed z, m: set by the scene so the tips stay above the table.
    pub z_floor: f64,
    /// Set by the scene when the fingers squeeze the object with the gripper's force limit:
    /// the fingers then do not close further and the tips do not flex further inward (the
    /// motors stall), though both may open.
    pub stalled: bool,
    /// Set by the scene when the gripper's parts press down on the object with the force limit:
    /// the gripper then does not go further down (the soft tips yield instead of driving the
    /// object into the table), though it may rise.
    pub pressed: bool,
}

fn specs() -> (&'static [JointSpec], &'static [ActionSpec]) {
    let s = TaskId::Scoop.spec();
    (s.joints, s.actions)
}

impl Gripper {
    /// A gripper at `pos` (clamped into the joint limits), at rest.
    pub fn new(pos: [f64; DOF]) -> Self {
        let (joints, _) = specs();
        Gripper {
            pos: core::array::from_fn(|i| pos[i].clamp(joints[i].lower, joints[i].upper)),
            vel: [0.0; DOF],
            acc: [0.0; DOF],
            set_vel: [0.0; DOF],
            set_acc: [0.0; DOF],
            z_floor: joints[0].lower,
            stalled: false,
            pressed: false,
        }
    }

    /// One step of `dt` seconds toward the commanded velocities, in the training world as on
    /// the HIL path: each motor's velocity setpoint follows its command under the action's
    /// acceleration and jerk limits (a motor cannot change its speed at once), and the joint
    /// moves at it, times the soft fingers' passive give: `close` in (0, 1] on a joint closing
    /// on the object, `down` on the lift going down onto it (the scene's measure of how near
    /// the squeeze and the press are to the force limit). A stall (the object blocks the joint)
    /// leaves the setpoint running, as a motor keeps pushing; an end stop rests the joint and
    /// its setpoint there. Returns the [`state_flags`] bits of every clip.
    pub fn step(&mut self, dt: f64, command: [f64; DOF], close: f64, down: f64) -> u32 {
        let (joints, actions) = specs();
        let mut flags = 0;
        for i in 0..DOF {
            let cmd = if command[i].is_finite() {
                command[i]
            } else {
                0.0
            };
            let (v, a) = actions[i]
                .limits
                .limit(dt, cmd, self.set_vel[i], self.set_acc[i]);
            if (v - cmd).abs() > 1e-9 {
                flags |= state_flags::CARTESIAN_LIMIT_CLIPPED;
            }
            self.set_vel[i] = v;
            self.set_acc[i] = a;
            let give = if is_closing(i, v) {
                close
            } else if i == 0 && v < 0.0 {
                down
            } else {
                1.0
            };
            let v = v * give;
            let lower = if i == 0 {
                self.z_floor.max(joints[0].lower)
            } else {
                joints[i].lower
            };
            if (self.stalled && is_closing(i, v)) || (self.pressed && i == 0 && v < 0.0) {
                // The motor stalls against the object.
                self.vel[i] = 0.0;
                self.acc[i] = 0.0;
                continue;
            }
            let next = self.pos[i] + v * dt;
            if next < lower || next > joints[i].upper {
                // The joint runs into its end stop and rests there.
                flags |= state_flags::JOINT_LIMIT_CLIPPED;
                self.pos[i] = next.clamp(lower, joints[i].upper);
                self.vel[i] = 0.0;
                self.acc[i] = 0.0;
                self.set_vel[i] = 0.0;
                self.set_acc[i] = 0.0;
                continue;
            }
            self.pos[i] = next;
            self.acc[i] = (v - self.vel[i]) / dt;
            self.vel[i] = v;
        }
        flags
    }

    /// Moves joint `i` by `by` (opening wider, lifting higher) inside its limits without a
    /// command: the soft fingers giving way to the object.
    pub fn yield_joint(&mut self, i: usize, by: f64) {
        let (joints, _) = specs();
        self.pos[i] = (self.pos[i] + by).clamp(joints[i].lower, joints[i].upper);
    }

    /// Stops every joint at once.
    pub fn halt(&mut self) {
        self.vel = [0.0; DOF];
        self.acc = [0.0; DOF];
        self.set_vel = [0.0; DOF];
        self.set_acc = [0.0; DOF];
    }
}

/// Whether velocity `v` of joint `i` closes the gripper on the object: the opening shrinking or
/// the tips flexing inward. (Going down onto it is [`Gripper::pressed`]'s.)
fn is_closing(i: usize, v: f64) -> bool {
    match i {
        2 => v < 0.0,
        3 => v > 0.0,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_stop_at_their_limits_and_follow_commands_inside() {
        let mut g = Gripper::new([0.1, 0.0, 0.05, 0.0]);
        for _ in 0..2000 {
            g.step(1e-3, [1.0, -10.0, 1.0, f64::NAN], 1.0, 1.0);
        }
        let (joints, _) = specs();
        assert!((g.pos[0] - joints[0].upper).abs() < 1e-9, "{:?}", g.pos);
        assert!((g.pos[1] - joints[1].lower).abs() < 1e-9);
        assert!((g.pos[2] - joints[2].upper).abs() < 1e-9);
        assert_eq!(g.pos[3], 0.0);
        // Inside the limits a joint reaches its command under the action's acceleration and
        // jerk limits (quick: full speed within 10 ms, full acceleration within 5 ms), and
        // holds it.
        let mut g = Gripper::new([0.1, 0.0, 0.05, 0.0]);
        let (_, actions) = specs();
        let mut last_acc = 0.0;
        for k in 0..30 {
            g.step(1e-3, [0.1, 0.0, 0.0, 0.0], 1.0, 1.0);
            let l = actions[0].limits;
            assert!(g.vel[0] <= l.velocity && g.acc[0].abs() <= l.acceleration * (1.0 + 1e-9));
            assert!(
                ((g.acc[0] - last_acc) / 1e-3).abs() <= l.jerk * (1.0 + 1e-9),
                "step {k}"
            );
            last_acc = g.acc[0];
        }
        assert!((g.vel[0] - 0.1).abs() < 1e-9, "{:?}", g.vel);
    }

    #[test]
    fn a_stalled_gripper_does_not_close_but_opens_and_lifts() {
        let mut g = Gripper::new([0.1, 0.0, 0.05, 0.2]);
        g.stalled = true;
        for _ in 0..100 {
            g.step(1e-3, [0.1, 0.0, -0.1, 1.0], 1.0, 1.0);
        }
        assert_eq!((g.pos[2], g.pos[3]), (0.05, 0.2));
        assert!(g.pos[0] > 0.1, "lift stalled too");
        for _ in 0..100 {
            g.step(1e-3, [0.0, 0.0, 0.1, -1.0], 1.0, 1.0);
        }
        assert!(g.pos[2] > 0.05 && g.pos[3] < 0.2, "{:?}", g.pos);
    }
}
