//! Each task's verdict rules, each with a case just inside and just outside its threshold.

use shared::task::geometry::Basket;
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

use super::{CATCH_HOLD_STEPS, Judge, SCOOP_LIFT, UPUSH_GOAL_RADIUS, VPUSH_GOAL_RADIUS, Verdict};

fn judge(task: TaskId, horizon: u32, start: &RobotState) -> Judge {
    Judge::new(task, Morphology::midpoint(task), ShapeId(0), horizon, start)
}

/// A planar state: object at `o`, tool at `t`, goal at `g`.
pub(super) fn planar(o: [f64; 2], t: [f64; 2], g: [f64; 2]) -> RobotState {
    let mut s = RobotState::ZERO;
    (s.object_pose[0], s.object_pose[1]) = (o[0], o[1]);
    (s.tool_pose[0], s.tool_pose[1]) = (t[0], t[1]);
    (s.goal[0], s.goal[1]) = (g[0], g[1]);
    s
}

fn once(task: TaskId, s: &RobotState) -> Verdict {
    judge(task, 1000, s).judge(s)
}

#[test]
fn vpush_succeeds_just_inside_its_goal_radius_and_not_just_outside() {
    let (g, t) = ([4.5, 2.5], [1.0, 1.0]);
    let inside = once(
        TaskId::VPush,
        &planar([4.5 - VPUSH_GOAL_RADIUS + 1e-3, 2.5], t, g),
    );
    assert!(inside.success && !inside.terminated, "{inside:?}");
    let outside = once(
        TaskId::VPush,
        &planar([4.5 - VPUSH_GOAL_RADIUS - 1e-3, 2.5], t, g),
    );
    assert!(!outside.success && !outside.terminated, "{outside:?}");
    // Success does not end the episode and lasts to its end, even once the object leaves.
    let mut j = judge(TaskId::VPush, 1000, &planar([4.5, 2.5], t, g));
    assert!(j.judge(&planar([4.5, 2.5], t, g)).success);
    let v = j.judge(&planar([2.0, 2.5], t, g));
    assert!(v.success && !v.terminated, "{v:?}");
}

#[test]
fn panda_upush_succeeds_just_inside_its_goal_radius_and_not_just_outside() {
    let (g, t) = ([0.5, 0.0], [0.4, 0.25]);
    let inside = once(
        TaskId::PandaUPush,
        &planar([0.5, UPUSH_GOAL_RADIUS - 1e-4], t, g),
    );
    assert!(inside.success && !inside.terminated, "{inside:?}");
    let outside = once(
        TaskId::PandaUPush,
        &planar([0.5, UPUSH_GOAL_RADIUS + 1e-4], t, g),
    );
    assert!(!outside.success && !outside.terminated, "{outside:?}");
    // Success does not end the episode and lasts to its end, even once the object leaves.
    let mut j = judge(TaskId::PandaUPush, 500, &planar([0.5, 0.0], t, g));
    assert!(j.judge(&planar([0.5, 0.0], t, g)).success);
    let v = j.judge(&planar([0.5, 0.2], t, g));
    assert!(v.success && !v.terminated, "{v:?}");
}

#[test]
fn the_pushing_tasks_end_just_outside_their_workspace() {
    // VPush: [0, 5]^2 for object and tool.
    let g = [4.5, 2.5];
    assert!(!once(TaskId::VPush, &planar([4.99, 1.0], [1.0, 1.0], g)).terminated);
    assert!(once(TaskId::VPush, &planar([5.01, 1.0], [1.0, 1.0], g)).terminated);
    assert!(once(TaskId::VPush, &planar([2.0, 1.0], [-0.01, 1.0], g)).terminated);
    // Panda-UPush: x in [0.2, 0.75], y in [-0.4, 0.4].
    let g = [0.5, -0.3];
    assert!(!once(TaskId::PandaUPush, &planar([0.74, 0.0], [0.4, 0.2], g)).terminated);
    assert!(once(TaskId::PandaUPush, &planar([0.76, 0.0], [0.4, 0.2], g)).terminated);
    assert!(once(TaskId::PandaUPush, &planar([0.5, 0.0], [0.4, 0.41], g)).terminated);
}

