//! The four tasks of the paper, as data: one definition that every crate reads.
//!
//! A task is identified by [`TaskId`] and described by a [`TaskSpec`]: its morphology schema
//! ([`morphology`]), its object shape set ([`shape`]), how an observation is built from a
//! [`crate::wire::RobotState`] ([`observation`]), how an action becomes a command ([`action`]),
//! the limits of the thing being driven ([`franka`] for the arm) and its timing and disturbance
//! defaults. The numbers and their sources are listed in `docs/tasks.md` (the paper, or the
//! authors' reference implementation, marked *(ref)* in doc comments here); where this project
//! chose differently the doc comment says why.

pub mod action;
mod catch;
pub mod franka;
pub mod geometry;
pub mod joints;
pub mod morphology;
pub mod observation;
pub mod scoop;
pub mod shape;
pub mod success;
pub mod upush;
mod vpush;

use core::fmt;
use core::str::FromStr;

pub use morphology::{Morphology, MorphologyError, ParamSpec};
pub use shape::{ShapeId, ShapeKind, ShapeSpec};

pub use crate::limits::{
    ARM_PHYSICS_DT, CONTROL_PERIOD_NS, GRAVITY, MAX_ACTION, MAX_MORPHOLOGY, MAX_OBSERVATION,
};

/// One of the paper's four tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum TaskId {
    /// A basket catches a falling object (planar, gravity).
    Catch = 1,
    /// A V-shaped tool pushes an object into a goal (planar, friction).
    VPush = 2,
    /// A U-shaped tool on a Franka Panda pushes objects to a goal (table, friction).
    PandaUPush = 3,
    /// A scoop gripper lifts a small cube (3-D, gravity).
    Scoop = 4,
}

impl TaskId {
    /// All tasks, in the paper's order.
    pub const ALL: [TaskId; 4] = [
        TaskId::Catch,
        TaskId::VPush,
        TaskId::PandaUPush,
        TaskId::Scoop,
    ];

    /// The task with wire code `code` (the `#[repr(u8)]` value), if any.
    pub fn from_code(code: u8) -> Option<TaskId> {
        TaskId::ALL.into_iter().find(|t| *t as u8 == code)
    }

