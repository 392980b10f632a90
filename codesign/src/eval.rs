//! Evaluation of a policy: episodes in parallel, each from its own seed, with the policy's mean
//! action or (as the authors' rollouts) actions sampled from its Gaussian; success rate with its
//! Wilson 95 % interval, mean MEE, the caging score of the upper level's design score, and
//! return.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use firmware_sim::serve::Robot;
use shared::blob::PolicyBlob;
use shared::control::{Controller, ControllerConfig};
use shared::mee::min_escape_energy;
use shared::task::{Morphology, ShapeId};
use shared::wire::RobotState;

use crate::env::Env;
use crate::env::task::{Judge, TaskEnv, TaskEnvConfig, episode_scene};
use crate::ppo::agent::Agent;
use crate::ppo::normalize::RunningStats;
use crate::progress::Progress;
use shared::rng::{Rng, derive_seed};

/// Why the hardware-in-the-loop control path could not run an episode.
#[derive(Debug, thiserror::Error)]
pub enum PathError {
    /// The simulated robot's world could not be built.
    #[error(transparent)]
    Scene(firmware_sim::SceneError),
    /// The 1 ms controller refused the blob.
    #[error("the controller: {0}")]
    Controller(shared::control::ControllerError),
}

/// A policy: raw observation in, action out; optionally with the Gaussian noise it samples
/// its actions with.
pub trait Policy: Sync {
    /// The (mean) action for observation `obs` (as the environment gives it).
    fn act(&self, obs: &[f64], action: &mut Vec<f64>);

    /// The standard deviation per action dimension of the noise added to [`Policy::act`]'s
    /// action, drawn from the episode's own stream; `None`: the action is used as it is.
    fn action_std(&self) -> Option<Vec<f64>> {
        None
    }
}

/// How a trained float policy chooses its action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sampling {
    /// The Gaussian's mean.
    #[default]
    Mean,
    /// A sample of the Gaussian, seeded per episode (Stable-Baselines3's `predict` default,
    /// which the authors' rollouts use); the environment clips it to `[-1, 1]` as theirs does.
    Stochastic,
}

impl Sampling {
    /// `Stochastic` when `stochastic`, else `Mean` (the `--stochastic` flag).
    pub fn from_flag(stochastic: bool) -> Sampling {
        if stochastic {
            Sampling::Stochastic
        } else {
            Sampling::Mean
        }
    }
}

/// The trained float policy: the actor behind its frozen observation normalisation.
pub struct FloatPolicy<'a> {
    /// The trained agent.
    pub agent: &'a Agent,
    /// Its observation normalisation.
    pub obs_stats: &'a RunningStats,
    /// The mean action or a sample.
    pub sampling: Sampling,
}

impl<'a> FloatPolicy<'a> {
    /// The policy of a checkpoint, choosing its actions by `sampling`.
    pub fn of(checkpoint: &'a crate::ppo::checkpoint::Checkpoint, sampling: Sampling) -> Self {
        FloatPolicy {
            agent: &checkpoint.state.agent,
            obs_stats: &checkpoint.state.obs_stats,
            sampling,
        }
    }
}

impl Policy for FloatPolicy<'_> {
    fn act(&self, obs: &[f64], action: &mut Vec<f64>) {
        let mut norm = vec![0.0; obs.len()];
        self.obs_stats.normalise(obs, &mut norm);
        self.agent.mean_action(&norm, action);
    }

    fn action_std(&self) -> Option<Vec<f64>> {
        (self.sampling == Sampling::Stochastic)
            .then(|| self.agent.log_std.iter().map(|l| l.exp()).collect())
    }
}

/// The stream of an episode's action noise: `derive_seed(episode seed, ACTION_NOISE, 0)`.
const ACTION_NOISE: u64 = 3;

/// The baseline: uniform random actions in `[-1, 1]` (the policy's output range), drawn from a
/// hash of the observation and `seed`, so that an episode is as reproducible as any other.
pub struct RandomPolicy {
    /// Action dimensions.
    pub actions: usize,
    /// Seed of the draws.
    pub seed: u64,
}

impl Policy for RandomPolicy {
    fn act(&self, obs: &[f64], action: &mut Vec<f64>) {
        let mut h = self.seed;
        for v in obs {
            h = derive_seed(h, v.to_bits(), 0);
        }
        action.clear();
        action.extend((0..self.actions).map(|k| {
            let bits = derive_seed(h, 1, k as u64) >> 11;
            2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0
        }));
    }
}

