//! Panda-UPush's rules: the intrinsic reward rewards turning the tool toward the object (while
//! free) or the goal (while caged) and approaching the object or pushing it to the goal;
//! success is the object within 0.05 m of the goal *(ref)*, and lasts to the episode's end
//! (holding the object caged keeps earning the caging term, so ending the episode at success
//! would make success cost income).

use shared::wire::RobotState;

use shared::task::geometry::UTool;

use super::{Episode, Evaluated, Progress, Rules, Shaping, TrainingDefaults, dist, wrap};

/// The reference's weight of the push depth inside its caging term, per m *(ref)*.
const DEPTH_WEIGHT: f64 = 10.0;
/// The reference's mouth term is this over the mouth's width, m *(ref)*.
const MOUTH_NUMERATOR: f64 = 0.03;
/// The narrowest mouth a valid design has, m *(ref)*: the mouth term's bound.
const MIN_GAP: f64 = 0.02;

/// Weight of the heading progress (term a), per rad (ours).
pub const HEADING_WEIGHT: f64 = 1.0;
/// Weight of the approach or push progress (term b), per m (ours: the distances are tenths of
/// a metre, the headings radians).
pub const PUSH_WEIGHT: f64 = 10.0;

/// The task's training defaults (`docs/tasks.md`, "Lower level: the learner").
pub const TRAINING: TrainingDefaults = TrainingDefaults {
    // Default training steps: the authors' Panda PPO script's 1 M
    // (`experiments/run_rl_algo_panda.sh`). Ours was 2 M until 2026-12-22 (6 M did no better in
    // an earlier world, BENCHMARKS.md); at w_E 5 two seeds' best policies came at 47 k and 117 k.
    steps: 1_000_000,
    // Default learning rate (CleanRL's; 5e-5 was worse, BENCHMARKS.md).
    learning_rate: 3e-4,
    // Observation and reward normalisation on, where the authors have none: CleanRL's, as VPush
    // measured it. Without it three seeds w/ and w/o MEE scored the same within their spread
    // (BENCHMARKS.md, "Panda-UPush on the raw observations and rewards"); on, because the
    // task's table was measured with it.
    normalize: true,
    // The best training success stands for a run, as the authors' Panda-UPush searches load the
    // model their `SaveBestModelCallback` kept.
    evaluated: Evaluated::Best,
    // The task has one form of its intrinsic reward.
    shaping: Shaping::Ours,
};

/// Panda-UPush.
pub struct UPush;

impl Rules for UPush {
    /// a: |tool yaw - bearing to the object (free) or of the object to the goal (caged)|;
    /// b: tool-object distance (free) or object-goal distance (caged); c: 1 while caged.
    fn progress(&self, _ep: &Episode, s: &RobotState, mee: f64, _last: f64) -> Progress {
        let (o, t, g) = (s.object_xy(), s.tool_xy(), s.goal_xy());
        let to_obj = (o[1] - t[1]).atan2(o[0] - t[0]);
        let to_goal = (g[1] - o[1]).atan2(g[0] - o[0]);
        let caged = mee > 0.0;
        Progress {
            a: wrap(s.tool_yaw() - if caged { to_goal } else { to_obj }).abs(),
            b: if caged { dist(o, g) } else { dist(t, o) },
            c: if caged { 1.0 } else { 0.0 },
        }
    }

    fn intrinsic(&self, _ep: &Episode, prev: Progress, now: Progress) -> f64 {
        if prev.c == now.c {
            HEADING_WEIGHT * (prev.a - now.a) + PUSH_WEIGHT * (prev.b - now.b)
        } else {
            0.0
        }
    }

    /// The reference's caging term *(ref)*: ten times the push depth in metres (our `mu m g d`
    /// over the sliding object's `mu m g`) plus, while caged, the mouth term `0.03 / gap`, `gap`
    /// the mouth's width: not escape work, so it is not in the MEE, but it is the reference's
    /// reward, under the same weight.
    fn mee_term(&self, ep: &Episode, mee: f64) -> f64 {
        if mee <= 0.0 {
            return 0.0;
        }
        let task = shared::task::TaskId::PandaUPush;
        let depth =
            mee / shared::mee::sliding_weight(task, &task.spec().shapes[ep.shape.0 as usize]);
        let gap = 2.0 * UTool::from_values(ep.morphology.values()).mouth_half_width();
        DEPTH_WEIGHT * depth + MOUTH_NUMERATOR / gap.max(MIN_GAP)
    }

    fn training(&self) -> TrainingDefaults {
        TRAINING
    }
}
