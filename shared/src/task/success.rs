//! Every task's success, termination and truncation rules (`docs/tasks.md`): the verdict on the
//! state reached by each policy action. One definition for training, evaluation and the
//! runtime, which judges the robot's states as the episode goes and reports the outcome.
//! Plain data, no allocation.

use core::f64::consts::PI;

use crate::planar::{distance_to_segment, point_in_polygon};
use crate::task::geometry::Basket;
use crate::task::{Morphology, ShapeId, TaskId};
use crate::wire::RobotState;

/// Catch: actions the object must spend in the basket *(ref)*, counted over the episode as the
/// authors' `num_end_steps` is (not a run of them).
pub const CATCH_HOLD_STEPS: u32 = 250;
/// Catch: slack around the basket polygon for "inside" *(ref)*, world units.
pub const CATCH_SLACK: f64 = 2.0;
/// Catch: the world's x bounds, world units *(ref)*.
pub const CATCH_X_BOUNDS: (f64, f64) = (-40.0, 40.0);
/// Catch: the world's y bounds, world units *(ref)*.
const CATCH_Y_BOUNDS: (f64, f64) = (0.0, 60.0);
/// Catch: the table's top surface, y *(ref)*.
pub const CATCH_TABLE_TOP: f32 = 4.5;
/// Catch: how close above the table top the object's bottom counts as on the table, world
/// units.
const CATCH_ON_TABLE: f64 = 0.05;
/// VPush: success radius around the goal *(ref)*, m.
pub const VPUSH_GOAL_RADIUS: f64 = 0.4;
/// VPush: the workspace's side, m *(ref)*: both tool and object stay in [0, 5]^2.
const VPUSH_WORKSPACE: f64 = 5.0;
/// Panda-UPush: success radius around the goal *(ref)*, m.
pub const UPUSH_GOAL_RADIUS: f64 = 0.05;
/// Panda-UPush: the workspace *(ref)*: x in [0.2, 0.75] m, y in [-0.4, 0.4] m for tool and
/// object.
pub const UPUSH_X_BOUNDS: (f64, f64) = (0.2, 0.75);
/// See [`UPUSH_X_BOUNDS`].
pub const UPUSH_Y_BOUNDS: (f64, f64) = (-0.4, 0.4);
/// Scoop: the lift that counts as success *(paper)*, m.
pub const SCOOP_LIFT: f64 = crate::task::scoop::SUCCESS_LIFT;
/// Scoop: how far the cube may drift from the gripper's axis, m, before it counts as lost.
const SCOOP_LOST: f64 = 0.2;

/// A task's verdict on a state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Verdict {
    /// The task's success rule holds (held since it first did; Scoop: while the cube, lifted in
    /// time, stays up).
    pub success: bool,
    /// The episode ends here (the object lost or dropped, out of the world, ...).
    pub terminated: bool,
    /// The episode is cut here (the horizon).
    pub truncated: bool,
}

/// What a task's rules remember along an episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JudgeState {
    /// Policy actions taken.
    pub t: u32,
    /// The horizon was reached with the last action.
    pub at_horizon: bool,
    /// Catch: actions so far with the object in the basket.
    pub held: u32,
    /// Scoop: the cube's height at the start.
    pub start_z: f64,
    /// The success rule fired (success lasts to the end of the episode, except Scoop's, whose
    /// cube must still be up then).
    pub succeeded: bool,
}

/// The rules of one episode, applied to the state after every policy action.
#[derive(Clone, Debug)]
pub struct Judge {
    task: TaskId,
    morphology: Morphology,
    shape: ShapeId,
    horizon: u32,
    state: JudgeState,
}

impl Judge {
    /// The rules of an episode of `task` with this design and shape, starting in `start`,
    /// truncated after `horizon` policy actions (`u32::MAX`: never).
    pub fn new(
        task: TaskId,
        morphology: Morphology,
        shape: ShapeId,
        horizon: u32,
        start: &RobotState,
    ) -> Judge {
        Judge {
            task,
            morphology,
            shape,
            horizon,
            state: JudgeState {
                start_z: start.object_z(),
                ..JudgeState::default()
            },
        }
    }

    /// The verdict on the state reached by one more policy action.
    pub fn judge(&mut self, s: &RobotState) -> Verdict {
        let j = &mut self.state;
        j.t = j.t.saturating_add(1);
        j.at_horizon = j.t >= self.horizon;
        match self.task {
            TaskId::Catch => catch(&self.morphology, self.shape, j, s),
            TaskId::VPush => vpush(j, s),
            TaskId::PandaUPush => upush(j, s),
            TaskId::Scoop => scoop(j, s),
        }
    }

