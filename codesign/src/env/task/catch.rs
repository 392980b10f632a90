//! Catch's rules *(ref)*: the intrinsic reward rewards the basket closing on the object's
//! predicted landing point and the action approaching the velocity that gets it there; success
//! is the object in the basket for 250 of the episode's actions (counted, not in a row, as the
//! authors count them), and lasts to the episode's end. With [`Shaping::Authors`] the intrinsic
//! reward is the authors' code's (`envs/ucatch_env.py`, `_compute_reward`; `sim/ucatch_sim.py`,
//! `setup`): the landing point fixed at the start, the basket's frame origin, and the desired
//! velocity in world units per second against the action in [-1, 1]. With
//! [`Shaping::InFlight`] it is ours while the object is in flight and nothing while it lies in
//! the basket; with [`Shaping::Rest`] ours in flight, and while the object lies in the basket
//! the basket's centre closing on the object and the action approaching rest; with
//! [`Shaping::AuthorsLanded`] ours in flight and the authors' while the object lies in the
//! basket; with [`Shaping::Still`] the rest form and, while the object lies in the basket, a
//! charge for the distance the basket travels.

use shared::wire::RobotState;

use super::{Episode, Evaluated, Progress, Rules, Shaping, TrainingDefaults};

/// Weight of the landing-gap progress (term a), per world unit *(ref)*.
pub const LANDING_WEIGHT: f64 = 1.0;
/// Weight of the action-error progress (term b), per unit of the action range *(ref)*.
pub const ACTION_WEIGHT: f64 = 1.0;
/// The still form's charge per world unit the basket travels while the object lies in it: the
/// landing gap's pay per world unit, so that a unit of drift undoes a unit of closing.
pub const TRAVEL_WEIGHT: f64 = LANDING_WEIGHT;

/// The distance (world units) the basket travels in one action at `action` (in [-1, 1]).
fn travel(action: f64) -> f64 {
    let spec = shared::task::TaskId::Catch.spec();
    action.abs() * spec.actions[0].scale * spec.timing.action_period()
}

/// The ballistic prediction: where the object reaches the basket's height, and when (s).
pub(crate) fn landing(s: &RobotState) -> (f64, f64) {
    let [x, y] = s.object_xy();
    let (vx, vy) = (s.object_twist[0], s.object_twist[1]);
    let g = shared::task::GRAVITY;
    let h = (y - s.tool_xy()[1]).max(0.0);
    let t = (vy + (vy * vy + 2.0 * g * h).sqrt()) / g;
    (x + vx * t, t)
}

/// What our shaping aims at in state `s`: the predicted landing x, the basket's centre x, and
/// the desired action (the landing gap over the time to land, in action units, in [-1, 1]).
pub(crate) fn aim(morphology: &shared::task::Morphology, s: &RobotState) -> (f64, f64, f64) {
    let (x_land, t_land) = landing(s);
    let centre = s.tool_xy()[0] + morphology.values()[0] / 2.0;
    let scale = shared::task::TaskId::Catch.spec().actions[0].scale;
    let v_des = ((x_land - centre) / t_land.max(1e-3)).clamp(-scale, scale) / scale;
    (x_land, centre, v_des)
}

/// The authors' fixed prediction, from the episode's start: the fall time to 5 units above the
/// basket's frame (their "+5 offset"), the landing x the object's start velocity reaches in it,
/// and the vertical velocity of a fall from the start to the frame's height *(ref)*.
pub(crate) fn authors_landing(start: &RobotState) -> (f64, f64) {
    let [x0, y0] = start.object_xy();
    let vx0 = start.object_twist[0];
    let y_frame = start.tool_xy()[1];
    let g = shared::task::GRAVITY;
    let fall = (2.0 * (y0 - (y_frame + 5.0)).max(0.0) / g).sqrt();
    (x0 + vx0 * fall, -(2.0 * g * (y0 - y_frame).max(0.0)).sqrt())
}

