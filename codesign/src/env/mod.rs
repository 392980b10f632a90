//! Reinforcement-learning environments: one per task over the `firmware-sim` worlds at the
//! training fidelity ([`task`]), a tiny point-mass task that learns in seconds ([`point_mass`]),
//! and [`VecEnv`], many environments stepped in parallel with results that do not depend on the
//! number of threads.

pub mod point_mass;
pub mod task;
mod vec_env;

pub use vec_env::{EpisodeRecord, VecEnv};

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// Reward.
    pub reward: f64,
    /// The episode ended in a terminal state (no bootstrap).
    pub terminated: bool,
    /// The episode was cut short (bootstrap from the last observation).
    pub truncated: bool,
    /// The episode ended in success (set on its last step).
    pub success: bool,
    /// MEE of the state reached, J.
    pub mee: f64,
    /// The reward's MEE term of that state in the authors' units (`Rules::mee_term`; 0 when
    /// the object is not caged): what a design's caging score averages.
    pub caging: f64,
}

/// An environment. Actions are the policy's raw samples; the environment clips them to `[-1, 1]`.
pub trait Env: Send {
    /// Observation length.
    fn obs_dim(&self) -> usize;
    /// Action length.
    fn act_dim(&self) -> usize;
    /// Starts an episode from `seed`, writing the first observation.
    fn reset(&mut self, seed: u64, obs: &mut [f64]);
    /// Applies `action`, writing the next observation.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step;
}