#[test]
fn catch_succeeds_after_exactly_its_hold_count_in_the_basket_counted_over_the_episode() {
    let m = Morphology::midpoint(TaskId::Catch);
    let d0 = m.values()[0];
    let basket = [25.0, 5.0];
    // The object just above the basket's bottom plate, between its walls.
    let inside = planar([basket[0] + d0 / 2.0, basket[1] + 1.0], basket, [0.0, 0.0]);
    let rel = [d0 / 2.0, 1.0];
    let poly = Basket::from_values(m.values()).polygon();
    assert!(
        shared::planar::point_in_polygon(rel, &poly),
        "the test's state is in the basket"
    );
    let away = planar([0.0, 40.0], basket, [0.0, 0.0]);
    let mut j = judge(TaskId::Catch, 10_000, &inside);
    for k in 1..CATCH_HOLD_STEPS {
        assert!(!j.judge(&inside).success, "success after {k} actions");
    }
    let v = j.judge(&inside);
    assert!(v.success && !v.terminated, "{v:?}");
    // Success lasts to the episode's end, even once the object leaves.
    assert!(j.judge(&away).success);
    // The count runs over the episode, as the authors': actions out of the basket pause it and
    // do not reset it.
    let mut j = judge(TaskId::Catch, 10_000, &inside);
    for _ in 1..CATCH_HOLD_STEPS - 1 {
        j.judge(&inside);
    }
    for _ in 0..5 {
        assert!(!j.judge(&away).success);
    }
    assert!(!j.judge(&inside).success, "one short");
    assert!(j.judge(&inside).success);
}

#[test]
fn catch_ends_just_outside_its_world() {
    let basket = [25.0, 5.0];
    assert!(!once(TaskId::Catch, &planar([39.9, 30.0], basket, [0.0, 0.0])).terminated);
    assert!(once(TaskId::Catch, &planar([40.1, 30.0], basket, [0.0, 0.0])).terminated);
    assert!(once(TaskId::Catch, &planar([0.0, 60.1], basket, [0.0, 0.0])).terminated);
}

#[test]
fn scoop_succeeds_lifted_just_high_enough_in_time_and_only_while_the_cube_stays_up() {
    let mut start = RobotState::ZERO;
    start.object_pose[2] = 0.015;
    let at = |dz: f64| {
        let mut s = start;
        s.object_pose[2] += dz;
        s
    };
    // The policy runs at 100 Hz: action 100 ends at 1.0 s, the last instant a lift counts.
    let mut j = judge(TaskId::Scoop, 200, &start);
    assert!(!j.judge(&at(SCOOP_LIFT - 1e-4)).success);
    let v = j.judge(&at(SCOOP_LIFT + 1e-4));
    assert!(v.success && !v.terminated, "{v:?}");
    // Held up: still a success; dropped: not, and the episode ends.
    assert!(j.judge(&at(SCOOP_LIFT + 1e-3)).success);
    let v = j.judge(&at(0.0));
    assert!(!v.success && v.terminated, "{v:?}");
    // Lifted at 1.0 s: counts; first lifted at 1.01 s: too late.
    let mut j = judge(TaskId::Scoop, 200, &start);
    for _ in 1..100 {
        j.judge(&at(0.0));
    }
    assert!(j.judge(&at(SCOOP_LIFT + 1e-4)).success);
    let mut j = judge(TaskId::Scoop, 200, &start);
    for _ in 1..101 {
        j.judge(&at(0.0));
    }
    let v = j.judge(&at(SCOOP_LIFT + 1e-4));
    assert!(!v.success && !v.terminated, "{v:?}");
}

#[test]
fn every_task_is_truncated_at_its_horizon_and_not_before() {
    for task in TaskId::ALL {
        let s = match task {
            TaskId::Catch => planar([0.0, 40.0], [25.0, 5.0], [0.0, 0.0]),
            TaskId::VPush => planar([2.0, 2.0], [1.0, 1.0], [4.5, 2.5]),
            TaskId::PandaUPush => planar([0.5, 0.0], [0.4, 0.2], [0.5, -0.3]),
            TaskId::Scoop => RobotState::ZERO,
        };
        let mut j = judge(task, 3, &s);
        assert!(!j.judge(&s).truncated, "{task}");
        assert!(!j.judge(&s).truncated, "{task}");
        assert!(j.judge(&s).truncated, "{task}");
    }
}
