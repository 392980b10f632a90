//! The four tasks as RL environments over the `firmware-sim` worlds: observation and action
//! layouts from `shared::task`, the reward `r = w_int r_int + w_suc r_suc + w_E MEE` with MEE from
//! `shared::mee`, and the success and truncation rules of docs/tasks.md.
//!
//! Every episode draws a design uniformly from the morphology bounds (valid designs only) and a
//! shape from the task's set (unless the environment is pinned to one design and shape, as for
//! evaluation), so that one universal policy learns them all.

use std::f64::consts::PI;

use firmware_sim::{Fidelity, Scene, SceneConfig};
use shared::mee::{min_escape_energy, point_in_polygon};
use shared::rng::Rng;
use shared::task::action::scale_action;
use shared::task::geometry::Basket;
use shared::task::observation::observe;
use shared::task::{MAX_ACTION, MAX_OBSERVATION, Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

use super::{Env, Step};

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
}

impl TaskEnvConfig {
    /// The task's defaults: training sigma, `w_E`, horizon, random designs, kinematic fidelity.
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
        }
    }
}

/// Catch: steps the object must stay in the basket *(ref)*.
pub const CATCH_HOLD_STEPS: u32 = 250;
/// Catch: slack around the basket polygon for "inside" *(ref)*, world units.
const CATCH_SLACK: f64 = 2.0;
/// VPush: success radius around the goal *(ref)*, m.
pub const VPUSH_GOAL_RADIUS: f64 = 0.4;
/// Panda-UPush: success radius around the goal *(ref)*, m.
pub const UPUSH_GOAL_RADIUS: f64 = 0.05;
/// Scoop: the lift that counts as success *(paper)*, m.
pub const SCOOP_LIFT: f64 = 0.06;

/// Progress terms kept from the previous step (each a distance or an angle error).
#[derive(Clone, Copy, Debug, Default)]
struct Progress {
    a: f64,
    b: f64,
    c: f64,
}

