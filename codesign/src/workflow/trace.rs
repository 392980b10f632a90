//! One evaluation episode of a trained policy, action by action: what `evaluate` counts as one
//! success or failure, opened up to see how it came about. The episode is the evaluation's own
//! (episode `i` of `evaluate --seed S` is episode `i` here, bit for bit).

use std::fmt::Write as _;
use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::rng::derive_seed;
use shared::task::{Morphology, ShapeId, TaskId};

use crate::env::task::{TaskEnvConfig, episode_scene};
use crate::error::Result;
use crate::eval::{EpisodeEnd, FloatPolicy, Sampling, TracedStep, episode_traced};
use crate::workflow::evaluate::float_policy_world;

/// Which episode of which evaluation.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Checkpoint of a `train` run, or the run's folder.
    pub policy: PathBuf,
    /// The task the policy is for.
    pub task: TaskId,
    /// Episode index of the evaluation.
    pub episode: u64,
    /// Seed of the evaluation's episodes.
    pub seed: u64,
    /// Disturbance sigma; `None`: the policy's training sigma.
    pub sigma: Option<f64>,
    /// Pin the design; random per episode otherwise.
    pub morphology: Option<Vec<f64>>,
    /// Pin the shape (name or index); random per episode otherwise.
    pub shape: Option<String>,
    /// World fidelity.
    pub fidelity: Fidelity,
    /// The mean action or a sample.
    pub sampling: Sampling,
}

/// A traced episode.
#[derive(Clone, Debug)]
pub struct Traced {
    /// The checkpoint's file.
    pub policy: PathBuf,
    /// The episode's design.
    pub morphology: Morphology,
    /// The episode's shape.
    pub shape: ShapeId,
    /// Its disturbance sigma.
    pub sigma: f64,
    /// Every action, in order.
    pub steps: Vec<TracedStep>,
    /// How it ended.
    pub end: EpisodeEnd,
}

/// Runs the episode.
pub fn run(a: &Trace) -> Result<Traced> {
    let mut cfg = TaskEnvConfig::new(a.task);
    cfg.shape = crate::inputs::shape(a.task, a.shape.as_deref())?;
    cfg.fidelity = a.fidelity;
    let (policy, c) = float_policy_world(
        &a.policy,
        a.task,
        a.sigma,
        a.morphology.as_deref(),
        &mut cfg,
    )?;
    let seed = derive_seed(a.seed, 0, a.episode);
    let (morphology, shape, _) = episode_scene(&cfg, seed);
    let mut steps = Vec::with_capacity(cfg.horizon as usize);
    let end = episode_traced(&FloatPolicy::of(&c, a.sampling), &cfg, seed, &mut |s| {
        steps.push(s)
    });
    Ok(Traced {
        policy,
        morphology,
        shape,
        sigma: cfg.sigma,
        steps,
        end,
    })
}

/// The CSV's columns after the actions: the tool's and the object's pose and twist, the joints,
/// then the step's terms.
const STATE_COLUMNS: [&str; 24] = [
    "tool_x",
    "tool_y",
    "tool_z",
    "tool_roll",
    "tool_pitch",
    "tool_yaw",
    "tool_vx",
    "tool_vy",
    "tool_vz",
    "tool_wx",
    "tool_wy",
    "tool_wz",
    "object_x",
    "object_y",
    "object_z",
    "object_roll",
    "object_pitch",
    "object_yaw",
    "object_vx",
    "object_vy",
    "object_vz",
    "object_wx",
    "object_wy",
    "object_wz",
];

/// The episode as CSV: per action its index, the time at its end (s), the action (as the policy
/// gave it; the world clips it to [-1, 1]), the state after it (positions in the task's units,
/// angles in rad; joints 0-6), the MEE (J), the caging term, the reward and the verdict so far.
pub fn csv(task: TaskId, fidelity: Fidelity, t: &Traced) -> String {
    let spec = task.spec();
    let period = fidelity.action_period(task);
    let mut out = String::from("action,time_s");
    for a in spec.actions {
        let _ = write!(out, ",a_{}", a.name);
    }
    for c in STATE_COLUMNS {
        let _ = write!(out, ",{c}");
    }
    for j in 0..7 {
        let _ = write!(out, ",joint_{j}");
    }
    out.push_str(",mee_j,caging,reward,success,terminated,truncated\n");
    for (i, s) in t.steps.iter().enumerate() {
        let _ = write!(out, "{i},{}", (i + 1) as f64 * period);
        let st = &s.state;
        let values = s
            .action
            .iter()
            .chain(&st.tool_pose)
            .chain(&st.tool_twist)
            .chain(&st.object_pose)
            .chain(&st.object_twist)
            .chain(&st.joints);
        for v in values {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{},{}",
            s.step.mee,
            s.step.caging,
            s.step.reward,
            s.step.success,
            s.step.terminated,
            s.step.truncated
        );
    }
    out
}