/// What an evaluation measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that ended in success.
    pub successes: usize,
    /// `successes / episodes`.
    pub success_rate: f64,
    /// Wilson score interval at 95 %, lower end.
    pub ci_low: f64,
    /// Wilson score interval at 95 %, upper end.
    pub ci_high: f64,
    /// Mean per-step MEE along the episodes, J.
    pub mean_mee: f64,
    /// Mean over the episodes of their caging score ([`CagingScore`]), in the authors' units.
    pub mean_caging: f64,
    /// Mean undiscounted return (NaN where no reward is computed: the HIL control path).
    pub mean_return: f64,
    /// Episodes the task's rule ended before the horizon without success (the object dropped,
    /// or out of the workspace); the rest of the failures ran to the horizon.
    #[serde(default)]
    pub ended_early: usize,
    /// Mean length of the episodes in policy actions.
    #[serde(default)]
    pub mean_actions: f64,
}

/// The Wilson score interval of `k` successes in `n` trials at 95 %.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n, p) = (1.959963984540054, n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// An episode's caging score, as the authors' design score counts it (`optimizer/mtbo.py`): the
/// mean of the reward's MEE term (authors' units) over the steps in which it is positive (the
/// object caged), 0 for an episode never caged.
#[derive(Clone, Copy, Debug, Default)]
pub struct CagingScore {
    sum: f64,
    caged: u32,
}

impl CagingScore {
    /// Counts one step's term.
    pub fn add(&mut self, term: f64) {
        if term > 0.0 {
            self.sum += term;
            self.caged += 1;
        }
    }

    /// The score so far.
    pub fn score(&self) -> f64 {
        if self.caged == 0 {
            0.0
        } else {
            self.sum / f64::from(self.caged)
        }
    }
}

/// How one episode went: success, mean MEE (J), caging score, return.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// Success by the task's rule.
    pub success: bool,
    /// Mean per-step MEE, J.
    pub mee: f64,
    /// The caging score ([`CagingScore`]).
    pub caging: f64,
    /// Undiscounted return.
    pub ret: f64,
    /// Ended by the task's rule before the horizon, without success.
    pub ended_early: bool,
    /// Policy actions taken.
    pub actions: u32,
}

/// One episode from `seed`; a stochastic policy's noise comes from the episode's own stream.
pub fn episode(policy: &dyn Policy, config: &TaskEnvConfig, seed: u64) -> EpisodeEnd {
    run_episode(policy, config, seed, None)
}

/// What one action of a traced episode did: the action as the policy gave it (a sample with
/// its noise; the world clips it to `[-1, 1]`), the world's state after it, and the step's
/// reward, MEE and verdict.
#[derive(Clone, Debug)]
pub struct TracedStep {
    /// The action.
    pub action: Vec<f64>,
    /// The world's state after the action.
    pub state: RobotState,
    /// The step's reward, MEE, caging term and verdict.
    pub step: crate::env::Step,
}

/// [`episode`], every action passed to `on_step` as it is taken: the same episode, bit for bit.
pub fn episode_traced(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    seed: u64,
    on_step: &mut dyn FnMut(TracedStep),
) -> EpisodeEnd {
    run_episode(policy, config, seed, Some(on_step))
}

fn run_episode(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    seed: u64,
    mut on_step: Option<&mut dyn FnMut(TracedStep)>,
) -> EpisodeEnd {
    let mut env = TaskEnv::new(config.clone());
    let mut obs = vec![0.0; env.obs_dim()];
    let mut action = Vec::new();
    let std = policy.action_std();
    let mut noise = Rng::new(derive_seed(seed, ACTION_NOISE, 0));
    env.reset(seed, &mut obs);
    let (mut mee, mut ret, mut steps, mut caging) = (0.0, 0.0, 0u32, CagingScore::default());
    loop {
        policy.act(&obs, &mut action);
        if let Some(std) = &std {
            for (a, s) in action.iter_mut().zip(std) {
                *a += s * noise.standard_normal();
            }
        }
        let s = env.step(&action, &mut obs);
        if let Some(f) = on_step.as_mut() {
            f(TracedStep {
                action: action.clone(),
                state: env.scene_state().expect("a reset episode has a scene"),
                step: s,
            });
        }
        mee += s.mee;
        ret += s.reward;
        caging.add(s.caging);
        steps += 1;
        if s.terminated || s.truncated {
            return EpisodeEnd {
                success: s.success,
                mee: mee / steps as f64,
                caging: caging.score(),
                ret,
                ended_early: s.terminated && !s.success,
                actions: steps,
            };
        }
    }
}