    /// What the rules remember so far.
    pub fn state(&self) -> &JudgeState {
        &self.state
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    libm::hypot(a[0] - b[0], a[1] - b[1])
}

fn within(v: f64, (lo, hi): (f64, f64)) -> bool {
    (lo..=hi).contains(&v)
}

/// Whether the planar point `p` (tool or object, m) is inside a pushing task's workspace, which
/// both must stay in (VPush: [0, 5]^2; Panda-UPush: [`UPUSH_X_BOUNDS`] x [`UPUSH_Y_BOUNDS`]);
/// the other tasks have none.
pub fn in_workspace(task: TaskId, p: [f64; 2]) -> bool {
    match task {
        TaskId::VPush => {
            within(p[0], (0.0, VPUSH_WORKSPACE)) && within(p[1], (0.0, VPUSH_WORKSPACE))
        }
        TaskId::PandaUPush => within(p[0], UPUSH_X_BOUNDS) && within(p[1], UPUSH_Y_BOUNDS),
        TaskId::Catch | TaskId::Scoop => true,
    }
}

/// Catch: the object's centre in the basket's polygon or within [`CATCH_SLACK`] of it, as the
/// authors test it (`sim/ucatch_sim.py`, `check_end_condition`).
pub fn catch_in_basket(morphology: &Morphology, s: &RobotState) -> bool {
    let (o, t) = (s.object_xy(), s.tool_xy());
    let b = Basket::from_values(morphology.values());
    let rel = [o[0] - t[0], o[1] - t[1]];
    let poly = b.polygon();
    point_in_polygon(rel, &poly)
        || (0..4).any(|i| distance_to_segment(rel, poly[i], poly[(i + 1) % 4]) <= CATCH_SLACK)
}

/// In the basket for [`CATCH_HOLD_STEPS`] actions of the episode (the authors count them and
/// never reset the count, `envs/ucatch_env.py`); ends on the table or out of the world.
fn catch(morphology: &Morphology, shape: ShapeId, j: &mut JudgeState, s: &RobotState) -> Verdict {
    let o = s.object_xy();
    let inside = catch_in_basket(morphology, s);
    j.held += u32::from(inside);
    j.succeeded |= j.held >= CATCH_HOLD_STEPS;
    let shape = TaskId::Catch.spec().shapes[shape.0 as usize];
    let bottom = o[1] - shape.kind.support(s.object_yaw(), -PI / 2.0);
    let on_table = !inside && bottom <= CATCH_TABLE_TOP as f64 + CATCH_ON_TABLE;
    let out = !within(o[0], CATCH_X_BOUNDS) || !within(o[1], CATCH_Y_BOUNDS);
    Verdict {
        success: j.succeeded,
        terminated: on_table || out,
        truncated: j.at_horizon,
    }
}

/// The object within [`VPUSH_GOAL_RADIUS`] of the goal; leaving the workspace ends the task
/// (ours; the authors cut the episode there and Stable-Baselines3 bootstraps, which makes
/// leaving cost the learner nothing).
fn vpush(j: &mut JudgeState, s: &RobotState) -> Verdict {
    let (o, t) = (s.object_xy(), s.tool_xy());
    j.succeeded |= dist(o, s.goal_xy()) < VPUSH_GOAL_RADIUS;
    let inside = |p| in_workspace(TaskId::VPush, p);
    Verdict {
        success: j.succeeded,
        terminated: !inside(o) || !inside(t),
        truncated: j.at_horizon,
    }
}

/// The object within [`UPUSH_GOAL_RADIUS`] of the goal; leaving the workspace ends the task
/// (ours, as VPush's).
fn upush(j: &mut JudgeState, s: &RobotState) -> Verdict {
    let (o, t) = (s.object_xy(), s.tool_xy());
    j.succeeded |= dist(o, s.goal_xy()) < UPUSH_GOAL_RADIUS;
    let inside = |p| in_workspace(TaskId::PandaUPush, p);
    Verdict {
        success: j.succeeded,
        terminated: !inside(o) || !inside(t),
        truncated: j.at_horizon,
    }
}

/// Lifted by [`SCOOP_LIFT`] within [`crate::task::scoop::LIFT_WITHIN`], and still up; a cube
/// dropped after its lift or drifted off the gripper's axis ends the episode.
fn scoop(j: &mut JudgeState, s: &RobotState) -> Verdict {
    let up = s.object_z() - j.start_z >= SCOOP_LIFT;
    let period = TaskId::Scoop.spec().timing.action_period();
    let in_time = j.t as f64 * period <= crate::task::scoop::LIFT_WITHIN + 1e-9;
    j.succeeded |= up && in_time;
    let [x, y] = s.object_xy();
    let lost = x.abs() > SCOOP_LOST || y.abs() > SCOOP_LOST;
    // Lifted in time, then dropped: the rule can no longer hold.
    let dropped = j.succeeded && !up;
    Verdict {
        success: j.succeeded && up,
        terminated: lost || dropped,
        truncated: j.at_horizon,
    }
}
