//! The PPO loop, in the order of CleanRL's `ppo_continuous_action.py`: collect a rollout from
//! every environment, compute GAE advantages, then several epochs of minibatch updates of the
//! clipped surrogate with Adam.
//!
//! Determinism: actions are sampled and statistics updated in environment order with one seeded
//! generator; environments step in parallel but each on its own. Every `segment_updates`
//! updates all episodes are cut (truncated, with bootstrap) and every generator is re-seeded from
//! `(seed, update)`, so the state at a segment boundary is just the parameters, the optimiser and
//! the normalisers: that is what a checkpoint holds, and a run resumed from one continues bit for
//! bit as if never stopped.

use std::collections::VecDeque;
use std::sync::{Arc, RwLock};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use shared::rng::{Rng, derive_seed};

use super::adam::{Adam, clip_grad_norm};
use super::agent::{Agent, Batch, LossConfig};
use super::normalize::{RewardScaler, RunningStats};
use super::pair::{Pair, Slots};
use crate::env::{EpisodeRecord, VecEnv};

/// PPO's hyperparameters; the defaults are CleanRL's for continuous control.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Environments stepped together (count). Default 8: one rollout per core-and-a-half on the
    /// 2-core machines, CleanRL's batch shape with `rollout_len`.
    pub num_envs: usize,
    /// Steps per environment per rollout (policy actions). Default 256, so an update sees 2,048.
    pub rollout_len: usize,
    /// Environment steps in all (policy actions over all environments). Default 1,000,000; each
    /// task's own budget replaces it (`env::task::Rules::training`).
    pub total_steps: u64,
    /// Minibatches per epoch (count). Default 32: minibatches of 64 steps.
    pub minibatches: usize,
    /// Epochs per rollout (passes over the batch). Default 10 (CleanRL's).
    pub epochs: usize,
    /// Adam's learning rate (per step, dimensionless; annealed linearly to 0 when `anneal_lr`).
    /// Default 3e-4 (CleanRL's); each task's own replaces it (`env::task::Rules::training`).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the run. Default true (CleanRL's).
    pub anneal_lr: bool,
    /// Discount per policy action (dimensionless). Default 0.99.
    pub gamma: f64,
    /// GAE lambda (dimensionless). Default 0.95.
    pub gae_lambda: f64,
    /// Normalise advantages per minibatch. Default true.
    pub norm_adv: bool,
    /// Normalise observations by their running mean and standard deviation (gymnasium's
    /// `NormalizeObservation`, as CleanRL wraps its environments). Default true. Off, the
    /// statistics stay at mean 0 and variance 1, so the policy sees the observation as the
    /// environment gives it (clipped at 10, and divided by sqrt(1 + 1e-8)), as
    /// Stable-Baselines3's PPO does by default.
    pub normalize_obs: bool,
    /// Divide rewards by the running standard deviation of the discounted return (gymnasium's
    /// `NormalizeReward`, as CleanRL wraps its environments). Default true. Off, the critic
    /// learns the returns in the reward's own units, as Stable-Baselines3's PPO does by default.
    pub normalize_reward: bool,
    /// The loss's settings (see [`LossConfig`]).
    pub loss: LossConfig,
    /// Global gradient-norm clip (L2 norm of all parameters' gradients). Default 0.5.
    pub max_grad_norm: f64,
    /// Hidden layer widths of actor and critic (units per layer). Default [64, 64].
    pub hidden: Vec<usize>,
    /// Updates per segment (episodes are cut and generators re-seeded at segment boundaries;
    /// checkpoints are written there). Default 10 (a checkpoint every 20,480 steps).
    pub segment_updates: u64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            num_envs: 8,
            rollout_len: 256,
            total_steps: 1_000_000,
            minibatches: 32,
            epochs: 10,
            learning_rate: 3e-4,
            anneal_lr: true,
            gamma: 0.99,
            gae_lambda: 0.95,
            norm_adv: true,
            normalize_obs: true,
            normalize_reward: true,
            loss: LossConfig {
                clip: 0.2,
                clip_value: true,
                entropy_coef: 0.0,
                value_coef: 0.5,
            },
            max_grad_norm: 0.5,
            hidden: vec![64, 64],
            segment_updates: 10,
        }
    }
}

impl PpoConfig {
    /// Environment steps per update.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.rollout_len
    }

    /// Updates in the whole run.
    pub fn num_updates(&self) -> u64 {
        self.total_steps / self.batch_size() as u64
    }
}

