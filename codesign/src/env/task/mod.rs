//! The four tasks as RL environments over the `firmware-sim` worlds: observation and action
//! layouts from `shared::task`, the reward `r = w_int r_int + w_suc r_suc + w_E MEE` with MEE from
//! `shared::mee`, and the success, termination and truncation rules of `docs/tasks.md`
//! (`shared::task::success`, which the runtime applies too). Each task's reward rules (its
//! progress terms, the weights of its intrinsic reward, its MEE term) are one module (`catch`,
//! `vpush`, `upush`, `scoop`) registered in [`rules`].
//!
//! Every episode draws a design uniformly from the morphology bounds (valid designs only) and a
//! shape from the task's set (unless the environment is pinned to one design and shape, as for
//! evaluation), so that one universal policy learns them all.

use std::f64::consts::PI;

use firmware_sim::{Fidelity, Scene, SceneConfig};
use shared::mee::min_escape_energy;
use shared::rng::Rng;
use shared::task::action::scale_action;
use shared::task::observation::observe;
use shared::task::{MAX_ACTION, MAX_OBSERVATION, Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

use super::{Env, Step};

pub(crate) mod catch;
mod scoop;
mod upush;
mod vpush;

pub use shared::task::success::{
    CATCH_HOLD_STEPS, Judge, JudgeState, SCOOP_LIFT, UPUSH_GOAL_RADIUS, VPUSH_GOAL_RADIUS, Verdict,
};

/// How a task environment is set up.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskEnvConfig {
    /// The task.
    pub task: TaskId,
    /// Disturbance sigma.
    pub sigma: f64,
    /// Weight `w_E` of the MEE term; 0 is the "w/o MEE" ablation.
    pub mee_weight: f64,
    /// Episode horizon, policy actions.
    pub horizon: u32,
    /// Pin every episode to this design (evaluation, optimisation); drawn uniformly otherwise.
    pub morphology: Option<Morphology>,
    /// Pin every episode to this shape; drawn from the task's set otherwise.
    pub shape: Option<ShapeId>,
    /// World fidelity (training: kinematic).
    pub fidelity: Fidelity,
    /// Which form of the task's intrinsic reward trains (only Catch has two).
    pub shaping: Shaping,
}

/// The form of a task's intrinsic reward: ours, or the authors' code's where ours differs from
/// it (`docs/tasks.md` says how, per task), or ours with the phase where it misleads (the
/// object lying in Catch's basket) left out or replaced.
/// Only Catch has the other forms today; the other tasks have ours alone, and a config asking
/// them for another is refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shaping {
    /// The task module's own form. A file that names no form means this one: every run before
    /// Catch's default became [`Shaping::Rest`] (2026-12-24) was trained on it, and wrote none.
    #[default]
    Ours,
    /// The authors' form.
    Authors,
    /// Ours while the object is in flight, none while it lies in the basket (Catch): once the
    /// object has landed there is no landing left to aim at.
    #[serde(rename = "in-flight")]
    InFlight,
    /// Ours while the object is in flight; once it lies in the basket, the basket's centre aims
    /// at the object where it lies and the action at rest (Catch): a landed object's landing is
    /// where it is, and nothing is left to chase.
    Rest,
    /// Ours while the object is in flight, the authors' while it lies in the basket (Catch):
    /// their landing is fixed at the start, so once the object has landed theirs pulls the
    /// basket to a fixed point and a basket drifting away from it loses pay at every step.
    #[serde(rename = "authors-landed")]
    AuthorsLanded,
    /// The rest form, with a charge for every world unit the basket travels while the object
    /// lies in it (Catch): a caught object is held by a basket at rest, and a steady drift,
    /// which the rest form's progress terms do not see, carries it out of the world.
    Still,
}

impl Shaping {
    /// Every form, in the order they were added (a checkpoint stores a form by that order).
    pub const ALL: [Shaping; 6] = [
        Shaping::Ours,
        Shaping::Authors,
        Shaping::InFlight,
        Shaping::Rest,
        Shaping::AuthorsLanded,
        Shaping::Still,
    ];

    /// The form a file's silence means (for `skip_serializing_if`, which keeps older runs'
    /// files byte for byte).
    pub fn is_ours(&self) -> bool {
        *self == Shaping::Ours
    }

