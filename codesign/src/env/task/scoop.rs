//! Scoop's rules: the intrinsic reward rewards lifting the cube; success is the cube lifted at
//! least 0.06 m within 1.0 s *(paper)* and still that high at the episode's end, 1.0 s later
//! (the reference's 100 steps held up). The episode does not end at the lift: holding the cube
//! caged keeps earning the MEE term, and the hold is part of the rule.

use shared::wire::RobotState;

use super::{Episode, Evaluated, Progress, Rules, TrainingDefaults};

/// Weight of the lift progress (term a), per m (ours): the 0.06 m of a success are worth 60,
/// the size of the caging term over an episode (w_E MEE, about 100 x 0.01-0.03 J per step);
/// at 10 per m a 1 M-step run learnt to cage and never to lift.
pub const LIFT_WEIGHT: f64 = 1000.0;

/// The task's training defaults (`docs/tasks.md`, "Lower level: the learner").
pub const TRAINING: TrainingDefaults = TrainingDefaults {
    // Default training steps.
    steps: 1_000_000,
    // Default learning rate (CleanRL's).
    learning_rate: 3e-4,
    // Observation and reward normalisation on, where the authors have none: CleanRL's. Without
    // it three seeds learnt less on every seed that learnt (w/ MEE 0.201 against 0.557 with it,
    // BENCHMARKS.md, "Scoop on the authors' raw observations and rewards").
    normalize: true,
    // The final checkpoint stands for a run (ours: the authors' Scoop model files do not say which
    // of a run's models they are).
    evaluated: Evaluated::Final,
};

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

    /// Our MEE in joules: the reference's caging term is a different quantity (steps the cube
    /// survives random accelerations, sampled on one step in a thousand), with no conversion
    /// to an energy (`docs/tasks.md`).
    fn mee_term(&self, _ep: &Episode, mee: f64) -> f64 {
        mee
    }

    fn training(&self) -> TrainingDefaults {
        TRAINING
    }
}