/// How one evaluation episode ended: the unit that shards of an evaluation exchange.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// Episode index `i` (its seed is `derive_seed(seed, 0, i)`).
    pub index: u64,
    /// Success by the task's rule.
    pub success: bool,
    /// Mean per-step MEE, J.
    pub mee: f64,
    /// The caging score ([`CagingScore`]).
    pub caging: f64,
    /// Undiscounted return (NaN on the HIL control path, which computes no reward).
    pub ret: f64,
    /// Ended by the task's rule before the horizon, without success.
    pub ended_early: bool,
    /// Policy actions taken.
    pub actions: u32,
}

/// The episodes `indices` of an evaluation from `seed`, in parallel, in the order given; each
/// counts on `progress` as it ends.
pub fn episodes(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    indices: &[u64],
    seed: u64,
    progress: &Progress,
) -> Vec<EpisodeOutcome> {
    indices
        .par_iter()
        .map(|&index| {
            let e = episode(policy, config, derive_seed(seed, 0, index));
            progress.inc(1);
            EpisodeOutcome {
                index,
                success: e.success,
                mee: e.mee,
                caging: e.caging,
                ret: e.ret,
                ended_early: e.ended_early,
                actions: e.actions,
            }
        })
        .collect()
}

/// The statistics of a set of episodes, summed in episode-index order whatever order they
/// come in, so an evaluation split into shards and merged equals the whole one bit for bit.
pub fn summarise(outcomes: &[EpisodeOutcome]) -> EvalResult {
    let mut runs = outcomes.to_vec();
    runs.sort_by_key(|o| o.index);
    let episodes = runs.len();
    let successes = runs.iter().filter(|r| r.success).count();
    let n = episodes.max(1) as f64;
    let (ci_low, ci_high) = wilson(successes, episodes);
    EvalResult {
        episodes,
        successes,
        success_rate: successes as f64 / n,
        ci_low,
        ci_high,
        mean_mee: runs.iter().map(|r| r.mee).sum::<f64>() / n,
        mean_caging: runs.iter().map(|r| r.caging).sum::<f64>() / n,
        mean_return: runs.iter().map(|r| r.ret).sum::<f64>() / n,
        ended_early: runs.iter().filter(|r| r.ended_early).count(),
        mean_actions: runs.iter().map(|r| f64::from(r.actions)).sum::<f64>() / n,
    }
}

/// `episodes` episodes, episode `i` from `derive_seed(seed, 0, i)`; the result does not depend on
/// the number of threads.
pub fn evaluate(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    episodes: usize,
    seed: u64,
) -> EvalResult {
    let all: Vec<u64> = (0..episodes as u64).collect();
    summarise(&self::episodes(
        policy,
        config,
        &all,
        seed,
        &Progress::hidden(),
    ))
}

/// How one episode of the HIL control path ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerEpisode {
    /// Success by the task's rule.
    pub success: bool,
    /// Mean MEE over the policy periods, J.
    pub mean_mee: f64,
    /// The caging score over the policy periods ([`CagingScore`]).
    pub caging: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Policy periods run: the episode's length in policy actions.
    pub periods: u32,
    /// Ended by the task's rule before the horizon, without success.
    pub ended_early: bool,
    /// Safe stops the controller entered.
    pub safe_stops: u32,
    /// The state that opened the last cycle (what `firmware-sim serve --final-state` reports
    /// after as many cycles).
    pub last_state: RobotState,
}

/// One episode of exactly the hardware-in-the-loop control path, in process: the robot of
/// `firmware-sim serve` (arm fidelity when `config.fidelity` says so) and
/// `shared::control::Controller` running the blob, cycle by cycle as lock-step serves them. The
/// design is the blob's; the shape, the scene and its disturbance come from `seed` as in
/// [`TaskEnv`]. The task's success rule is applied after every policy period.
pub fn controller_episode(
    blob: &PolicyBlob<'_>,
    config: &TaskEnvConfig,
    seed: u64,
) -> Result<ControllerEpisode, PathError> {
    let mut config = config.clone();
    config.morphology = Some(blob.morphology.clone());
    let (morphology, shape, scene) = episode_scene(&config, seed);
    let mut robot = Robot::new(scene).map_err(PathError::Scene)?;
    let mut controller =
        Controller::new(blob, ControllerConfig::new(shape)).map_err(PathError::Controller)?;
    let period = u64::from(blob.period_cycles.max(1));
    let mut state = robot.state();
    let mut judge = Judge::new(
        config.task,
        morphology.clone(),
        shape,
        config.horizon,
        &state,
    );
    let (mut mee, mut periods, mut cycles) = (0.0, 0u32, 0u64);
    let mut caging = CagingScore::default();
    let rules = crate::env::task::rules(config.task);
    // Only the MEE term is read here: the shaping does not matter.
    let episode = crate::env::task::Episode {
        morphology: morphology.clone(),
        shape,
        start: state,
        shaping: crate::env::task::Shaping::Ours,
    };
    let mut opened = state;
    loop {
        for _ in 0..period {
            opened = state;
            let cmd = controller.step(Some(&opened), opened.stamp_ns);
            robot.finish_cycle(Some(&cmd));
            cycles += 1;
            state = robot.state();
        }
        let e = min_escape_energy(&morphology, shape, &state);
        mee += e;
        caging.add(rules.mee_term(&episode, e));
        periods += 1;
        let crate::env::task::Verdict {
            success,
            terminated,
            truncated,
        } = judge.judge(&state);
        if terminated || truncated {
            return Ok(ControllerEpisode {
                success,
                mean_mee: mee / f64::from(periods),
                caging: caging.score(),
                cycles,
                periods,
                ended_early: terminated && !success,
                safe_stops: controller.counters().safe_stops,
                last_state: opened,
            });
        }
    }
}

