//! Scoop's rules: the intrinsic reward is the authors' dense one *(ref)* in our units, less the
//! terms [`Scoop::intrinsic`] names (approach the cube with the tips, get them below it, lift
//! it); success is the cube lifted at least 0.06 m within 1.0 s *(paper)* and still that
//! high at the episode's end, 1.0 s later (the reference's 100 steps held up). The episode does
//! not end at the lift: holding the cube caged keeps earning the MEE term, and the hold is part
//! of the rule.

use shared::planar::{distance_to_segment, point_in_polygon};
use shared::task::geometry::{SCOOP_PLATE_THICKNESS, SCOOP_TIP_SEGMENTS, ScoopTip};
use shared::task::observation::scoop_relative;
use shared::wire::RobotState;

use super::{Episode, Evaluated, Progress, Rules, Shaping, TrainingDefaults};

/// The reference's Scoop world is ours scaled by 10 (its gripper is loaded at `globalScaling`
/// 10, its cube's half side is 0.1-0.2 and its lift goal 0.6, the paper's 0.01-0.02 m and
/// 0.06 m), so a weight per its length unit is ten times that weight per m.
const REFERENCE_LENGTHS_PER_M: f64 = 10.0;

/// Weight of the lift progress (term a), per m: the reference's 50 per its unit *(ref)*.
pub const LIFT_WEIGHT: f64 = 50.0 * REFERENCE_LENGTHS_PER_M;
/// Weight of the tips' approach to the cube (term b), per m: the reference's 0.1 *(ref)*.
pub const APPROACH_WEIGHT: f64 = 0.1 * REFERENCE_LENGTHS_PER_M;
/// Weight of the cube's height above the tips (term c), per m: the reference's 1.0 *(ref)*.
pub const UNDER_WEIGHT: f64 = 1.0 * REFERENCE_LENGTHS_PER_M;

/// The task's training defaults (`docs/tasks.md`, "Lower level: the learner").
pub const TRAINING: TrainingDefaults = TrainingDefaults {
    // Default training steps.
    steps: 1_000_000,
    // Default learning rate (CleanRL's).
    learning_rate: 3e-4,
    // Observation and reward normalisation on, where the authors have none: CleanRL's. Without
    // it, on the lift-alone reward before the authors' dense one, three seeds learnt less on
    // every seed that learnt (w/ MEE 0.201 against 0.557 with it, BENCHMARKS.md, "Scoop on the
    // authors' raw observations and rewards"); not measured on the dense reward.
    normalize: true,
    // The final checkpoint stands for a run (ours: the authors' Scoop model files do not say which
    // of a run's models they are).
    evaluated: Evaluated::Final,
    // The task has one form of its intrinsic reward.
    shaping: Shaping::Ours,
};

/// Scoop.
pub struct Scoop;

impl Rules for Scoop {
    /// a: minus the cube's height; b: the tips' mean distance to the cube; c: the cube's centre
    /// above the tips' mean lowest point (all m, the tips' surfaces, as the reference's closest
    /// points between its bodies).
    fn progress(&self, ep: &Episode, s: &RobotState, _mee: f64, _last: f64) -> Progress {
        let tips = Tips::of(ep, s);
        Progress {
            a: -s.object_z(),
            b: 0.5 * (tips.to_cube(&tips.right) + tips.to_cube(&tips.left)),
            c: s.object_z() - 0.5 * (tips.lowest(&tips.right) + tips.lowest(&tips.left)),
        }
    }

    /// The reference's terms *(ref)*: lift, approach, and the tips going under the cube. Not
    /// taken: its tip-gap term (50 per its unit for closing the tips while they are below the
    /// cube's centre and for opening them while above), which is no potential difference: every
    /// open-close cycle pays, and two 1 M-step seeds learnt that and never lifted; its
    /// base-approach term (0.001 per its unit, 0.01 per m: under 0.001 an episode); and its
    /// penalties for bodies sunk 1-2 mm into each other, an allowance of Bullet's soft contacts
    /// that ours has no counterpart of (`docs/tasks.md`, Scoop, reward).
    fn intrinsic(&self, _ep: &Episode, prev: Progress, now: Progress) -> f64 {
        LIFT_WEIGHT * (prev.a - now.a)
            + APPROACH_WEIGHT * (prev.b - now.b)
            + UNDER_WEIGHT * (now.c - prev.c)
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

/// The tips and the cube in the gripper frame (x across, z up) of one state.
struct Tips {
    /// The right tip's centre line, base first.
    right: [[f64; 2]; SCOOP_TIP_SEGMENTS + 1],
    /// The left tip's, the right's mirror image.
    left: [[f64; 2]; SCOOP_TIP_SEGMENTS + 1],
    /// The cube's outline.
    cube: [[f64; 2]; 4],
    /// The wrist pitch, rad.
    pitch: f64,
    /// The gripper's height, m.
    z: f64,
}

impl Tips {
    fn of(ep: &Episode, s: &RobotState) -> Tips {
        let tip = ScoopTip::from_values(ep.morphology.values());
        let right = tip.polyline(s.joints[2], s.joints[3]);
        let left = right.map(|[x, z]| [-x, z]);
        let half = shared::task::TaskId::Scoop
            .spec()
            .shape(ep.shape)
            .map_or(0.0, |sh| sh.kind.min_support());
        let c = scoop_relative(s);
        // The cube turned by its pitch relative to the gripper's, in the frame's sense.
        let turn = s.tool_pitch() - s.object_pitch();
        let (cos, sin) = (turn.cos(), turn.sin());
        let cube = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]].map(|[u, v]| {
            let (u, v) = (u * half, v * half);
            [c[0] + cos * u - sin * v, c[1] + sin * u + cos * v]
        });
        Tips {
            right,
            left,
            cube,
            pitch: s.tool_pitch(),
            z: s.tool_z(),
        }
    }

