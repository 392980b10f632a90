//! The real objective: a design and a shape scored by rollouts of the trained universal policy
//! as the authors score it (`optimizer/mtbo.py`, `bo.py`, `ga.py`), `f(d, h) = success + w'
//! caging` with the task's `w'` for the method ([`caging_weight`]) and the episodes' mean caging
//! score ([`crate::eval::CagingScore`]), or `f = success` without MEE.

use shared::task::{Morphology, ShapeId, TaskId};

use super::{Method, Objective, Outcome};
use crate::env::task::TaskEnvConfig;
use crate::eval::{Policy, evaluate};

/// Episodes per (design, shape) evaluation of `method` as the authors run it
/// (`experiments/run_robustness_experiments_*.sh`): MTBO 20 for its one pair per iteration, BO
/// and GA 4 for each shape of each design.
pub fn episodes_per_query(method: Method) -> usize {
    match method {
        Method::Mtbo => 20,
        Method::Bo | Method::Ga | Method::Random => 4,
    }
}

/// Episodes of the re-evaluation of a recommended design as the authors run it: MTBO 25, BO and
/// GA 20.
pub fn test_episodes(method: Method) -> usize {
    match method {
        Method::Mtbo => 25,
        Method::Bo | Method::Ga | Method::Random => 20,
    }
}

/// The weight `w'` of the caging score in `method`'s score of a design: the task's
/// [`shared::task::TaskSpec::score_mee_weight`] for MTBO,
/// [`shared::task::TaskSpec::baseline_score_mee_weight`] for BO, GA and random search (as the
/// authors' `bo.py` and `ga.py`); 0 without MEE (the authors weigh the caging score by 0 for a
/// policy trained without it).
pub fn caging_weight(task: TaskId, method: Method, with_mee: bool) -> f64 {
    let spec = task.spec();
    match (with_mee, method) {
        (false, _) => 0.0,
        (true, Method::Mtbo) => spec.score_mee_weight,
        (true, Method::Bo | Method::Ga | Method::Random) => spec.baseline_score_mee_weight,
    }
}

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
    /// Weight `w'` of the caging score (0 without MEE; [`caging_weight`]).
    pub caging_weight: f64,
}

impl RolloutObjective<'_> {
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
            score: r.success_rate + self.caging_weight * r.mean_caging,
            success: r.success_rate,
            mean_mee: r.mean_mee,
            rollouts: r.episodes as u64,
        }
    }
}