    /// The command-line name: `catch`, `vpush`, `panda-upush`, `scoop`.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Everything this project knows about the task.
    pub fn spec(self) -> &'static TaskSpec {
        match self {
            TaskId::Catch => &catch::SPEC,
            TaskId::VPush => &vpush::SPEC,
            TaskId::PandaUPush => &upush::SPEC,
            TaskId::Scoop => &scoop::SPEC,
        }
    }
}

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A task name that is not one of [`TaskId::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownTask;

impl fmt::Display for UnknownTask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown task (expected one of: catch, vpush, panda-upush, scoop)")
    }
}

impl core::error::Error for UnknownTask {}

impl FromStr for TaskId {
    type Err = UnknownTask;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TaskId::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or(UnknownTask)
    }
}

/// How the object is disturbed (a draw every [`Disturbance::interval`] of simulated time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DisturbanceKind {
    /// A velocity kick `N(0, sigma^2)` on the object's x velocity, m/s (Catch *(ref)*).
    VelocityKickX,
    /// A force `N(0, sigma^2)` per horizontal axis on the object's centre of mass, N.
    ForceXY,
    /// A force `N(0, sigma^2)` per axis (x, y, z) on the object's centre of mass, N.
    ForceXYZ,
}

/// The disturbance of a task: kind, the sigma used in training and the range of the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// What is disturbed.
    pub kind: DisturbanceKind,
    /// Sigma during training *(ref)*.
    pub train_sigma: f64,
    /// How often a new draw comes, s of simulated time, whatever the integrator's step: a kick
    /// at every multiple of it, or a force starting at every multiple of it. As the authors'
    /// world gives it *(ref)*: its physics step (Catch, VPush, Scoop) or its policy period
    /// (Panda-UPush), so the training world and the 1 ms hardware-in-the-loop world meet the same
    /// disturbance, draw for draw.
    pub interval: f64,
    /// How long each drawn force acts, s (`<= interval`; unused for a kick): the whole interval
    /// where the authors redraw it every physics step, one physics substep of theirs where they
    /// apply it once per action (Panda-UPush: PyBullet clears external forces after each
    /// substep).
    pub pulse: f64,
    /// The largest sigma of the paper's disturbance sweep (the sweep starts at 0).
    pub sweep_max_sigma: f64,
    /// Evenly spaced sigmas of the sweep, 0 and the largest included (the paper's figure: 10 for
    /// Catch and VPush, 9 for Scoop).
    pub sweep_points: u32,
}

/// How two touching surfaces' friction coefficients make the contact's, as the authors' engine
/// combines them *(ref)*.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionRule {
    /// Box2D: `sqrt(f1 f2)`.
    GeometricMean,
    /// Bullet: `f1 f2`.
    Product,
}

impl FrictionRule {
    /// The contact's coefficient for surfaces of coefficients `a` and `b`.
    pub fn combine(self, a: f64, b: f64) -> f64 {
        match self {
            FrictionRule::GeometricMean => libm::sqrt(a.max(0.0) * b.max(0.0)),
            FrictionRule::Product => a * b,
        }
    }
}

/// The surfaces' friction of a task's world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// How coefficients combine.
    pub rule: FrictionRule,
    /// The coefficient of the surface the object rests or slides on (table, plane) *(ref)*.
    pub floor: f64,
    /// The coefficient of the tool's surfaces *(ref)* (Scoop: ours, `docs/tasks.md`).
    pub tool: f64,
}

/// The time base of a task's simulation and policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Physics step of the training world (the kinematic fidelity), s. The hardware-in-the-loop
    /// world (the arm fidelity) steps every 1 ms control cycle instead ([`ARM_PHYSICS_DT`]).
    pub physics_dt: f64,
    /// Physics steps per policy action in the training world.
    pub steps_per_action: u32,
    /// Episode horizon in policy actions (training).
    pub horizon_actions: u32,
    /// Policy period in 1 kHz control cycles when the policy runs on the real-time path: the
    /// training action period rounded to whole milliseconds.
    pub period_cycles: u16,
}

impl Timing {
    /// The training world's policy period, s: its physics step times its steps per action.
    pub fn action_period(&self) -> f64 {
        self.physics_dt * self.steps_per_action as f64
    }
}

/// Everything this project knows about one task, as constants.
#[derive(Debug)]
pub struct TaskSpec {
    /// Which task.
    pub id: TaskId,
    /// The command-line name.
    pub name: &'static str,
    /// One line for `--help` and reports.
    pub summary: &'static str,
    /// The task's name in the paper (and its figures' data).
    pub paper_name: &'static str,
    /// The morphology parameters, in observation and blob order.
    pub morphology: &'static [ParamSpec],
    /// The object shapes `H`.
    pub shapes: &'static [ShapeSpec],
    /// The observation entries, in order.
    pub observation: &'static [observation::ObsField],
    /// The action entries, in order.
    pub actions: &'static [action::ActionSpec],
    /// What `RobotState::joints` holds, with limits.
    pub joints: &'static [joints::JointSpec],
    /// The disturbance on the object.
    pub disturbance: Disturbance,
    /// The surfaces' friction.
    pub contact: Contact,
    /// Time steps and policy period.
    pub timing: Timing,
    /// Default weight `w_E` of the MEE term in the reward; `0` is the "w/o MEE" ablation.
    pub mee_reward_weight: f64,
    /// Reward `r_suc` given on success.
    pub success_reward: f64,
    /// Weight `w'` of the caging score in the upper-level score of a design,
    /// `f = success + w' caging` *(ref)*, where an episode's caging score is the mean, over the
    /// steps in which the object is caged, of the reward's MEE term in the authors' units
    /// (`codesign`'s `Rules::mee_term`). MTBO's weight (the authors' `optimizer/mtbo.py`).
    pub score_mee_weight: f64,
    /// The weight `w'` of BO's and GA's searches (the authors' `optimizer/bo.py` and `ga.py`):
    /// MTBO's, but for Panda-UPush, whose baselines weigh the caging score twice as much.
    pub baseline_score_mee_weight: f64,
    /// Iterations of the upper-level search *(ref)*: about 50, 30 for Scoop.
    pub design_iterations: u32,
}