/// The authors' terms (see [`Catch::progress`]), in the first phase.
fn authors_progress(ep: &Episode, s: &RobotState, last_action: f64) -> Progress {
    let (x_land, vy_land) = authors_landing(&ep.start);
    let x = s.tool_xy()[0];
    let g = shared::task::GRAVITY;
    let t = ((vy_land - s.object_twist[1]).abs() / g).max(1e-3);
    let v_des = -(x - x_land) / t;
    Progress {
        a: (x_land - x).abs(),
        b: (v_des - last_action).abs(),
        c: 0.0,
    }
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
    // The rest form. Until 2026-12-24 ours throughout, whose landing prediction runs ahead of a
    // ball already in the basket and pays for carrying it on: a defect of ours, not the authors'
    // rule, which made the w/o MEE ablation harder (docs/tasks.md, Catch, "`r_int`, the
    // default", has the measurements).
    shaping: Shaping::Rest,
};

/// Catch.
pub struct Catch;

impl Rules for Catch {
    /// Ours: a = |landing x - basket centre| (the landing predicted from the object's state
    /// now), b = |desired action - last action|. While the object lies in the basket (the
    /// success rule's test), c = 1 and with [`Shaping::InFlight`] a = b = 0, with
    /// [`Shaping::Rest`] and [`Shaping::Still`] a = |object x - basket centre|, b = |last
    /// action|, with [`Shaping::AuthorsLanded`] the authors' a and b. The authors': a = |fixed
    /// landing x - basket frame x|, b = |desired vx (u/s) - last action|, the desired vx the
    /// frame's gap to the fixed landing over the time the object's vertical velocity takes to
    /// reach the fixed landing velocity.
    fn progress(&self, ep: &Episode, s: &RobotState, _mee: f64, last_action: f64) -> Progress {
        if ep.shaping == Shaping::Authors {
            return authors_progress(ep, s, last_action);
        }
        // Every form but ours and the authors' has a phase of its own while the object lies in
        // the basket.
        let (x_land, centre, v_des) = aim(&ep.morphology, s);
        if ep.shaping != Shaping::Ours && shared::task::success::catch_in_basket(&ep.morphology, s)
        {
            let (a, b) = match ep.shaping {
                Shaping::Rest | Shaping::Still => {
                    ((s.object_xy()[0] - centre).abs(), last_action.abs())
                }
                Shaping::AuthorsLanded => {
                    let p = authors_progress(ep, s, last_action);
                    (p.a, p.b)
                }
                _ => (0.0, 0.0),
            };
            return Progress { a, b, c: 1.0 };
        }
        Progress {
            a: (x_land - centre).abs(),
            b: (v_des - last_action).abs(),
            c: 0.0,
        }
    }

