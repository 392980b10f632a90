//! Many environments stepped together, in parallel with rayon; each has its own seed stream and
//! is stepped on its own, so results do not depend on the number of threads.

use rayon::prelude::*;

use shared::rng::Rng;

use super::{Env, Step};

/// A finished episode.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// Undiscounted return.
    pub ret: f64,
    /// Steps.
    pub len: u32,
    /// Whether it ended in success.
    pub success: bool,
    /// Mean MEE over its steps, J.
    pub mean_mee: f64,
}

struct Slot {
    env: Box<dyn Env>,
    seeds: Rng,
    obs: Vec<f64>,
    ret: f64,
    len: u32,
    mee_sum: f64,
}

/// The environments and their current observations.
pub struct VecEnv {
    slots: Vec<Slot>,
}

/// The outcome of one step of every environment, in environment order.
pub struct VecStep {
    /// Per environment.
    pub steps: Vec<Step>,
    /// The observation the step reached before any automatic reset (the bootstrap observation
    /// of a truncated episode).
    pub final_obs: Vec<Vec<f64>>,
    /// Episodes that ended in this step.
    pub finished: Vec<(usize, EpisodeRecord)>,
}

impl VecEnv {
    /// Wraps `envs`; environment `i` draws its episode seeds from a stream derived from `seed`
    /// and `i`. Every environment is reset.
    pub fn new(envs: Vec<Box<dyn Env>>, seed: u64) -> VecEnv {
        let mut root = Rng::new(seed);
        let slots = envs
            .into_iter()
            .map(|env| {
                let obs = vec![0.0; env.obs_dim()];
                Slot {
                    env,
                    seeds: root.fork(),
                    obs,
                    ret: 0.0,
                    len: 0,
                    mee_sum: 0.0,
                }
            })
            .collect();
        let mut v = VecEnv { slots };
        v.reset_all();
        v
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.slots[0].env.obs_dim()
    }

    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.slots[0].env.act_dim()
    }

    /// The current observation of environment `i`.
    pub fn obs(&self, i: usize) -> &[f64] {
        &self.slots[i].obs
    }

    /// Gives environment `i` the seed stream `seed_of(i)` and starts a new episode in every
    /// environment (episodes in progress are abandoned).
    pub fn reseed(&mut self, seed_of: impl Fn(usize) -> u64) {
        for (i, s) in self.slots.iter_mut().enumerate() {
            s.seeds = Rng::new(seed_of(i));
        }
        self.reset_all();
    }

    /// Starts a new episode in every environment (episodes in progress are abandoned).
    pub fn reset_all(&mut self) {
        self.slots.par_iter_mut().for_each(|s| {
            let seed = s.seeds.next_u64();
            s.env.reset(seed, &mut s.obs);
            s.ret = 0.0;
            s.len = 0;
            s.mee_sum = 0.0;
        });
    }

    /// Steps every environment with its action; an environment whose episode ended is reset at
    /// once (its next observation is the new episode's first).
    pub fn step(&mut self, actions: &[Vec<f64>]) -> VecStep {
        let results: Vec<(Step, Vec<f64>, Option<EpisodeRecord>)> = self
            .slots
            .par_iter_mut()
            .zip(actions)
            .map(|(s, a)| {
                let step = s.env.step(a, &mut s.obs);
                s.ret += step.reward;
                s.len += 1;
                s.mee_sum += step.mee;
                let final_obs = s.obs.clone();
                let mut record = None;
                if step.terminated || step.truncated {
                    record = Some(EpisodeRecord {
                        ret: s.ret,
                        len: s.len,
                        success: step.success,
                        mean_mee: s.mee_sum / s.len as f64,
                    });
                    let seed = s.seeds.next_u64();
                    s.env.reset(seed, &mut s.obs);
                    s.ret = 0.0;
                    s.len = 0;
                    s.mee_sum = 0.0;
                }
                (step, final_obs, record)
            })
            .collect();
        let mut out = VecStep {
            steps: Vec::with_capacity(results.len()),
            final_obs: Vec::with_capacity(results.len()),
            finished: Vec::new(),
        };
        for (i, (step, obs, record)) in results.into_iter().enumerate() {
            out.steps.push(step);
            out.final_obs.push(obs);
            if let Some(r) = record {
                out.finished.push((i, r));
            }
        }
        out
    }
}
