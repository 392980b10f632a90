//! Scoop's rules: the intrinsic reward rewards lifting the cube; success is the cube lifted at
//! least 0.06 m *(paper)*, and lasts to the episode's end (holding the cube caged keeps earning
//! the MEE term, so ending the episode at success would make success cost income).

use shared::wire::RobotState;

use super::{Episode, JudgeState, Progress, Rules, Verdict};

/// The lift that counts as success *(paper)*, m.
pub const SCOOP_LIFT: f64 = shared::task::scoop::SUCCESS_LIFT;
/// Weight of the lift progress (term a), per m (ours): the 0.06 m of a success are worth 60,
/// the size of the caging term over an episode (w_E MEE, about 100 x 0.01-0.03 J per step);
/// at 10 per m a 1 M-step run learnt to cage and never to lift.
pub const LIFT_WEIGHT: f64 = 1000.0;
/// How far the cube may drift from the gripper's axis, m, before it counts as lost.
const LOST: f64 = 0.2;

/// Default training steps.
pub const TRAINING_STEPS: u64 = 1_000_000;
/// Default learning rate (CleanRL's).
pub const LEARNING_RATE: f64 = 3e-4;

/// Scoop.
pub struct Scoop;

impl Rules for Scoop {
    /// a: minus the cube's height.
    fn progress(&self, _ep: &Episode, s: &RobotState, _mee: f64, _last: f64) -> Progress {
        Progress {
            a: -s.object_z(),
            b: 0.0,
            c: 0.0,
        }
    }

    fn intrinsic(&self, prev: Progress, now: Progress) -> f64 {
        LIFT_WEIGHT * (prev.a - now.a)
    }

    fn judge(&self, _ep: &Episode, j: &mut JudgeState, s: &RobotState) -> Verdict {
        j.succeeded |= s.object_z() - j.start_z >= SCOOP_LIFT;
        let [x, y] = s.object_xy();
        let lost = x.abs() > LOST || y.abs() > LOST;
        Verdict {
            success: j.succeeded,
            terminated: lost,
            truncated: j.at_horizon,
        }
    }

    fn training(&self) -> (u64, f64) {
        (TRAINING_STEPS, LEARNING_RATE)
    }
}
