//! A 1-D point mass to drive to a goal: the smallest continuous-control task, for checking in
//! seconds that PPO learns at all.

use shared::rng::Rng;

use super::{Env, Step};

/// Position and goal in `[-1, 1]`; the action is a velocity (clipped to `[-1, 1]`, times 0.1
/// per step); reward `-|x - goal|`; success within 0.05 of the goal, held for the episode's last
/// step; 50 steps.
#[derive(Clone, Debug, Default)]
pub struct PointMass {
    x: f64,
    goal: f64,
    t: u32,
}

/// Steps per episode.
pub const HORIZON: u32 = 50;

impl Env for PointMass {
    fn obs_dim(&self) -> usize {
        2
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64, obs: &mut [f64]) {
        let mut rng = Rng::new(seed);
        self.x = rng.uniform(-1.0, 1.0);
        self.goal = rng.uniform(-1.0, 1.0);
        self.t = 0;
        obs.copy_from_slice(&[self.x, self.goal - self.x]);
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let a = action[0].clamp(-1.0, 1.0);
        self.x = (self.x + 0.1 * a).clamp(-1.5, 1.5);
        self.t += 1;
        obs.copy_from_slice(&[self.x, self.goal - self.x]);
        let d = (self.x - self.goal).abs();
        let truncated = self.t >= HORIZON;
        Step {
            reward: -d,
            terminated: false,
            truncated,
            success: truncated && d < 0.05,
            mee: 0.0,
            caging: 0.0,
        }
    }
}