    /// The form's name in a training config (`"shaping"`).
    pub fn name(self) -> &'static str {
        match self {
            Shaping::Ours => "ours",
            Shaping::Authors => "authors",
            Shaping::InFlight => "in-flight",
            Shaping::Rest => "rest",
            Shaping::AuthorsLanded => "authors-landed",
            Shaping::Still => "still",
        }
    }

    /// Whether `task` has this form: every task has its own, Catch alone the others.
    pub fn exists_for(self, task: TaskId) -> bool {
        self == Shaping::Ours || task == TaskId::Catch
    }
}

impl TaskEnvConfig {
    /// The world a run trained in (`env`: its checkpoint's settings) for `task`: its sigma,
    /// `w_E`, horizon and reward form; random designs and shapes, kinematic fidelity.
    pub fn trained(task: TaskId, env: &crate::ppo::checkpoint::EnvSettings) -> Self {
        TaskEnvConfig {
            sigma: env.sigma,
            mee_weight: env.mee_weight,
            horizon: env.horizon,
            shaping: env.shaping,
            ..TaskEnvConfig::new(task)
        }
    }

    /// The task's defaults: training sigma, `w_E`, horizon, reward form, random designs,
    /// kinematic fidelity.
    pub fn new(task: TaskId) -> Self {
        let spec = task.spec();
        TaskEnvConfig {
            task,
            sigma: spec.disturbance.train_sigma,
            mee_weight: spec.mee_reward_weight,
            horizon: spec.timing.horizon_actions,
            morphology: None,
            shape: None,
            fidelity: Fidelity::Kinematic,
            shaping: rules(task).training().shaping,
        }
    }
}

/// Progress terms kept from the previous step: what a task's intrinsic reward rewards
/// reducing (each a distance, an angle error or a phase flag; each task module says which).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Progress {
    /// The first term.
    pub a: f64,
    /// The second term.
    pub b: f64,
    /// The third term (a phase flag where a task has phases).
    pub c: f64,
}

/// What the design, shape and start of an episode are, for a task's rules.
#[derive(Clone, Debug)]
pub struct Episode {
    /// The design.
    pub morphology: Morphology,
    /// The object's shape.
    pub shape: ShapeId,
    /// The world's state at the episode's start.
    pub start: RobotState,
    /// The intrinsic reward's form.
    pub shaping: Shaping,
}

/// One task's rules over its world: the progress terms its intrinsic reward rewards reducing,
/// that reward as named, weighted terms, and its MEE term. One implementation
/// per task module; [`rules`] is the registry.
pub trait Rules: Sync {
    /// The progress terms of state `s` (`last_action`: the first action entry, in [-1, 1]).
    fn progress(&self, ep: &Episode, s: &RobotState, mee: f64, last_action: f64) -> Progress;
    /// The intrinsic reward of going from `prev` to `now` in episode `ep`. A switch of phase
    /// (caged or not) only re-bases the progress, it is not rewarded itself.
    fn intrinsic(&self, ep: &Episode, prev: Progress, now: Progress) -> f64;
    /// What the reward's weight `w_E` multiplies: the fast MEE `mee` (J) in the unit of the
    /// authors' caging term, so that `w_E` is their weight (`docs/tasks.md` shows each
    /// conversion).
    fn mee_term(&self, ep: &Episode, mee: f64) -> f64;
    /// The task's training defaults that are not common to all tasks.
    fn training(&self) -> TrainingDefaults;
}

/// A task's own training defaults (`docs/tasks.md`, "Lower level: the learner", says where each
/// comes from); everything else is [`crate::ppo::train::PpoConfig`]'s default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainingDefaults {
    /// Environment steps.
    pub steps: u64,
    /// PPO's learning rate (annealed to 0).
    pub learning_rate: f64,
    /// Normalise the observations and scale the rewards by running statistics (CleanRL's);
    /// `false` is the authors' (Stable-Baselines3 without `VecNormalize`).
    pub normalize: bool,
    /// Which of a run's policies the paper comparison evaluates and searches with.
    pub evaluated: Evaluated,
    /// The intrinsic reward's form a run trains on unless its config says another.
    pub shaping: Shaping,
}

/// A training run's policy that stands for it: its end, or its best training success.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Evaluated {
    /// The final checkpoint (`checkpoint.bin`).
    Final,
    /// The checkpoint at the best success over the last 100 training episodes (`best.bin`), the
    /// authors' `SaveBestModelCallback`.
    Best,
}

/// The rules of `task`: the one place a task is registered with the environments.
pub fn rules(task: TaskId) -> &'static dyn Rules {
    match task {
        TaskId::Catch => &catch::Catch,
        TaskId::VPush => &vpush::VPush,
        TaskId::PandaUPush => &upush::UPush,
        TaskId::Scoop => &scoop::Scoop,
    }
}