/// [`controller_episode`] for the episodes `indices` (seeds as in [`episodes`]), each counted
/// on `progress` as it ends.
pub fn controller_episodes(
    blob: &PolicyBlob<'_>,
    config: &TaskEnvConfig,
    indices: &[u64],
    seed: u64,
    progress: &Progress,
) -> Result<Vec<EpisodeOutcome>, PathError> {
    indices
        .par_iter()
        .map(|&index| {
            let e = controller_episode(blob, config, derive_seed(seed, 0, index));
            progress.inc(1);
            e.map(|e| EpisodeOutcome {
                index,
                success: e.success,
                mee: e.mean_mee,
                caging: e.caging,
                ret: f64::NAN,
                ended_early: e.ended_early,
                actions: e.periods,
            })
        })
        .collect()
}

/// [`controller_episode`] over `episodes` episodes, episode `i` from `derive_seed(seed, 0, i)`
/// (the seeds of [`evaluate`]); the result does not depend on the number of threads.
pub fn evaluate_controller(
    blob: &PolicyBlob<'_>,
    config: &TaskEnvConfig,
    episodes: usize,
    seed: u64,
) -> Result<EvalResult, PathError> {
    let all: Vec<u64> = (0..episodes as u64).collect();
    Ok(summarise(&controller_episodes(
        blob,
        config,
        &all,
        seed,
        &Progress::hidden(),
    )?))
}

/// What episodes `0, 1, 2, ...` give through `per_episode`, concatenated in episode order until
/// `n` items are collected (run in parallel batches of 16, so the result does not depend on the
/// thread count).
fn collect_episodes<T: Send>(n: usize, per_episode: impl Fn(u64) -> Vec<T> + Sync) -> Vec<T> {
    let mut items = Vec::with_capacity(n);
    let mut i = 0u64;
    while items.len() < n {
        let batch: Vec<Vec<T>> = (i..i + 16).into_par_iter().map(&per_episode).collect();
        i += 16;
        for ep in batch {
            items.extend(ep);
        }
    }
    items.truncate(n);
    items
}

/// Observations visited by `policy` in episodes from seeds `derive_seed(seed, 1, i)`, until `n`
/// are collected (in episode order, so the set does not depend on the thread count).
pub fn rollout_states(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    n: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    collect_episodes(n, |k| {
        let mut env = TaskEnv::new(config.clone());
        let mut obs = vec![0.0; env.obs_dim()];
        let mut action = Vec::new();
        env.reset(derive_seed(seed, 1, k), &mut obs);
        let mut seen = vec![obs.clone()];
        loop {
            policy.act(&obs, &mut action);
            let s = env.step(&action, &mut obs);
            if s.terminated || s.truncated {
                return seen;
            }
            seen.push(obs.clone());
        }
    })
}