/// One task environment.
pub struct TaskEnv {
    config: TaskEnvConfig,
    scene: Option<Scene>,
    morphology: Morphology,
    shape: ShapeId,
    judge: Option<Judge>,
    last_action: f64,
    prev: Progress,
    /// The success reward was paid this episode (Catch's and Scoop's success last to the
    /// episode's end, the reward is paid once).
    paid: bool,
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn xy(p: &[f64]) -> [f64; 2] {
    [p[0], p[1]]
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

    /// Catch's ballistic prediction: where the object reaches the basket's height, and when.
    fn catch_landing(&self, s: &RobotState) -> (f64, f64) {
        let (x, y, vx, vy) = (
            s.object_pose[0],
            s.object_pose[1],
            s.object_twist[0],
            s.object_twist[1],
        );
        let g = shared::task::GRAVITY;
        let h = (y - s.tool_pose[1]).max(0.0);
        let t = (vy + (vy * vy + 2.0 * g * h).sqrt()) / g;
        (x + vx * t, t)
    }

    /// The progress terms of the state (what the intrinsic reward rewards reducing).
    fn progress(&self, s: &RobotState, mee: f64) -> Progress {
        let (o, t, g) = (xy(&s.object_pose), xy(&s.tool_pose), xy(&s.goal));
        let d = self.morphology.values();
        match self.config.task {
            TaskId::Catch => {
                let (x_land, t_land) = self.catch_landing(s);
                let centre = s.tool_pose[0] + d[0] / 2.0;
                let scale = self.config.task.spec().actions[0].scale;
                let v_des = ((x_land - centre) / t_land.max(1e-3)).clamp(-scale, scale) / scale;
                Progress {
                    a: (x_land - centre).abs(),
                    b: (v_des - self.last_action).abs(),
                    c: 0.0,
                }
            }
            TaskId::VPush => {
                let bearing = (g[1] - t[1]).atan2(g[0] - t[0]);
                Progress {
                    a: wrap(s.tool_pose[5] - bearing).abs(),
                    b: if mee > 0.0 { dist(o, g) } else { dist(t, o) },
                    c: if mee > 0.0 { 1.0 } else { 0.0 },
                }
            }
            TaskId::PandaUPush => {
                let to_obj = (o[1] - t[1]).atan2(o[0] - t[0]);
                let to_goal = (g[1] - o[1]).atan2(g[0] - o[0]);
                let caged = mee > 0.0;
                Progress {
                    a: wrap(s.tool_pose[5] - if caged { to_goal } else { to_obj }).abs(),
                    b: if caged { dist(o, g) } else { dist(t, o) },
                    c: if caged { 1.0 } else { 0.0 },
                }
            }
            TaskId::Scoop => Progress {
                a: -s.object_pose[2],
                b: 0.0,
                c: 0.0,
            },
        }
    }

    /// The intrinsic reward of going from `prev` to `now`. A switch of phase (caged or not) only
    /// re-bases the progress, it is not rewarded itself.
    fn intrinsic(&self, prev: Progress, now: Progress) -> f64 {
        match self.config.task {
            // Progress of |landing x - basket| plus progress of |desired v - a| (weights 1, 1).
            TaskId::Catch => (prev.a - now.a) + (prev.b - now.b),
            // Heading progress (weight 5); approach or push progress (weight 1).
            TaskId::VPush => {
                5.0 * (prev.a - now.a) + if prev.c == now.c { prev.b - now.b } else { 0.0 }
            }
            // Heading progress (weight 1); approach or push progress (weight 10).
            TaskId::PandaUPush => {
                if prev.c == now.c {
                    (prev.a - now.a) + 10.0 * (prev.b - now.b)
                } else {
                    0.0
                }
            }
            // Lift progress (weight 1000 per m: the 0.06 m of a success are worth 60, the size of
            // the caging term over an episode, w_E MEE ~ 100 x 0.01-0.03 J per step; at 10 per m
            // a 1 M-step run learnt to cage and never to lift).
            TaskId::Scoop => 1000.0 * (prev.a - now.a),
        }
    }
}

/// The success, termination and truncation rules of a task (docs/tasks.md), applied to the state
/// after every policy action; shared by the environment and the controller's episodes.
#[derive(Clone, Debug)]
pub struct Judge {
    task: TaskId,
    morphology: Morphology,
    shape: ShapeId,
    horizon: u32,
    /// Policy actions taken.
    t: u32,
    /// Catch: consecutive actions with the object in the basket.
    held: u32,
    /// Scoop: the cube's height at the start.
    start_z: f64,
    /// The success rule fired (Catch and Scoop keep success to the end of the episode).
    succeeded: bool,
}

impl Judge {
    /// The rules of an episode of `task` with this design and shape, starting in `start`.
    pub fn new(
        task: TaskId,
        morphology: Morphology,
        shape: ShapeId,
        horizon: u32,
        start: &RobotState,
    ) -> Judge {
        Judge {
            task,
            morphology,
            shape,
            horizon,
            t: 0,
            held: 0,
            start_z: start.object_pose[2],
            succeeded: false,
        }
    }