impl TaskSpec {
    /// Sigma number `k` of the disturbance sweep (`k < sweep_points`), rounded to 1e-9 so the
    /// grid reads as the paper's (0.3, not 0.30000000000000004).
    pub fn sweep_sigma(&self, k: u32) -> f64 {
        let d = &self.disturbance;
        let s = d.sweep_max_sigma * k as f64 / (d.sweep_points.max(2) - 1) as f64;
        libm::round(s * 1e9) / 1e9
    }

    /// The friction coefficient between the object of `shape` and the floor, as the world's
    /// contact makes it.
    pub fn floor_friction(&self, shape: &ShapeSpec) -> f64 {
        self.contact
            .rule
            .combine(self.contact.floor, shape.friction)
    }

    /// The shape with index `id`, if the task has it.
    pub fn shape(&self, id: ShapeId) -> Option<&'static ShapeSpec> {
        self.shapes.get(id.0 as usize)
    }

    /// The shape named by `s`: a shape name, or an index into the set.
    pub fn parse_shape(&self, s: &str) -> Option<ShapeId> {
        match s.parse::<u8>() {
            Ok(i) if (i as usize) < self.shapes.len() => Some(ShapeId(i)),
            _ => self.shape_by_name(s),
        }
    }

    /// The shape called `name`, if the task has it.
    pub fn shape_by_name(&self, name: &str) -> Option<ShapeId> {
        self.shapes
            .iter()
            .position(|s| s.name == name)
            .map(|i| ShapeId(i as u8))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_names_and_codes_round_trip() {
        for t in TaskId::ALL {
            assert_eq!(t.name().parse::<TaskId>(), Ok(t));
            assert_eq!(TaskId::from_code(t as u8), Some(t));
            assert_eq!(t.spec().id, t);
        }
        assert_eq!("pandaupush".parse::<TaskId>(), Err(UnknownTask));
        assert_eq!(TaskId::from_code(0), None);
        assert_eq!(TaskId::from_code(5), None);
    }

    #[test]
    fn layouts_fit_the_kernel_limits() {
        for t in TaskId::ALL {
            let s = t.spec();
            assert!(s.morphology.len() <= MAX_MORPHOLOGY, "{t}");
            assert!(s.observation.len() <= MAX_OBSERVATION, "{t}");
            assert!(s.actions.len() <= MAX_ACTION, "{t}");
            assert!(
                !s.shapes.is_empty() && s.shapes.len() <= u8::MAX as usize,
                "{t}"
            );
            // The real-time period is the training action period in whole milliseconds.
            let action_ms = s.timing.action_period() * 1000.0;
            assert!(
                (action_ms - s.timing.period_cycles as f64).abs() <= 0.5,
                "{t}: {action_ms}"
            );
        }
    }

    #[test]
    fn score_weights_are_those_of_the_reference() {
        // The authors' weights of the caging score: 0.1 Catch, 1.0 VPush, 0.15 Panda-UPush;
        // Scoop's term is not theirs (see scoop.rs), so neither is its weight.
        // BO and GA weigh Panda-UPush's by 0.3 (their bo.py and ga.py), the others as MTBO.
        let w = |t: TaskId| {
            let s = t.spec();
            (s.score_mee_weight, s.baseline_score_mee_weight)
        };
        assert_eq!(w(TaskId::Catch), (0.1, 0.1));
        assert_eq!(w(TaskId::VPush), (1.0, 1.0));
        assert_eq!(w(TaskId::PandaUPush), (0.15, 0.3));
        assert_eq!(w(TaskId::Scoop), (5.0, 5.0));
    }
}