    /// The two terms' progress within a phase (`c`: in flight, 0, or lying in the basket, 1;
    /// ours has the first alone); nothing as the object lands in the basket or leaves it, so
    /// that each phase's terms start from the state the phase begins in. With
    /// [`Shaping::Still`], each action the object lies in the basket through also pays
    /// [`TRAVEL_WEIGHT`] per world unit the basket travels in it (`now.b`, its action).
    fn intrinsic(&self, ep: &Episode, prev: Progress, now: Progress) -> f64 {
        if prev.c != now.c {
            return 0.0;
        }
        let progress = LANDING_WEIGHT * (prev.a - now.a) + ACTION_WEIGHT * (prev.b - now.b);
        if ep.shaping == Shaping::Still && now.c == 1.0 {
            progress - TRAVEL_WEIGHT * travel(now.b)
        } else {
            progress
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use shared::task::{Morphology, ShapeId, TaskId};

    /// The object at `o` with velocity `v`, the basket's frame at `basket`.
    fn state(o: [f64; 2], v: [f64; 2], basket: [f64; 2]) -> RobotState {
        let mut s = RobotState::ZERO;
        (s.object_pose[0], s.object_pose[1]) = (o[0], o[1]);
        (s.object_twist[0], s.object_twist[1]) = (v[0], v[1]);
        (s.tool_pose[0], s.tool_pose[1]) = (basket[0], basket[1]);
        s
    }

    fn episode(start: RobotState, shaping: Shaping) -> Episode {
        Episode {
            morphology: Morphology::midpoint(TaskId::Catch),
            shape: ShapeId(0),
            start,
            shaping,
        }
    }

    #[test]
    fn the_authors_shaping_aims_the_basket_frame_at_a_landing_fixed_at_the_start() {
        let g = shared::task::GRAVITY;
        let start = state([-30.0, 50.0], [10.0, 0.0], [25.0, 5.0]);
        let ep = episode(start, Shaping::Authors);
        // Their numbers: a fall of sqrt(2 (50 - 10) / g) s to the landing x, and the vertical
        // velocity of a fall of 45 units.
        let x_land = -30.0 + 10.0 * (80.0 / g).sqrt();
        let vy_land = -(2.0 * g * 45.0).sqrt();
        let p = Catch.progress(&ep, &start, 0.0, 0.0);
        assert!((p.a - (25.0 - x_land)).abs() < 1e-12, "{p:?}");
        let v_des = -(25.0 - x_land) / (vy_land.abs() / g);
        assert!((p.b - v_des.abs()).abs() < 1e-12, "{p:?}");
        // Mid-fall, kicked to a faster vx: the landing does not move; the time left shrinks.
        let later = state([-10.0, 30.0], [14.0, -15.0], [10.0, 5.0]);
        let q = Catch.progress(&ep, &later, 0.0, -1.0);
        assert!((q.a - (10.0 - x_land)).abs() < 1e-12, "{q:?}");
        let v_des = -(10.0 - x_land) / ((vy_land + 15.0).abs() / g);
        assert!((q.b - (v_des + 1.0).abs()).abs() < 1e-12, "{q:?}");
        // Ours follows the object's state now: the kick moves its landing.
        let ours = episode(start, Shaping::Ours);
        let slow = Catch.progress(&ours, &later, 0.0, -1.0);
        let fast = Catch.progress(
            &ours,
            &state([-10.0, 30.0], [18.0, -15.0], [10.0, 5.0]),
            0.0,
            -1.0,
        );
        assert!(slow.a != fast.a, "{slow:?} {fast:?}");
        // Closing on the landing point pays in both forms.
        let nearer = state([-10.0, 30.0], [14.0, -15.0], [9.0, 5.0]);
        for ep in [ep, ours] {
            let r = Catch.intrinsic(
                &ep,
                Catch.progress(&ep, &later, 0.0, -1.0),
                Catch.progress(&ep, &nearer, 0.0, -1.0),
            );
            assert!(r > 0.0, "{:?}: {r}", ep.shaping);
        }
    }

    /// What `ep`'s intrinsic reward pays from `from` to `to`, each with its last action.
    fn pay(ep: &Episode, from: (&RobotState, f64), to: (&RobotState, f64)) -> f64 {
        Catch.intrinsic(
            ep,
            Catch.progress(ep, from.0, 0.0, from.1),
            Catch.progress(ep, to.0, 0.0, to.1),
        )
    }

    /// The phased forms' episode (the start of the authors' test), and its flight: the object
    /// falling, then the same moment with the basket one unit nearer its landing.
    fn phased(shaping: Shaping) -> (Episode, RobotState, RobotState) {
        let start = state([-30.0, 50.0], [10.0, 0.0], [25.0, 5.0]);
        (
            episode(start, shaping),
            state([-10.0, 30.0], [14.0, -15.0], [10.0, 5.0]),
            state([-10.0, 30.0], [14.0, -15.0], [9.0, 5.0]),
        )
    }

    /// The object lying in the midpoint basket (d0 = 7.5, its centre 3.75 right of the frame
    /// at `bx`), 1.25 right of its centre, rolling right with it.
    fn lying(bx: f64) -> RobotState {
        let s = state([bx + 5.0, 7.5], [12.0, 0.0], [bx, 5.0]);
        let midpoint = Morphology::midpoint(TaskId::Catch);
        assert!(shared::task::success::catch_in_basket(&midpoint, &s));
        s
    }

    /// `shaping` pays ours' reward in flight, to the bit, and nothing as the object lands in
    /// the basket or leaves it (the terms re-base); returns its episode.
    fn ours_in_flight(shaping: Shaping) -> Episode {
        let (ours, later, nearer) = phased(Shaping::Ours);
        let (ep, ..) = phased(shaping);
        let (a, b) = (
            pay(&ours, (&later, -1.0), (&nearer, -0.5)),
            pay(&ep, (&later, -1.0), (&nearer, -0.5)),
        );
        assert!(
            a > 0.0 && a.to_bits() == b.to_bits(),
            "{shaping:?}: {a} {b}"
        );
        assert_eq!(pay(&ep, (&later, 0.0), (&lying(10.0), 0.0)), 0.0);
        assert_eq!(pay(&ep, (&lying(10.0), 0.0), (&later, 0.0)), 0.0);
        ep
    }

    #[test]
    fn the_in_flight_shaping_is_ours_in_flight_and_silent_while_the_object_lies_in_the_basket() {
        let in_flight = ours_in_flight(Shaping::InFlight);
        // Rolling right with the basket: ours pays for the basket speeding after the object's
        // predicted landing, the in-flight form nothing, whatever the basket does.
        let (ours, ..) = phased(Shaping::Ours);
        let (from, to) = (lying(10.0), lying(10.2));
        assert!(pay(&ours, (&from, 0.3), (&to, 0.3)) != 0.0);
        for a in [-1.0, 0.0, 0.3, 1.0] {
            assert_eq!(pay(&in_flight, (&from, a), (&to, a)), 0.0, "action {a}");
        }
    }

    #[test]
    fn the_rest_shaping_pays_for_braking_under_a_lying_object_and_is_ours_in_flight() {
        let rest = ours_in_flight(Shaping::Rest);
        // Braking from 0.8 to 0.3 pays 0.5.
        let braking = pay(&rest, (&lying(10.0), 0.8), (&lying(10.0), 0.3));
        assert!((braking - 0.5).abs() < 1e-12, "{braking}");
        // The basket's centre moving under the ball pays what it closes.
        let under = state([15.0, 7.5], [12.0, 0.0], [10.5, 5.0]);
        let closing = pay(&rest, (&lying(10.0), 0.3), (&under, 0.3));
        assert!((closing - 0.5).abs() < 1e-12, "{closing}");
    }

    #[test]
    fn the_authors_landed_shaping_is_ours_in_flight_and_theirs_once_the_object_lies_in_the_basket()
    {
        let landed = ours_in_flight(Shaping::AuthorsLanded);
        let ((theirs, ..), (rest, ..)) = (phased(Shaping::Authors), phased(Shaping::Rest));
        // Carried right, away from the authors' fixed landing (x about -1.4, left of the frame
        // at 10): every step of the drift costs what it moves, as theirs, where a steady action
        // costs ours' rest form nothing.
        for bx in [10.0, 14.0, 18.0] {
            let (from, to) = ((&lying(bx), 0.3), (&lying(bx + 0.2), 0.3));
            let d = pay(&landed, from, to);
            assert_eq!(d.to_bits(), pay(&theirs, from, to).to_bits());
            assert!(d < -0.19, "at {bx}: {d}");
            assert_eq!(pay(&rest, from, to), 0.0);
        }
    }

    #[test]
    fn the_still_shaping_charges_a_basket_drifting_under_a_lying_object_and_is_the_rest_form_else()
    {
        let still = ours_in_flight(Shaping::Still);
        let (rest, ..) = phased(Shaping::Rest);
        // Carried right at a steady action of 0.3: the rest form pays nothing, the still form
        // charges the 0.3 x 20 u/s x 1/60 s = 0.1 world units the basket travels, at every step.
        for bx in [10.0, 14.0, 18.0] {
            let (from, to) = ((&lying(bx), 0.3), (&lying(bx + 0.1), 0.3));
            assert_eq!(pay(&rest, from, to), 0.0);
            let d = pay(&still, from, to);
            assert!((d + 0.1).abs() < 1e-12, "at {bx}: {d}");
        }
        // At rest under the ball it is the rest form, to the bit: braking pays, standing costs
        // nothing.
        for (a, b) in [(0.8, 0.0), (0.0, 0.0)] {
            let (from, to) = ((&lying(10.0), a), (&lying(10.0), b));
            assert_eq!(
                pay(&still, from, to).to_bits(),
                pay(&rest, from, to).to_bits()
            );
        }
    }
}