    /// Success, termination and truncation of the state reached by one more policy action.
    pub fn judge(&mut self, s: &RobotState) -> (bool, bool, bool) {
        self.t += 1;
        let (o, t) = (xy(&s.object_pose), xy(&s.tool_pose));
        let spec = self.task.spec();
        let horizon = self.t >= self.horizon;
        match self.task {
            TaskId::Catch => {
                let b = Basket::from_values(self.morphology.values());
                let rel = [o[0] - t[0], o[1] - t[1]];
                let poly = b.polygon();
                let inside = point_in_polygon(rel, &poly)
                    || (0..4).any(|i| {
                        shared::mee::distance_to_segment(rel, poly[i], poly[(i + 1) % 4])
                            <= CATCH_SLACK
                    });
                self.held = if inside { self.held + 1 } else { 0 };
                self.succeeded |= self.held >= CATCH_HOLD_STEPS;
                let shape = spec.shapes[self.shape.0 as usize];
                let bottom = o[1] - shape.kind.support(s.object_pose[5], -PI / 2.0);
                let on_table = !inside && bottom <= firmware_sim_table_top() + 0.05;
                let out = !(-40.0..=40.0).contains(&o[0]) || !(0.0..=60.0).contains(&o[1]);
                (self.succeeded, on_table || out, horizon)
            }
            TaskId::VPush => {
                let success = dist(o, xy(&s.goal)) < VPUSH_GOAL_RADIUS;
                let inside =
                    |p: [f64; 2]| (0.0..=5.0).contains(&p[0]) && (0.0..=5.0).contains(&p[1]);
                (success, success, horizon || !inside(o) || !inside(t))
            }
            TaskId::PandaUPush => {
                let success = dist(o, xy(&s.goal)) < UPUSH_GOAL_RADIUS;
                let inside =
                    |p: [f64; 2]| (0.2..=0.75).contains(&p[0]) && (-0.4..=0.4).contains(&p[1]);
                (success, success, horizon || !inside(o) || !inside(t))
            }
            // "Lifted at least 0.06 m within 1.0 s": once reached, the episode goes on to its end
            // and stays a success, as Catch's (holding the object caged keeps earning the MEE
            // term, so ending the episode at success made success cost income).
            TaskId::Scoop => {
                self.succeeded |= s.object_pose[2] - self.start_z >= SCOOP_LIFT;
                let lost = s.object_pose[0].abs() > 0.2 || s.object_pose[1].abs() > 0.2;
                (self.succeeded, lost, horizon)
            }
        }
    }
}

/// The Catch table's top, y (the world's constant, repeated here only as the number).
fn firmware_sim_table_top() -> f64 {
    firmware_sim::scene::CATCH_TABLE_TOP as f64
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
        self.judge = Some(Judge::new(
            self.config.task,
            self.morphology.clone(),
            shape,
            self.config.horizon,
            &state,
        ));
        let mee = min_escape_energy(&self.morphology, shape, &state);
        self.prev = self.progress(&state, mee);
        self.observe(&state, obs);
        self.scene = Some(scene);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let spec = self.config.task.spec();
        let a32: Vec<f32> = action.iter().map(|a| *a as f32).collect();
        let mut cmd = [0.0f64; MAX_ACTION];
        scale_action(spec.actions, &a32, &mut cmd);
        self.last_action = action[0].clamp(-1.0, 1.0);
        let steps = match self.config.fidelity {
            Fidelity::Kinematic => spec.timing.steps_per_action,
            Fidelity::Arm => spec.timing.period_cycles as u32,
        };
        let Some(scene) = self.scene.as_mut() else {
            return Step::default();
        };
        scene.set_command(&cmd[..spec.actions.len()]);
        scene.step_n(steps);
        let state = scene.state();
        let mee = min_escape_energy(&self.morphology, self.shape, &state);
        let now = self.progress(&state, mee);
        let r_int = self.intrinsic(self.prev, now);
        self.prev = now;
        let (success, terminated, truncated) = match self.judge.as_mut() {
            Some(j) => j.judge(&state),
            None => (false, true, false),
        };
        self.observe(&state, obs);
        let bonus = if success && !self.paid {
            self.paid = true;
            spec.success_reward
        } else {
            0.0
        };
        let reward = r_int + bonus + self.config.mee_weight * mee;
        Step {
            reward,
            terminated,
            truncated: truncated && !terminated,
            success,
            mee,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // The object starts at x = -30 with vx ~ N(10, 3) and lands near x = 0 after ~3 s: a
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
                let (x_land, _) = env.catch_landing(&s);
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