/// What one update measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateMetrics {
    /// Updates done (1-based).
    pub update: u64,
    /// Environment steps so far.
    pub global_step: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Success rate of the last [`RECENT`] episodes.
    pub success_rate: f64,
    /// Mean return of the last [`RECENT`] episodes.
    pub mean_return: f64,
    /// Mean per-step MEE of the last [`RECENT`] episodes, J.
    pub mean_mee: f64,
    /// Policy loss (last epoch's mean).
    pub policy_loss: f64,
    /// Value loss (last epoch's mean).
    pub value_loss: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// Approximate KL (last epoch's mean).
    pub approx_kl: f64,
    /// Clip fraction (last epoch's mean).
    pub clip_fraction: f64,
    /// Learning rate used.
    pub learning_rate: f64,
}

/// Episodes the rolling statistics cover.
pub const RECENT: usize = 100;

/// Everything a run carries from one segment to the next: a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// The hyperparameters.
    pub config: PpoConfig,
    /// The run's seed.
    pub seed: u64,
    /// Parameters.
    pub agent: Agent,
    /// Optimiser.
    pub adam: Adam,
    /// Observation normalisation.
    pub obs_stats: RunningStats,
    /// Reward scaling.
    pub rewards: RewardScaler,
    /// Updates done.
    pub update: u64,
    /// Environment steps done.
    pub global_step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// The last episodes.
    pub recent: VecDeque<EpisodeRecord>,
}

/// A PPO run over a set of environments.
pub struct Trainer {
    /// The state a checkpoint holds.
    pub state: TrainState,
    envs: VecEnv,
    rng: Rng,
}

impl Trainer {
    /// A new run: fresh parameters from `seed`.
    pub fn new(config: PpoConfig, seed: u64, envs: VecEnv) -> Trainer {
        let mut init = Rng::new(derive_seed(seed, 0, u64::MAX - 1));
        let agent = Agent::new(envs.obs_dim(), envs.act_dim(), &config.hidden, &mut init);
        let n = agent.len();
        let state = TrainState {
            obs_stats: RunningStats::new(envs.obs_dim()),
            rewards: RewardScaler::new(config.num_envs, config.gamma),
            config,
            seed,
            agent,
            adam: Adam::new(n),
            update: 0,
            global_step: 0,
            episodes: 0,
            recent: VecDeque::new(),
        };
        Trainer::resume(state, envs)
    }

    /// Continues from a checkpoint taken at a segment boundary, or at the end of the run (which
    /// is left as it is: a finished run's last update need not end a segment, and starting one
    /// would change the state a resumed finished run saves again).
    pub fn resume(state: TrainState, envs: VecEnv) -> Trainer {
        let mut t = Trainer {
            rng: Rng::new(0),
            state,
            envs,
        };
        if !t.done() {
            t.start_segment();
        }
        t
    }

    /// Whether the run has done all its updates.
    pub fn done(&self) -> bool {
        self.state.update >= self.state.config.num_updates()
    }

    /// Whether the state is at a segment boundary (a checkpoint may be written).
    pub fn at_boundary(&self) -> bool {
        self.state
            .update
            .is_multiple_of(self.state.config.segment_updates.max(1))
    }

    fn start_segment(&mut self) {
        let (seed, update) = (self.state.seed, self.state.update);
        self.rng = Rng::new(derive_seed(seed, update, u64::MAX));
        self.envs.reseed(|i| derive_seed(seed, update, i as u64));
        self.state.rewards.returns.iter_mut().for_each(|g| *g = 0.0);
    }

    fn normalised(&self, raw: &[f64]) -> Vec<f64> {
        let mut o = vec![0.0; raw.len()];
        self.state.obs_stats.normalise(raw, &mut o);
        o
    }

    /// One update: a rollout and the optimisation epochs.
    ///
    /// Runs on a thread of rayon's pool: the many small parallel calls of the rollout (every
    /// environment step) then queue work to the other thread instead of each handing its work
    /// into the pool from outside and waiting (that cost 15 % of a Catch run in the kernel's
    /// scheduler). The minibatch epochs use their own helper thread (`optimise`).
    pub fn update(&mut self) -> UpdateMetrics {
        rayon::scope(|_| self.update_in_pool())
    }