/// Scene states visited by `policy`, every `stride` policy actions, in episodes from seeds
/// `derive_seed(seed, 2, i)` until `n` are collected (in episode order: independent of the
/// thread count), each with its episode's design and shape.
pub fn scene_states(
    policy: &dyn Policy,
    config: &TaskEnvConfig,
    n: usize,
    stride: usize,
    seed: u64,
) -> Vec<(Morphology, ShapeId, RobotState)> {
    let stride = stride.max(1);
    collect_episodes(n, |k| {
        let mut env = TaskEnv::new(config.clone());
        let mut obs = vec![0.0; env.obs_dim()];
        let mut action = Vec::new();
        env.reset(derive_seed(seed, 2, k), &mut obs);
        let mut seen = vec![];
        for t in 0.. {
            if t % stride == 0
                && let Some(s) = env.scene_state()
            {
                seen.push((env.morphology().clone(), env.shape(), s));
            }
            policy.act(&obs, &mut action);
            let s = env.step(&action, &mut obs);
            if s.terminated || s.truncated {
                break;
            }
        }
        seen
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn the_caging_score_averages_the_caged_steps_only() {
        let mut c = CagingScore::default();
        assert_eq!(c.score(), 0.0);
        for term in [0.0, 2.0, 0.0, 4.0, -1.0] {
            c.add(term);
        }
        assert_eq!(c.score(), 3.0);
    }

    #[test]
    fn sampled_episodes_repeat_bit_for_bit_and_differ_from_the_mean() {
        let config = TaskEnvConfig::new(shared::task::TaskId::Catch);
        let env = TaskEnv::new(config.clone());
        let mut rng = Rng::new(4);
        let agent = Agent::new(env.obs_dim(), env.act_dim(), &[16], &mut rng);
        let stats = RunningStats::new(env.obs_dim());
        let policy = |sampling| FloatPolicy {
            agent: &agent,
            obs_stats: &stats,
            sampling,
        };
        let sampled = policy(Sampling::Stochastic);
        assert_eq!(sampled.action_std(), Some(vec![1.0; env.act_dim()]));
        assert_eq!(policy(Sampling::Mean).action_std(), None);
        let run = |p: &FloatPolicy| {
            episodes(p, &config, &[0, 1, 2], 9, &Progress::hidden())
                .iter()
                .map(|o| (o.success, o.mee.to_bits(), o.ret.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(&sampled), run(&sampled));
        assert_ne!(run(&sampled), run(&policy(Sampling::Mean)));
    }

    #[test]
    fn an_evaluation_counts_the_episodes_ended_early_and_their_length() {
        let cfg = TaskEnvConfig::new(shared::task::TaskId::VPush);
        // A pusher that drives the tool straight ahead: most objects leave the workspace.
        struct Ahead;
        impl Policy for Ahead {
            fn act(&self, _: &[f64], action: &mut Vec<f64>) {
                action.clear();
                action.extend([1.0, 0.0, 0.0]);
            }
        }
        let indices: Vec<u64> = (0..12).collect();
        let outcomes = episodes(&Ahead, &cfg, &indices, 3, &Progress::hidden());
        let horizon = cfg.horizon;
        for o in &outcomes {
            assert!(o.actions >= 1 && o.actions <= horizon, "{o:?}");
            if !o.ended_early && !o.success {
                assert_eq!(o.actions, horizon, "{o:?}");
            }
        }
        let r = summarise(&outcomes);
        let early = outcomes.iter().filter(|o| o.ended_early).count();
        assert_eq!(r.ended_early, early);
        assert!(early > 0, "{outcomes:?}");
        let mean = outcomes.iter().map(|o| f64::from(o.actions)).sum::<f64>() / 12.0;
        assert_eq!(r.mean_actions.to_bits(), mean.to_bits());
        assert!(r.mean_actions < f64::from(cfg.horizon), "{r:?}");
        // Through a shard file and back, nothing is lost.
        let back: Vec<EpisodeOutcome> = outcomes
            .iter()
            .map(|o| EpisodeOutcome::from(&crate::shard::ShardOutcome::from(o)))
            .collect();
        assert_eq!(summarise(&back), r);
    }

    #[test]
    fn wilson_interval_known_values() {
        let (lo, hi) = wilson(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert_eq!(wilson(0, 0), (0.0, 1.0));
        let (lo, hi) = wilson(0, 50);
        assert!(lo.abs() < 1e-15 && (hi - 0.0713).abs() < 1e-3, "{lo} {hi}");
    }

    /// A hand-written Catch controller, from the observation alone (docs/tasks.md's layout: positions
    /// / 40 and / 60, velocities / 50, d0 / 10): drive the basket's centre (plus `offset`) to
    /// where the object is predicted to land until it is below height `stop`, then stand still
    /// or, with `follow`, keep the basket under the object.
    pub(crate) struct CatchTracker {
        stop: f64,
        offset: f64,
        follow: bool,
    }

    pub(crate) const TRACKER: CatchTracker = CatchTracker {
        stop: 15.0,
        offset: 0.0,
        follow: false,
    };

    impl Policy for CatchTracker {
        fn act(&self, o: &[f64], action: &mut Vec<f64>) {
            let (x, y, bx, by) = (o[0] * 40.0, o[1] * 60.0, o[2] * 40.0, o[3] * 60.0);
            let (vx, vy, d0) = (o[4] * 50.0, o[5] * 50.0, o[7] * 10.0);
            let g = shared::task::GRAVITY;
            let t = (vy + (vy * vy + 2.0 * g * (y - by).max(0.0)).sqrt()) / g;
            let target = bx + d0 / 2.0 + self.offset;
            action.clear();
            action.push(if y >= self.stop {
                ((x + vx * t - target) / 5.0).clamp(-1.0, 1.0)
            } else if self.follow {
                ((x - target) / 5.0).clamp(-1.0, 1.0)
            } else {
                0.0
            });
        }
    }

    /// What a simple controller reaches on Catch's random designs under the training
    /// disturbance: a yardstick for the learnt policies (`-- --nocapture` prints it).
    #[test]
    fn a_hand_written_catch_tracker_catches_most_objects() {
        let cfg = TaskEnvConfig::new(shared::task::TaskId::Catch);
        let indices: Vec<u64> = (0..250).collect();
        let r = summarise(&episodes(
            &TRACKER,
            &cfg,
            &indices,
            12345,
            &Progress::hidden(),
        ));
        eprintln!(
            "Catch tracker, 250 episodes, random designs, sigma {}: success {:.3} ({:.3}-{:.3})",
            cfg.sigma, r.success_rate, r.ci_low, r.ci_high
        );
        assert!(r.success_rate > 0.6, "{r:?}");
    }

    /// How many of the 250 evaluation episodes (random designs and shapes, sigma 0.5) some
    /// simple controller catches: 50 variants of the tracker (when to stop tracking, where to
    /// aim, whether to follow the object after), an episode counting once any variant succeeds.
    /// Not an upper bound of what a policy can reach, but it shows how far the learnt policies
    /// are from what the designs allow (BENCHMARKS.md, "Catch with success kept to the
    /// episode's end"). About 20 s in release: `cargo test --release -p codesign --lib
    /// catch_tracker_variants -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn catch_tracker_variants_catch_nearly_every_episode() {
        let cfg = TaskEnvConfig::new(shared::task::TaskId::Catch);
        let indices: Vec<u64> = (0..250).collect();
        let mut caught = [false; 250];
        let mut best = 0.0f64;
        let mut names = Vec::new();
        for stop in [8.0, 12.0, 15.0, 20.0, 30.0] {
            for offset in [-3.0, -1.5, 0.0, 1.5, 3.0] {
                for follow in [false, true] {
                    let p = CatchTracker {
                        stop,
                        offset,
                        follow,
                    };
                    let out = episodes(&p, &cfg, &indices, 12345, &Progress::hidden());
                    for o in out.iter().filter(|o| o.success) {
                        caught[o.index as usize] = true;
                    }
                    let r = summarise(&out).success_rate;
                    names.push(format!(
                        "stop {stop} offset {offset} follow {follow}: {r:.3}"
                    ));
                    best = best.max(r);
                }
            }
        }
        let any = caught.iter().filter(|c| **c).count() as f64 / 250.0;
        for n in &names {
            eprintln!("{n}");
        }
        eprintln!("best single variant {best:.3}; caught by some variant {any:.3}");
        assert!(any > 0.9, "{any}");
    }

    /// The Catch diagnostics' inputs: the checkpoint `CCO_POLICY` names (its path and the
    /// checkpoint), and the world it trained in, at `CCO_SIGMA` if given.
    fn catch_diagnostic_inputs() -> (String, crate::ppo::checkpoint::Checkpoint, TaskEnvConfig) {
        let path = std::env::var("CCO_POLICY").expect("CCO_POLICY names a Catch checkpoint");
        let bytes = std::fs::read(&path).expect("the checkpoint reads");
        let c = crate::ppo::checkpoint::Checkpoint::decode(&bytes).expect("a checkpoint");
        let mut cfg = TaskEnvConfig::trained(shared::task::TaskId::Catch, &c.env);
        if let Ok(s) = std::env::var("CCO_SIGMA") {
            cfg.sigma = s.parse().expect("CCO_SIGMA is a number");
            assert!(cfg.sigma >= 0.0, "CCO_SIGMA is at least 0");
        }
        (path, c, cfg)
    }

    /// How a trained Catch policy's evaluation episodes end: caught and held (success), caught
    /// and then lost, never caught, or at the horizon; with the longest run of caged steps
    /// (MEE > 0) of each failure and how many of each kind ended with the object past the
    /// world's x bounds (carried there in the basket, or thrown); then the approach: the
    /// episodes caught, the mean action index of their first caged step, the mean |action|
    /// (clipped to the action range, as the world clips it) over every episode's actions before
    /// its first caged step (all of them if it has none), and the success per shape; and how many
    /// of the caught-then-lost episodes the same policy would have kept by commanding the basket
    /// to rest a few actions after the catch. The policy
    /// comes from `CCO_POLICY` (a `train` checkpoint; tests run in `codesign/`, so give an
    /// absolute path):
    /// `CCO_POLICY=$PWD/runs/catch-latch-s1/checkpoint.bin cargo test --release -p codesign --lib
    /// catch_failures -- --ignored --nocapture` (BENCHMARKS.md, "Catch with success kept to the
    /// episode's end"). Its successes must be the evaluation's of the same episodes. `CCO_SIGMA`
    /// sets the disturbance (default: the sigma the policy trained with).
    #[test]
    #[ignore]
    fn catch_failures_of_a_trained_policy_by_kind() {
        const EPISODES: u64 = 250;
        let (path, c, cfg) = catch_diagnostic_inputs();
        let policy = FloatPolicy::of(&c, Sampling::Mean);
        let (x_lo, x_hi) = shared::task::success::CATCH_X_BOUNDS;
        let mut kinds = std::collections::BTreeMap::new();
        // Failures by kind that ended with the object past the world's x bounds.
        let mut outside = std::collections::BTreeMap::new();
        // Caught episodes, the sum of their first caged steps' indices, and the sum and count of
        // |action| before each episode's first caged step.
        let (mut caught, mut first_sum, mut speed, mut approach) = (0u32, 0u64, 0.0, 0u64);
        // Successes and episodes per shape.
        let mut per_shape = std::collections::BTreeMap::new();
        // The caught-then-lost episodes, with their first caged action.
        let mut lost = Vec::new();
        for i in 0..EPISODES {
            let mut env = TaskEnv::new(cfg.clone());
            let mut obs = vec![0.0; env.obs_dim()];
            let mut action = Vec::new();
            env.reset(derive_seed(12345, 0, i), &mut obs);
            let shape = env.shape().0;
            let (mut run, mut longest) = (0u32, 0u32);
            let (mut first, mut t) = (None, 0u64);
            let kind = loop {
                policy.act(&obs, &mut action);
                if first.is_none() {
                    speed += action[0].clamp(-1.0, 1.0).abs();
                    approach += 1;
                }
                let s = env.step(&action, &mut obs);
                if s.mee > 0.0 && first.is_none() {
                    first = Some(t);
                }
                t += 1;
                run = if s.mee > 0.0 { run + 1 } else { 0 };
                longest = longest.max(run);
                if s.terminated || s.truncated {
                    break match (s.success, longest > 0, s.truncated) {
                        (true, _, _) => "success",
                        (false, _, true) => "at the horizon",
                        (false, true, false) => "caught, then lost",
                        (false, false, false) => "never caught",
                    };
                }
            };
            // Where the object is at the end: past the world's x bounds (the basket carried it
            // or it flew there) or not.
            let x = env
                .scene_state()
                .expect("a reset episode has a scene")
                .object_xy()[0];
            let out = x <= x_lo || x >= x_hi;
            if kind != "success" {
                eprintln!(
                    "episode {i}: {kind}, longest caged run {longest} steps{}",
                    if out { ", object out of x bounds" } else { "" }
                );
                if out {
                    *outside.entry(kind).or_insert(0) += 1;
                }
            }
            *kinds.entry(kind).or_insert(0) += 1;
            let tally = per_shape.entry(shape).or_insert((0u32, 0u32));
            tally.0 += u32::from(kind == "success");
            tally.1 += 1;
            if let Some(t) = first {
                caught += 1;
                first_sum += t;
                if kind == "caught, then lost" {
                    lost.push((i, t));
                }
            }
        }
        eprintln!("{path}, sigma {}: {kinds:?}", cfg.sigma);
        eprintln!("of them ending with the object past x = {x_lo} or {x_hi}: {outside:?}");
        eprintln!(
            "caught {caught} of {EPISODES}, first caged at action {:.0} on average; mean |action| before \
             it {:.3}; success per shape (successes, episodes) {per_shape:?}",
            first_sum as f64 / f64::from(caught.max(1)),
            speed / approach as f64,
        );
        // Would stopping have kept them? Each lost episode replayed with the basket commanded to
        // rest `k` actions after its first caged one.
        let mut any = vec![false; lost.len()];
        for k in [0u64, 5, 15, 30, 60] {
            let kept: Vec<bool> = lost
                .par_iter()
                .map(|&(i, t)| {
                    let held = HeldFrom::new(&policy, t + k);
                    episode(&held, &cfg, derive_seed(12345, 0, i)).success
                })
                .collect();
            for (a, k) in any.iter_mut().zip(&kept) {
                *a |= *k;
            }
            eprintln!(
                "caught-then-lost episodes kept by stopping {k} actions after the catch: {} of {}",
                kept.iter().filter(|k| **k).count(),
                lost.len()
            );
        }
        let kept_by_a_stop = any.iter().filter(|a| **a).count();
        let successes = kinds.get("success").copied().unwrap_or(0) as usize;
        eprintln!(
            "kept by one of those stops: {kept_by_a_stop} of {}",
            lost.len()
        );
        eprintln!(
            "successes with those stops: {} of {EPISODES} ({:.3})",
            successes + kept_by_a_stop,
            (successes + kept_by_a_stop) as f64 / EPISODES as f64
        );
        // The walls of the lost episodes' baskets, kept by a stop or not, beside all designs':
        // the mean angle (degrees) of the wall on the side the object travels to (alpha0, the
        // right wall; 90 is upright, 180 flat).
        let alpha0 = |i: u64| episode_scene(&cfg, derive_seed(12345, 0, i)).0.values()[3];
        let mean_deg = |v: &[u64]| {
            v.iter().map(|&i| alpha0(i).to_degrees()).sum::<f64>() / v.len().max(1) as f64
        };
        let (kept, gone): (Vec<_>, Vec<_>) = lost.iter().zip(&any).partition(|(_, a)| **a);
        let kept: Vec<u64> = kept.iter().map(|((i, _), _)| *i).collect();
        let gone: Vec<u64> = gone.iter().map(|((i, _), _)| *i).collect();
        let all: Vec<u64> = (0..EPISODES).collect();
        eprintln!(
            "right wall's mean angle: lost and kept by a stop {:.0} deg, lost for good {:.0} deg, \
             all {EPISODES} designs {:.0} deg",
            mean_deg(&kept),
            mean_deg(&gone),
            mean_deg(&all)
        );
        // The breakdown is of the evaluation's own episodes: as many successes as it counts.
        let evaluated = evaluate(&policy, &cfg, EPISODES as usize, 12345);
        assert_eq!(
            successes, evaluated.successes,
            "the breakdown's episodes are not the evaluation's"
        );
    }

    /// A policy acting as `inner` until action `from`, then commanding 0 (Catch: the basket at
    /// rest). It counts the actions it gives: one episode per value.
    struct HeldFrom<'a> {
        inner: &'a dyn Policy,
        from: u64,
        taken: std::sync::atomic::AtomicU64,
    }

    impl<'a> HeldFrom<'a> {
        fn new(inner: &'a dyn Policy, from: u64) -> Self {
            HeldFrom {
                inner,
                from,
                taken: 0.into(),
            }
        }
    }

    impl Policy for HeldFrom<'_> {
        fn act(&self, obs: &[f64], action: &mut Vec<f64>) {
            self.inner.act(obs, action);
            let t = self
                .taken
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if t >= self.from {
                action.iter_mut().for_each(|a| *a = 0.0);
            }
        }
    }

    /// One Catch evaluation episode as `codesign trace --csv` writes it (`CCO_EPISODE`, default
    /// 0; `CCO_POLICY` and `CCO_SIGMA` as for `catch_failures`), with `CCO_HOLD_AT=T` commanding
    /// the basket to rest from action T on, to see whether stopping would have kept the object
    /// (BENCHMARKS.md, "What the carried-out Catch episodes are"). Without `CCO_HOLD_AT` it is
    /// `codesign trace`'s episode.
    #[test]
    #[ignore]
    fn catch_trace_of_one_episode_held_from() {
        let (path, c, cfg) = catch_diagnostic_inputs();
        let policy = FloatPolicy::of(&c, Sampling::Mean);
        let i: u64 = std::env::var("CCO_EPISODE").map_or(0, |e| e.parse().expect("a number"));
        let hold = std::env::var("CCO_HOLD_AT").map_or(u64::MAX, |h| {
            h.parse().expect("CCO_HOLD_AT is an action index")
        });
        let held = HeldFrom::new(&policy, hold);
        let seed = derive_seed(12345, 0, i);
        let (morphology, shape, scene) = episode_scene(&cfg, seed);
        let mut steps = Vec::new();
        let end = episode_traced(&held, &cfg, seed, &mut |s| steps.push(s));
        // Beside the CSV, every 15th action: the action and what our shaping's desired action
        // was in the state it was chosen in.
        let mut before = firmware_sim::scene::Scene::new(scene)
            .expect("the episode's scene")
            .state();
        for (t, s) in steps.iter().enumerate() {
            if t % 15 == 0 {
                let (_, _, desired) = crate::env::task::catch::aim(&morphology, &before);
                eprintln!("action {t}: {:.3}, ours' desired {desired:.3}", s.action[0]);
            }
            before = s.state;
        }
        let traced = crate::workflow::trace::Traced {
            policy: path.into(),
            morphology,
            shape,
            sigma: cfg.sigma,
            steps,
            end,
        };
        print!(
            "{}",
            crate::workflow::trace::csv(cfg.task, cfg.fidelity, &traced)
        );
        eprintln!("{end:?}");
    }
}
