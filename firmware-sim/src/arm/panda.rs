//! The simulated Franka Panda: joint positions integrated at 1 kHz from the joint velocities
//! that `shared::arm`'s Cartesian servo commands (the kinematics and the servo are the kernel's,
//! so that the runtime's FCI path commands a real arm with the same code). The simulated arm
//! follows its commanded joint velocities exactly.

use shared::arm::{self, Servo};
use shared::task::franka::{JOINTS, PANDA, READY_POSE};

pub use shared::arm::Transform;

/// The first yaw step of [`Panda::yaw_reach`], rad: small enough that `place` continues from
/// one solution to the next along the same branch of the arm's redundancy, as the servo does.
const YAW_REACH_STEP: f64 = 0.05;
/// Where [`Panda::yaw_reach`] stops halving its step, rad.
const YAW_REACH_TOLERANCE: f64 = 1e-3;
/// The most [`Panda::yaw_reach`] looks each way, rad: two turns, more than the joints allow
/// (joint 7 alone spans 5.8 rad).
const YAW_REACH_MAX: f64 = 4.0 * core::f64::consts::PI;

/// The simulated arm: joint positions, and the servo whose commanded velocities it follows.
#[derive(Clone, Debug, PartialEq)]
pub struct Panda {
    /// Joint positions, rad.
    pub q: [f64; JOINTS],
    /// The Cartesian servo (joint velocities in `servo.dq`).
    pub servo: Servo,
}

impl Panda {
    /// An arm at `q` (clamped into the joint limits), at rest, holding its current height.
    pub fn new(q: [f64; JOINTS]) -> Self {
        let q = core::array::from_fn(|i| q[i].clamp(PANDA.q_min[i], PANDA.q_max[i]));
        let hold_z = arm::forward(&q).translation.vector.z;
        Panda {
            q,
            servo: Servo::new(&PANDA, hold_z),
        }
    }

    /// The arm at the ready pose.
    pub fn ready() -> Self {
        Panda::new(READY_POSE)
    }

    /// Joint velocities, rad/s.
    pub fn dq(&self) -> [f64; JOINTS] {
        self.servo.dq
    }

    /// Moves the arm by inverse kinematics until the flange is at `(x, y, z)` with yaw `yaw`,
    /// pointing down, at rest; for resets. Returns whether it converged to 0.1 mm.
    pub fn place(&mut self, x: f64, y: f64, z: f64, yaw: f64) -> bool {
        self.servo.hold_z = z;
        match arm::place(&PANDA, self.q, x, y, z, yaw) {
            Some(q) => {
                self.q = q;
                self.servo.dq = [0.0; JOINTS];
                self.servo.ddq = [0.0; JOINTS];
                true
            }
            None => false,
        }
    }

    /// How far the flange can turn about the vertical from here, holding its position, height
    /// and pointing down, before a joint limit stops it: `[least, most]` yaw, rad, the
    /// current yaw plus the reach each way (unwrapped, so a reach can exceed half a turn). Found
    /// by continuing [`Panda::place`] in yaw steps of 0.05 rad, halved at each failure down to
    /// 1 mrad; the servo turns the arm through the same range to within 0.15 rad (its
    /// joint-limited steps let the flange slip a little and turn on).
    pub fn yaw_reach(&self) -> [f64; 2] {
        let f = self.flange();
        let p = f.translation.vector;
        let yaw = arm::yaw_of(&f);
        [-1.0, 1.0].map(|way| {
            let (mut q, mut reach, mut step) = (self.q, 0.0, YAW_REACH_STEP);
            while step >= YAW_REACH_TOLERANCE && reach < YAW_REACH_MAX {
                let next = yaw + way * (reach + step);
                match arm::place(&PANDA, q, p.x, p.y, p.z, next) {
                    Some(at) => {
                        q = at;
                        reach += step;
                    }
                    None => step /= 2.0,
                }
            }
            yaw + way * reach
        })
    }

    /// The flange pose.
    pub fn flange(&self) -> Transform {
        arm::forward(&self.q)
    }

    /// One control step of `dt` seconds with commanded planar twist `(vx, vy, wz)` through the
    /// servo (`shared::arm::Servo::step`), integrated. Returns the `state_flags` bits of every
    /// clip.
    pub fn step(&mut self, dt: f64, command: [f64; 3]) -> u32 {
        let flags = self.servo.step(&self.q, dt, command);
        for i in 0..JOINTS {
            self.q[i] = (self.q[i] + self.servo.dq[i] * dt).clamp(PANDA.q_min[i], PANDA.q_max[i]);
        }
        flags
    }

    /// Stops every joint at once (the communication reflex: Franka brakes).
    pub fn halt(&mut self) {
        self.servo.halt();
    }

    /// The flange twist `J dq`.
    pub fn twist(&self) -> nalgebra::Vector6<f64> {
        arm::twist(&self.q, &self.servo.dq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::task::geometry::U_TIP_HEIGHT;
    use shared::task::upush::{START_RANGE, START_YAW};

    /// The servo, commanded to turn at 0.5 rad/s for 20 s each way from Panda-UPush's start
    /// corners, stops where `yaw_reach` says, to within 0.15 rad (the servo's joint-limited
    /// steps let the flange slip a little and turn on).
    #[test]
    fn the_servo_turns_as_far_as_the_yaw_reach_says() {
        let [(x0, x1), (y0, y1)] = START_RANGE;
        for (x, y) in [(x0, y0), (x1, y1), ((x0 + x1) / 2.0, y1)] {
            let mut start = Panda::ready();
            assert!(start.place(x, y, U_TIP_HEIGHT, START_YAW));
            let [least, most] = start.yaw_reach();
            assert!(
                least < START_YAW - 1.0 && most > START_YAW + 4.0,
                "{least} {most}"
            );
            for (way, reach) in [(-1.0, least), (1.0, most)] {
                let mut arm = start.clone();
                let mut yaw = START_YAW;
                for _ in 0..20_000 {
                    arm.step(0.001, [0.0, 0.0, 0.5 * way]);
                    let now = arm::yaw_of(&arm.flange());
                    yaw += shared::planar::wrap_angle(now - yaw);
                }
                assert!(
                    (yaw - reach).abs() < 0.15,
                    "start ({x}, {y}), way {way}: the servo turned to {yaw}, the reach says {reach}"
                );
            }
        }
    }
}