/// One task environment.
pub struct TaskEnv {
    config: TaskEnvConfig,
    scene: Option<Scene>,
    morphology: Morphology,
    shape: ShapeId,
    judge: Option<Judge>,
    /// The world's state at the episode's start.
    start: RobotState,
    last_action: f64,
    prev: Progress,
    /// The success reward was paid this episode (Catch's and Scoop's success last to the
    /// episode's end, the reward is paid once).
    paid: bool,
}

/// An angle wrapped into [-pi, pi).
pub(crate) fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// The distance between two planar points.
pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl TaskEnv {
    /// An environment; call [`Env::reset`] before stepping.
    pub fn new(config: TaskEnvConfig) -> TaskEnv {
        let morphology = Morphology::midpoint(config.task);
        TaskEnv {
            config,
            scene: None,
            morphology,
            shape: ShapeId(0),
            judge: None,
            start: RobotState::ZERO,
            last_action: 0.0,
            prev: Progress::default(),
            paid: false,
        }
    }

    /// The design of the current episode.
    pub fn morphology(&self) -> &Morphology {
        &self.morphology
    }

    /// The shape of the current episode.
    pub fn shape(&self) -> ShapeId {
        self.shape
    }

    /// The scene's state now (None before the first reset).
    pub fn scene_state(&mut self) -> Option<RobotState> {
        self.scene.as_mut().map(|s| s.state())
    }

    fn observe(&self, state: &RobotState, obs: &mut [f64]) {
        let mut o = [0.0f32; MAX_OBSERVATION];
        // The shape is one of the task's (drawn from its set) and the buffer is the maximum size.
        let n = observe(&self.morphology, self.shape, state, &mut o).unwrap_or(0);
        for (d, s) in obs.iter_mut().zip(&o[..n]) {
            *d = *s as f64;
        }
    }

    fn episode(&self) -> Episode {
        Episode {
            morphology: self.morphology.clone(),
            shape: self.shape,
            start: self.start,
            shaping: self.config.shaping,
        }
    }
}

/// The design, shape and scene of the episode from `seed`: the design drawn uniformly from the
/// bounds (valid ones only) and the shape from the set, unless `config` pins them. Both draws
/// happen whether or not they are pinned, so pinning one does not change the other's sequence.
pub fn episode_scene(config: &TaskEnvConfig, seed: u64) -> (Morphology, ShapeId, SceneConfig) {
    let mut rng = Rng::new(seed);
    let task = config.task;
    let spec = task.spec();
    let drawn = loop {
        let v: Vec<f64> = spec
            .morphology
            .iter()
            .map(|p| rng.uniform(p.lower, p.upper))
            .collect();
        if let Ok(m) = Morphology::new(task, &v) {
            break m;
        }
    };
    let drawn_shape = ShapeId((rng.next_u64() % spec.shapes.len() as u64) as u8);
    let morphology = config.morphology.clone().unwrap_or(drawn);
    let shape = config.shape.unwrap_or(drawn_shape);
    let mut sc = SceneConfig::new(morphology.clone(), shape, rng.next_u64()).sigma(config.sigma);
    sc.fidelity = config.fidelity;
    (morphology, shape, sc)
}

impl Env for TaskEnv {
    fn obs_dim(&self) -> usize {
        self.config.task.spec().observation.len()
    }

    fn act_dim(&self) -> usize {
        self.config.task.spec().actions.len()
    }

