//! Catch's rules *(ref)*: the intrinsic reward rewards the basket closing on the object's
//! predicted landing point and the action approaching the velocity that gets it there; success
//! is the object in the basket for 250 of the episode's actions (counted, not in a row, as the
//! authors count them), and lasts to the episode's end.

use shared::wire::RobotState;

use super::{Episode, Evaluated, Progress, Rules, TrainingDefaults};

/// Weight of the landing-gap progress (term a), per world unit *(ref)*.
pub const LANDING_WEIGHT: f64 = 1.0;
/// Weight of the action-error progress (term b), per unit of the action range *(ref)*.
pub const ACTION_WEIGHT: f64 = 1.0;

/// The ballistic prediction: where the object reaches the basket's height, and when (s).
pub(crate) fn landing(s: &RobotState) -> (f64, f64) {
    let [x, y] = s.object_xy();
    let (vx, vy) = (s.object_twist[0], s.object_twist[1]);
    let g = shared::task::GRAVITY;
    let h = (y - s.tool_xy()[1]).max(0.0);
    let t = (vy + (vy * vy + 2.0 * g * h).sqrt()) / g;
    (x + vx * t, t)
}

/// The task's training defaults (`docs/tasks.md`, "Lower level: the learner").
pub const TRAINING: TrainingDefaults = TrainingDefaults {
    // Default training steps: the authors' 5 M. Until 2026-12-23 ours were 10 M, which scored
    // higher in the world before (BENCHMARKS.md: 0.853 over three seeds, against 0.832 at 6 M);
    // on the authors' raw observations and rewards, seeds fell late in that budget, and at 5 M
    // none did (BENCHMARKS.md, "Catch with Stable-Baselines3's value loss, and what the late
    // fall loses").
    steps: 5_000_000,
    // Default learning rate, below CleanRL's 3e-4: Catch's success rose only in the last stretch
    // of the annealed rate (BENCHMARKS.md).
    learning_rate: 5e-5,
    // No observation or reward normalisation: the authors' (Stable-Baselines3 without
    // `VecNormalize`). With CleanRL's normalisation, the three seeds' universal policies scored
    // 0.328, 0.452 and 0.548; without it 0.740, 0.332 and 0.824 (250 episodes each, BENCHMARKS.md,
    // "Catch on the authors' raw observations and rewards").
    normalize: false,
    // The final checkpoint stands for a run, as the authors' Catch sweep loads their final model.
    evaluated: Evaluated::Final,
};

/// Catch.
pub struct Catch;

impl Rules for Catch {
    /// a: |landing x - basket centre|; b: |desired action - last action|.
    fn progress(&self, ep: &Episode, s: &RobotState, _mee: f64, last_action: f64) -> Progress {
        let d = ep.morphology.values();
        let (x_land, t_land) = landing(s);
        let centre = s.tool_xy()[0] + d[0] / 2.0;
        let scale = shared::task::TaskId::Catch.spec().actions[0].scale;
        let v_des = ((x_land - centre) / t_land.max(1e-3)).clamp(-scale, scale) / scale;
        Progress {
            a: (x_land - centre).abs(),
            b: (v_des - last_action).abs(),
            c: 0.0,
        }
    }

    fn intrinsic(&self, prev: Progress, now: Progress) -> f64 {
        LANDING_WEIGHT * (prev.a - now.a) + ACTION_WEIGHT * (prev.b - now.b)
    }

    /// The height to the rim *(ref)*: our `m g h` over the object's `m g`.
    fn mee_term(&self, ep: &Episode, mee: f64) -> f64 {
        let shape = shared::task::TaskId::Catch.spec().shapes[ep.shape.0 as usize];
        mee / (shape.mass * shared::task::GRAVITY)
    }

    fn training(&self) -> TrainingDefaults {
        TRAINING
    }
}