    fn update_in_pool(&mut self) -> UpdateMetrics {
        let cfg = self.state.config.clone();
        let (n, t_len) = (cfg.num_envs, cfg.rollout_len);
        let (od, ad) = (self.envs.obs_dim(), self.envs.act_dim());
        let batch = n * t_len;
        let frac = 1.0 - self.state.update as f64 / cfg.num_updates().max(1) as f64;
        let lr = if cfg.anneal_lr {
            frac * cfg.learning_rate
        } else {
            cfg.learning_rate
        };

        // Rollout. Row `t * n + i` is step t of environment i.
        let mut obs = DMatrix::zeros(batch, od);
        let mut actions = DMatrix::zeros(batch, ad);
        let mut logp = vec![0.0; batch];
        let mut values = vec![0.0; batch];
        let mut rewards = vec![0.0; batch];
        let mut dones = vec![false; batch];
        let mut action = Vec::new();
        for t in 0..t_len {
            let mut acts = Vec::with_capacity(n);
            for i in 0..n {
                let o = self.normalised(self.envs.obs(i));
                let (lp, v) = self.state.agent.act(&o, &mut self.rng, &mut action);
                let row = t * n + i;
                for (k, x) in o.iter().enumerate() {
                    obs[(row, k)] = *x;
                }
                for (k, a) in action.iter().enumerate() {
                    actions[(row, k)] = *a;
                }
                logp[row] = lp;
                values[row] = v;
                acts.push(action.clone());
            }
            let out = self.envs.step(&acts);
            let mut r: Vec<f64> = out.steps.iter().map(|s| s.reward).collect();
            let done: Vec<bool> = out
                .steps
                .iter()
                .map(|s| s.terminated || s.truncated)
                .collect();
            if cfg.normalize_reward {
                self.state.rewards.scale(&mut r, &done);
            }
            for i in 0..n {
                let row = t * n + i;
                let s = out.steps[i];
                if s.truncated && !s.terminated {
                    // Cut short, not ended: bootstrap from the state it reached.
                    let o = self.normalised(&out.final_obs[i]);
                    r[i] += cfg.gamma * self.state.agent.value(&o);
                }
                rewards[row] = r[i];
                dones[row] = done[i];
            }
            for (_, rec) in &out.finished {
                self.state.episodes += 1;
                self.state.recent.push_back(*rec);
                if self.state.recent.len() > RECENT {
                    self.state.recent.pop_front();
                }
            }
            if cfg.normalize_obs {
                let rows: Vec<&[f64]> = (0..n).map(|i| self.envs.obs(i)).collect();
                self.state.obs_stats.update(&rows);
            }
        }
        self.state.global_step += batch as u64;

        // GAE, bootstrapping the last step from the current observations.
        let next_values: Vec<f64> = (0..n)
            .map(|i| {
                let o = self.normalised(self.envs.obs(i));
                self.state.agent.value(&o)
            })
            .collect();
        let mut adv = vec![0.0; batch];
        for (i, next_value) in next_values.iter().enumerate() {
            let mut last = 0.0;
            for t in (0..t_len).rev() {
                let row = t * n + i;
                let next_v = if t + 1 < t_len {
                    values[row + n]
                } else {
                    *next_value
                };
                let live = if dones[row] { 0.0 } else { 1.0 };
                let delta = rewards[row] + cfg.gamma * next_v * live - values[row];
                last = delta + cfg.gamma * cfg.gae_lambda * live * last;
                adv[row] = last;
            }
        }
        let returns: Vec<f64> = adv.iter().zip(&values).map(|(a, v)| a + v).collect();

        // Optimisation.
        let rollout = Rollout {
            obs,
            actions,
            logp,
            values,
            advantages: adv,
            returns,
        };
        let mut metrics = self.optimise(&rollout, lr);
        self.state.update += 1;
        let recent = &self.state.recent;
        let k = recent.len().max(1) as f64;
        metrics.update = self.state.update;
        metrics.global_step = self.state.global_step;
        metrics.episodes = self.state.episodes;
        metrics.success_rate = recent.iter().filter(|r| r.success).count() as f64 / k;
        metrics.mean_return = recent.iter().map(|r| r.ret).sum::<f64>() / k;
        metrics.mean_mee = recent.iter().map(|r| r.mean_mee).sum::<f64>() / k;
        metrics.entropy = self.state.agent.entropy();
        metrics.learning_rate = lr;
        if self.at_boundary() {
            self.start_segment();
        }
        metrics
    }