    fn reset(&mut self, seed: u64, obs: &mut [f64]) {
        let (morphology, shape, sc) = episode_scene(&self.config, seed);
        // The design was checked, the shape is the task's and sigma was validated by the caller:
        // a scene error here is a bug, not an input error.
        let mut scene = Scene::new(sc).expect("valid scene config");
        self.morphology = morphology;
        self.shape = shape;
        self.last_action = 0.0;
        self.paid = false;
        let state = scene.state();
        self.start = state;
        self.judge = Some(Judge::new(
            self.config.task,
            self.morphology.clone(),
            shape,
            self.config.horizon,
            &state,
        ));
        let mee = min_escape_energy(&self.morphology, shape, &state);
        self.prev = rules(self.config.task).progress(&self.episode(), &state, mee, 0.0);
        self.observe(&state, obs);
        self.scene = Some(scene);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let spec = self.config.task.spec();
        let a32: Vec<f32> = action.iter().map(|a| *a as f32).collect();
        let mut cmd = [0.0f64; MAX_ACTION];
        scale_action(spec.actions, &a32, &mut cmd);
        self.last_action = action[0].clamp(-1.0, 1.0);
        let steps = self.config.fidelity.steps_per_action(self.config.task);
        let Some(scene) = self.scene.as_mut() else {
            return Step::default();
        };
        scene.set_command(&cmd[..spec.actions.len()]);
        scene.step_n(steps);
        let state = scene.state();
        let mee = min_escape_energy(&self.morphology, self.shape, &state);
        let rules = rules(self.config.task);
        let episode = self.episode();
        let now = rules.progress(&episode, &state, mee, self.last_action);
        let r_int = rules.intrinsic(&episode, self.prev, now);
        self.prev = now;
        let Verdict {
            success,
            terminated,
            truncated,
        } = match self.judge.as_mut() {
            Some(j) => j.judge(&state),
            None => Verdict {
                terminated: true,
                ..Verdict::default()
            },
        };
        self.observe(&state, obs);
        let bonus = if success && !self.paid {
            self.paid = true;
            spec.success_reward
        } else {
            0.0
        };
        let mee_term = rules.mee_term(&episode, mee);
        let reward = r_int + bonus + self.config.mee_weight * mee_term;
        Step {
            reward,
            terminated,
            truncated: truncated && !terminated,
            success,
            mee,
            caging: mee_term,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reward_forms_name_is_the_one_configs_spell() {
        for f in Shaping::ALL {
            assert_eq!(
                serde_json::to_string(&f).unwrap(),
                format!("\"{}\"", f.name())
            );
        }
    }

    #[test]
    fn every_task_resets_and_steps_with_finite_rewards() {
        for task in TaskId::ALL {
            let mut env = TaskEnv::new(TaskEnvConfig::new(task));
            let mut obs = vec![0.0; env.obs_dim()];
            env.reset(1, &mut obs);
            assert!(obs.iter().all(|v| v.is_finite()));
            for k in 0..50 {
                let a: Vec<f64> = (0..env.act_dim())
                    .map(|i| ((k + i) as f64 * 0.3).sin())
                    .collect();
                let s = env.step(&a, &mut obs);
                assert!(s.reward.is_finite() && s.mee >= 0.0, "{task}: {s:?}");
                if s.terminated || s.truncated {
                    break;
                }
            }
        }
    }

    #[test]
    fn same_seed_same_episode() {
        for task in TaskId::ALL {
            let run = || {
                let mut env = TaskEnv::new(TaskEnvConfig::new(task));
                let mut obs = vec![0.0; env.obs_dim()];
                env.reset(9, &mut obs);
                let mut total = 0.0;
                for _ in 0..30 {
                    total += env.step(&vec![0.5; env.act_dim()], &mut obs).reward;
                }
                (
                    total.to_bits(),
                    obs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                )
            };
            assert_eq!(run(), run(), "{task}");
        }
    }

    #[test]
    fn a_basket_left_under_the_falling_object_catches_it() {
        // The object starts at x = -30 with vx ~ N(10, 4.24) and lands near x = 0 after ~3 s: a
        // basket driven under it and then stopped catches it, so the success rule can fire.
        let mut cfg = TaskEnvConfig::new(TaskId::Catch);
        cfg.sigma = 0.0;
        let mut env = TaskEnv::new(cfg);
        let mut obs = vec![0.0; env.obs_dim()];
        let mut successes = 0;
        for seed in 0..5 {
            env.reset(seed, &mut obs);
            for _ in 0..700 {
                // Basket centre under the predicted landing point: a simple tracking controller.
                let s = env.scene.as_mut().unwrap().state();
                let (x_land, _) = catch::landing(&s);
                let centre = s.tool_pose[0] + env.morphology.values()[0] / 2.0;
                // Once the object is down in the basket, stop and hold.
                let a = if s.object_pose[1] < 15.0 {
                    -s.tool_twist[0] / 20.0
                } else {
                    ((x_land - centre) / 5.0).clamp(-1.0, 1.0)
                };
                let step = env.step(&[a], &mut obs);
                if step.terminated || step.truncated {
                    successes += step.success as u32;
                    break;
                }
            }
        }
        assert!(
            successes >= 3,
            "the tracking controller caught {successes} of 5"
        );
    }
}

#[cfg(test)]
mod rule_tests;

#[cfg(test)]
mod cage_tests;
#[cfg(test)]
mod fidelity_tests;
