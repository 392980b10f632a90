//! The real objective: a design and a shape scored by rollouts of the trained universal policy,
//! `f(d, h) = w success + (1 - w) mean MEE` with the task's `w`
//! ([`shared::task::TaskSpec::score_success_weight`]), or `f = success` without MEE.

use shared::task::{Morphology, ShapeId, TaskId};

use super::{Objective, Outcome};
use crate::env::task::TaskEnvConfig;
use crate::eval::{Policy, evaluate};

/// Episodes per query when not told otherwise; the authors roll 20 (`docs/tasks.md`), and this
/// default is half that for speed.
pub const EPISODES_PER_QUERY: usize = 10;

/// Episodes of the final re-evaluation of the best design (docs/tasks.md).
pub const REEVALUATION_EPISODES: usize = 25;

/// The design in physical units of a point `u` of the unit cube (clamped into the bounds, so
/// rounding never leaves them).
pub fn design_values(task: TaskId, u: &[f64]) -> Vec<f64> {
    task.spec()
        .morphology
        .iter()
        .zip(u)
        .map(|(p, v)| p.from_unit(*v).clamp(p.lower, p.upper))
        .collect()
}

/// The unit-cube point of physical design values.
pub fn design_unit(task: TaskId, values: &[f64]) -> Vec<f64> {
    task.spec()
        .morphology
        .iter()
        .zip(values)
        .map(|(p, v)| p.to_unit(*v))
        .collect()
}

/// Rollouts of a policy in the task's training world.
pub struct RolloutObjective<'a> {
    /// The policy.
    pub policy: &'a dyn Policy,
    /// The world: task, disturbance, horizon, reward weights (morphology and shape are set per
    /// query).
    pub world: TaskEnvConfig,
    /// Episodes per query.
    pub episodes: usize,
    /// Weight of the success rate in the score (1 without MEE).
    pub success_weight: f64,
}

impl<'a> RolloutObjective<'a> {
    /// The objective of `task` with its score weight, or success alone when `with_mee` is false.
    pub fn new(
        policy: &'a dyn Policy,
        world: TaskEnvConfig,
        episodes: usize,
        with_mee: bool,
    ) -> RolloutObjective<'a> {
        let success_weight = if with_mee {
            world.task.spec().score_success_weight
        } else {
            1.0
        };
        RolloutObjective {
            policy,
            world,
            episodes,
            success_weight,
        }
    }

    fn task(&self) -> TaskId {
        self.world.task
    }
}

impl Objective for RolloutObjective<'_> {
    fn dims(&self) -> usize {
        self.task().spec().morphology.len()
    }

    fn shapes(&self) -> usize {
        self.task().spec().shapes.len()
    }

    fn valid(&self, design: &[f64]) -> bool {
        Morphology::new(self.task(), &design_values(self.task(), design)).is_ok()
    }

    fn fallback_design(&self) -> Vec<f64> {
        design_unit(self.task(), Morphology::midpoint(self.task()).values())
    }

    fn evaluate(&self, design: &[f64], shape: usize, seed: u64) -> Outcome {
        let mut world = self.world.clone();
        world.morphology = Morphology::new(self.task(), &design_values(self.task(), design)).ok();
        world.shape = Some(ShapeId(shape as u8));
        let r = evaluate(self.policy, &world, self.episodes, seed);
        Outcome {
            score: self.success_weight * r.success_rate + (1.0 - self.success_weight) * r.mean_mee,
            success: r.success_rate,
            mean_mee: r.mean_mee,
            rollouts: r.episodes as u64,
        }
    }
}