    /// The epochs of minibatch updates over one rollout: returns the loss diagnostics of the last
    /// epoch. With two or more threads, a helper thread ([`Pair`]) computes the second half of
    /// every minibatch while this one computes the first.
    fn optimise(&mut self, rollout: &Rollout, lr: f64) -> UpdateMetrics {
        let cfg = self.state.config.clone();
        let batch = rollout.returns.len();
        let mb = batch / cfg.minibatches.max(1);
        let agent = RwLock::new(self.state.agent.clone());
        let slots = Slots::default();
        let work = |(minibatch, mut grad): (Arc<Minibatch>, Vec<f64>)| {
            let agent = agent.read().expect("agent lock");
            let (_, second) = Agent::halves(mb);
            let stats =
                agent.partial_loss_and_grad(&minibatch.batch(), second, &cfg.loss, &mut grad);
            (grad, stats)
        };
        let mut idx: Vec<usize> = (0..batch).collect();
        let mut params = self.state.agent.params();
        let mut grad = vec![0.0; params.len()];
        let mut spare = vec![0.0; params.len()];
        let mut metrics = UpdateMetrics::default();
        std::thread::scope(|scope| {
            let mut pair = Pair::new(scope, &slots, &work, rayon::current_num_threads());
            for _ in 0..cfg.epochs {
                // Fisher-Yates with the run's generator.
                for k in (1..batch).rev() {
                    let j = (self.rng.next_u64() % (k as u64 + 1)) as usize;
                    idx.swap(k, j);
                }
                let mut sums = [0.0; 4];
                let mut count = 0.0;
                for chunk in idx.chunks(mb).filter(|c| c.len() == mb) {
                    let minibatch = Arc::new(Minibatch::gather(rollout, chunk, cfg.norm_adv));
                    pair.start((Arc::clone(&minibatch), std::mem::take(&mut spare)));
                    let stats = {
                        let agent = agent.read().expect("agent lock");
                        let (first, _) = Agent::halves(mb);
                        let a = agent.partial_loss_and_grad(
                            &minibatch.batch(),
                            first,
                            &cfg.loss,
                            &mut grad,
                        );
                        let (other, b) = pair.finish();
                        let stats = agent.combine(a, b, &mut grad, &other, &cfg.loss);
                        spare = other;
                        stats
                    };
                    clip_grad_norm(&mut grad, cfg.max_grad_norm);
                    self.state.adam.step(&mut params, &grad, lr);
                    agent.write().expect("agent lock").set_params(&params);
                    sums[0] += stats.policy;
                    sums[1] += stats.value;
                    sums[2] += stats.approx_kl;
                    sums[3] += stats.clip_fraction;
                    count += 1.0;
                }
                metrics.policy_loss = sums[0] / count;
                metrics.value_loss = sums[1] / count;
                metrics.approx_kl = sums[2] / count;
                metrics.clip_fraction = sums[3] / count;
            }
        });
        self.state.agent = agent.into_inner().expect("agent lock");
        metrics
    }
}

/// One rollout, row `t * n + i` being step t of environment i: what the optimisation epochs
/// read.
struct Rollout {
    obs: DMatrix<f64>,
    actions: DMatrix<f64>,
    logp: Vec<f64>,
    values: Vec<f64>,
    advantages: Vec<f64>,
    returns: Vec<f64>,
}

/// The rows of one minibatch gathered from a rollout, advantages normalised if asked.
struct Minibatch {
    obs: DMatrix<f64>,
    actions: DMatrix<f64>,
    old_logp: Vec<f64>,
    advantages: Vec<f64>,
    returns: Vec<f64>,
    old_values: Vec<f64>,
}

impl Minibatch {
    fn gather(r: &Rollout, chunk: &[usize], norm_adv: bool) -> Minibatch {
        let mb = chunk.len();
        let pick = |v: &[f64]| chunk.iter().map(|&j| v[j]).collect::<Vec<f64>>();
        let mut advantages = pick(&r.advantages);
        if norm_adv {
            let m = advantages.iter().sum::<f64>() / mb as f64;
            // Sample standard deviation, as torch.std.
            let s = (advantages.iter().map(|x| (x - m).powi(2)).sum::<f64>()
                / (mb as f64 - 1.0).max(1.0))
            .sqrt();
            advantages
                .iter_mut()
                .for_each(|x| *x = (*x - m) / (s + 1e-8));
        }
        Minibatch {
            obs: DMatrix::from_fn(mb, r.obs.ncols(), |i, c| r.obs[(chunk[i], c)]),
            actions: DMatrix::from_fn(mb, r.actions.ncols(), |i, c| r.actions[(chunk[i], c)]),
            old_logp: pick(&r.logp),
            advantages,
            returns: pick(&r.returns),
            old_values: pick(&r.values),
        }
    }