    /// The distance from the tip's surface to the cube's, 0 in contact.
    fn to_cube(&self, tip: &[[f64; 2]]) -> f64 {
        if tip.iter().any(|&p| point_in_polygon(p, &self.cube)) {
            return 0.0;
        }
        // Between a polyline and a convex polygon apart: the least of every vertex's distance to
        // the other's edges.
        let mut d = f64::INFINITY;
        for &p in tip {
            for k in 0..4 {
                d = d.min(distance_to_segment(p, self.cube[k], self.cube[(k + 1) % 4]));
            }
        }
        for seg in tip.windows(2) {
            for &corner in &self.cube {
                d = d.min(distance_to_segment(corner, seg[0], seg[1]));
            }
        }
        (d - 0.5 * SCOOP_PLATE_THICKNESS).max(0.0)
    }

    /// The world height of the tip's lowest point, m.
    fn lowest(&self, tip: &[[f64; 2]]) -> f64 {
        // Gripper frame to world: the pitch turns x toward -z.
        let (c, s) = (self.pitch.cos(), self.pitch.sin());
        let low = tip
            .iter()
            .map(|p| -s * p[0] + c * p[1])
            .fold(f64::INFINITY, f64::min);
        self.z + low - 0.5 * SCOOP_PLATE_THICKNESS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::task::{Morphology, ShapeId, TaskId};

    const OPENING: f64 = 0.09;
    const LENGTH: f64 = 0.03;
    const CURVATURE: f64 = 10.0;

    fn episode() -> Episode {
        Episode {
            morphology: Morphology::new(TaskId::Scoop, &[LENGTH, CURVATURE]).unwrap(),
            // The smallest cube, half side 0.010 m.
            shape: ShapeId(0),
            start: RobotState::ZERO,
            shaping: crate::env::task::Shaping::Ours,
        }
    }

    /// The gripper at height `z`, level, its fingers `OPENING` apart and unflexed, the cube's
    /// centre at `cube` (x, z).
    fn state(z: f64, cube: [f64; 2]) -> RobotState {
        let mut s = RobotState::ZERO;
        s.tool_pose[2] = z;
        s.object_pose[0] = cube[0];
        s.object_pose[2] = cube[1];
        s.joints[2] = OPENING;
        s
    }

    /// How far each unflexed tip bends inward over its length, and how far down it reaches.
    fn bend() -> (f64, f64) {
        let psi = CURVATURE * LENGTH;
        ((1.0 - psi.cos()) / CURVATURE, psi.sin() / CURVATURE)
    }

    #[test]
    fn the_tips_lowest_point_follows_their_arcs() {
        let (_, down) = bend();
        let t = Tips::of(&episode(), &state(0.2, [0.0, 0.0]));
        let low = 0.2 - down - 0.5 * SCOOP_PLATE_THICKNESS;
        assert!((t.lowest(&t.right) - low).abs() < 1e-12);
        assert!((t.lowest(&t.left) - low).abs() < 1e-12);
    }

    #[test]
    fn a_tip_is_as_far_from_the_cube_as_its_inner_end_from_the_cube_side() {
        let (inward, down) = bend();
        let end_z = 0.2 - down;
        let t = Tips::of(&episode(), &state(0.2, [0.0, end_z]));
        let far = 0.5 * OPENING - inward - 0.010 - 0.5 * SCOOP_PLATE_THICKNESS;
        assert!((t.to_cube(&t.right) - far).abs() < 1e-12);
        assert!((t.to_cube(&t.left) - far).abs() < 1e-12);
        // The cube against the right tip: no distance left on that side.
        let t = Tips::of(
            &episode(),
            &state(0.2, [0.5 * OPENING - inward - 0.010, end_z]),
        );
        assert_eq!(t.to_cube(&t.right), 0.0);
        assert!(t.to_cube(&t.left) > 2.0 * far);
    }

    #[test]
    fn lifting_approaching_and_getting_under_the_cube_pay_and_are_potential_differences() {
        let p = |a: f64, b: f64, c: f64| Progress { a, b, c };
        let ep = episode();
        let lift = Scoop.intrinsic(&ep, p(0.0, 0.0, 0.0), p(-0.01, 0.0, 0.0));
        assert!((lift - LIFT_WEIGHT * 0.01).abs() < 1e-12);
        let approach = Scoop.intrinsic(&ep, p(0.0, 0.02, 0.0), p(0.0, 0.0, 0.0));
        assert!((approach - APPROACH_WEIGHT * 0.02).abs() < 1e-12);
        let under = Scoop.intrinsic(&ep, p(0.0, 0.0, -0.01), p(0.0, 0.0, 0.01));
        assert!((under - UNDER_WEIGHT * 0.02).abs() < 1e-12);
        // Any path back to where it started earns nothing: no cycle pays.
        let (x, y, z) = (
            p(0.0, 0.03, -0.02),
            p(-0.02, 0.0, 0.01),
            p(-0.05, 0.01, 0.0),
        );
        let cycle =
            Scoop.intrinsic(&ep, x, y) + Scoop.intrinsic(&ep, y, z) + Scoop.intrinsic(&ep, z, x);
        assert!(cycle.abs() < 1e-12, "{cycle}");
    }
}
