//! VPush's rules *(ref)*: the intrinsic reward rewards turning the tool along the object's way
//! to the goal and, while the object is not caged, approaching it, once caged, pushing it to the
//! goal; success is the object within 0.4 m of the goal, and lasts to the episode's end (holding
//! the object caged keeps earning the MEE term, so ending the episode at success would make
//! success cost income).

use shared::wire::RobotState;

use super::{Episode, Evaluated, Progress, Rules, Shaping, TrainingDefaults, dist, wrap};

/// Weight of the heading progress (term a), per rad *(ref)*.
pub const HEADING_WEIGHT: f64 = 5.0;
/// Weight of the approach or push progress (term b), per m *(ref)*.
pub const PUSH_WEIGHT: f64 = 1.0;

/// The task's training defaults (`docs/tasks.md`, "Lower level: the learner").
pub const TRAINING: TrainingDefaults = TrainingDefaults {
    // Default training steps: the mean of three seeds was 0.769 at 1 M, 0.788 at 2 M and 0.829 at
    // 4 M steps (BENCHMARKS.md).
    steps: 4_000_000,
    // Default learning rate (CleanRL's).
    learning_rate: 3e-4,
    // Observation and reward normalisation on, where the authors have none: at 100 k steps in
    // Stable-Baselines3's batch shape at sigma 0, VPush learnt 0.66 with it and 0.20 without (four
    // seeds, BENCHMARKS.md, "SB3's PPO against ours"); not measured at the full budget.
    normalize: true,
    // The final checkpoint stands for a run (ours: the authors' test script loads a periodic
    // checkpoint at 1.833 M steps; which one the paper evaluated, their code does not say).
    evaluated: Evaluated::Final,
    // The task has one form of its intrinsic reward.
    shaping: Shaping::Ours,
};

/// VPush.
pub struct VPush;

impl Rules for VPush {
    /// a: |tool yaw - the object's bearing to the goal| *(ref)*, the direction the object must
    /// be pushed in; b: tool-object distance while free, object-goal distance while caged; c: 1
    /// while caged (the phase).
    fn progress(&self, _ep: &Episode, s: &RobotState, mee: f64, _last: f64) -> Progress {
        let (o, t, g) = (s.object_xy(), s.tool_xy(), s.goal_xy());
        let bearing = (g[1] - o[1]).atan2(g[0] - o[0]);
        Progress {
            a: wrap(s.tool_yaw() - bearing).abs(),
            b: if mee > 0.0 { dist(o, g) } else { dist(t, o) },
            c: if mee > 0.0 { 1.0 } else { 0.0 },
        }
    }

    fn intrinsic(&self, _ep: &Episode, prev: Progress, now: Progress) -> f64 {
        HEADING_WEIGHT * (prev.a - now.a)
            + if prev.c == now.c {
                PUSH_WEIGHT * (prev.b - now.b)
            } else {
                0.0
            }
    }

    /// The push depth past the mouth, m *(ref)*: our `mu m g d` over the sliding object's
    /// `mu m g`.
    fn mee_term(&self, ep: &Episode, mee: f64) -> f64 {
        let task = shared::task::TaskId::VPush;
        mee / shared::mee::sliding_weight(task, &task.spec().shapes[ep.shape.0 as usize])
    }

    fn training(&self) -> TrainingDefaults {
        TRAINING
    }
}

#[cfg(test)]
mod tests {
    use shared::task::{Morphology, ShapeId, TaskId};

    use super::super::rule_tests::planar;
    use super::*;

    /// A state with the object at `o`, the tool at `t` turned to `yaw`, the goal at `g`.
    fn state(o: [f64; 2], t: [f64; 2], yaw: f64, g: [f64; 2]) -> RobotState {
        let mut s = planar(o, t, g);
        s.tool_pose[shared::wire::pose::YAW] = yaw;
        s
    }

    #[test]
    fn the_heading_term_points_the_tool_along_the_objects_way_to_the_goal() {
        let ep = Episode {
            morphology: Morphology::midpoint(TaskId::VPush),
            shape: ShapeId(0),
            start: RobotState::ZERO,
            shaping: Shaping::Ours,
        };
        // Beside the object, 1.5 m off the line from it to the goal: the push direction is +x
        // (bearing 0), where the goal's bearing from the tool is atan(1.5 / 2) = 0.64 rad.
        let (o, t, g) = ([2.5, 2.5], [2.5, 1.0], [4.5, 2.5]);
        for yaw in [0.0, 0.3, -0.5, 2.0] {
            let p = VPush.progress(&ep, &state(o, t, yaw, g), 0.0, 0.0);
            assert!((p.a - f64::abs(yaw)).abs() < 1e-12, "yaw {yaw}: {p:?}");
        }
        // Turning toward the push direction pays 5 per rad.
        let before = VPush.progress(&ep, &state(o, t, 0.5, g), 0.0, 0.0);
        let after = VPush.progress(&ep, &state(o, t, 0.25, g), 0.0, 0.0);
        let r = VPush.intrinsic(&ep, before, after);
        assert!((r - HEADING_WEIGHT * 0.25).abs() < 1e-12, "{r}");
    }
}