    fn batch(&self) -> Batch<'_> {
        Batch {
            obs: &self.obs,
            actions: &self.actions,
            old_logp: &self.old_logp,
            advantages: &self.advantages,
            returns: &self.returns,
            old_values: &self.old_values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Env;
    use crate::env::point_mass::{HORIZON, PointMass};

    fn point_mass_envs(n: usize, seed: u64) -> VecEnv {
        VecEnv::new(
            (0..n)
                .map(|_| Box::new(PointMass::default()) as Box<dyn Env>)
                .collect(),
            seed,
        )
    }

    fn small_config() -> PpoConfig {
        PpoConfig {
            num_envs: 4,
            rollout_len: 128,
            total_steps: 4 * 128 * 60,
            minibatches: 8,
            epochs: 4,
            segment_updates: 5,
            hidden: vec![32, 32],
            ..PpoConfig::default()
        }
    }

    /// The return of the deterministic policy on fixed episodes.
    fn greedy_return(agent: &Agent, stats: &RunningStats, seeds: std::ops::Range<u64>) -> f64 {
        let mut total = 0.0;
        let n = seeds.end - seeds.start;
        for seed in seeds {
            let mut env = PointMass::default();
            let mut o = [0.0; 2];
            env.reset(seed, &mut o);
            let mut a = Vec::new();
            let mut no = [0.0; 2];
            for _ in 0..HORIZON {
                stats.normalise(&o, &mut no);
                agent.mean_action(&no, &mut a);
                total += env.step(&a, &mut o).reward;
            }
        }
        total / n as f64
    }

    #[test]
    fn ppo_learns_the_point_mass_within_a_bounded_budget() {
        let mut tr = Trainer::new(small_config(), 7, point_mass_envs(4, 7));
        let before = greedy_return(&tr.state.agent, &tr.state.obs_stats, 1000..1050);
        while !tr.done() {
            tr.update();
        }
        let after = greedy_return(&tr.state.agent, &tr.state.obs_stats, 1000..1050);
        // Random start and goal in [-1, 1]: doing nothing scores about -0.67 x 50 = -33; moving
        // straight to the goal at the speed limit scores about -4.
        assert!(before < -20.0, "before {before}");
        assert!(after > -8.0, "PPO did not learn: {before} -> {after}");
    }

    #[test]
    fn without_normalisation_the_statistics_stay_untouched_and_ppo_still_learns() {
        let cfg = PpoConfig {
            normalize_obs: false,
            normalize_reward: false,
            ..small_config()
        };
        let mut tr = Trainer::new(cfg.clone(), 7, point_mass_envs(4, 7));
        while !tr.done() {
            tr.update();
        }
        assert_eq!(tr.state.obs_stats, RunningStats::new(2));
        assert_eq!(tr.state.rewards.stats, RunningStats::new(1));
        let after = greedy_return(&tr.state.agent, &tr.state.obs_stats, 1000..1050);
        assert!(
            after > -8.0,
            "PPO without normalisation did not learn: {after}"
        );
        // Each switch on its own changes the run.
        let run = |obs: bool, reward: bool| {
            let mut c = cfg.clone();
            (c.normalize_obs, c.normalize_reward, c.total_steps) = (obs, reward, 4 * 128 * 2);
            let mut t = Trainer::new(c, 7, point_mass_envs(4, 7));
            while !t.done() {
                t.update();
            }
            t.state.agent
        };
        let none = run(false, false);
        assert_ne!(none, run(true, false));
        assert_ne!(none, run(false, true));
    }

    #[test]
    fn a_resumed_run_matches_an_uninterrupted_one_bit_for_bit() {
        let mut cfg = small_config();
        cfg.total_steps = 4 * 128 * 12;
        let mut whole = Trainer::new(cfg.clone(), 3, point_mass_envs(4, 3));
        while !whole.done() {
            whole.update();
        }
        let mut first = Trainer::new(cfg.clone(), 3, point_mass_envs(4, 3));
        while first.state.update < 5 {
            first.update();
        }
        assert!(first.at_boundary());
        let bytes = postcard::to_stdvec(&first.state).unwrap();
        drop(first);
        let state: TrainState = postcard::from_bytes(&bytes).unwrap();
        let mut resumed = Trainer::resume(state, point_mass_envs(4, 3));
        while !resumed.done() {
            resumed.update();
        }
        assert_eq!(
            postcard::to_stdvec(&whole.state).unwrap(),
            postcard::to_stdvec(&resumed.state).unwrap()
        );
    }

    #[test]
    fn results_do_not_depend_on_the_number_of_threads() {
        let mut cfg = small_config();
        cfg.total_steps = 4 * 128 * 3;
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut t = Trainer::new(cfg.clone(), 5, point_mass_envs(4, 5));
                while !t.done() {
                    t.update();
                }
                postcard::to_stdvec(&t.state).unwrap()
            })
        };
        assert_eq!(run(1), run(2));
    }
}
