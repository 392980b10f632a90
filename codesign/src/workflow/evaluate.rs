//! Evaluation as a library call: success rate (with its 95 % interval) and mean MEE of a
//! trained policy (float) or a blob (int8, in the training world or through the HIL control
//! path), on random designs and shapes or pinned ones, under a chosen disturbance; all episodes
//! or one shard of them.

use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::blob::{self, MAX_BLOB_LEN};
use shared::task::TaskId;

use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::{
    EpisodeOutcome, EvalResult, FloatPolicy, Sampling, controller_episodes, episodes, summarise,
};
use crate::export::Int8Policy;
use crate::io::read_bounded;
use crate::ppo::checkpoint::Checkpoint;
use crate::progress::Progress;
use crate::runs::train::{load_checkpoint, resolve_policy};
use crate::shard::{Shard, ShardOutcome, shard_indices, with_result};

/// One evaluation: the policy (a checkpoint or a blob), the world, and which episodes.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Checkpoint of a `train` run: the float policy.
    pub policy: Option<PathBuf>,
    /// Or a policy blob: the int8 policy with its design.
    pub blob: Option<PathBuf>,
    /// The task the policy is for.
    pub task: TaskId,
    /// Pin the design (values in schema order); random per episode otherwise.
    pub morphology: Option<Vec<f64>>,
    /// Pin the shape (name or index); random per episode otherwise.
    pub shape: Option<String>,
    /// Episodes of the whole evaluation.
    pub episodes: usize,
    /// Disturbance sigma; `None`: the policy's training sigma (a blob: the task's).
    pub sigma: Option<f64>,
    /// Episode length in actions; `None`: the policy's training horizon (a blob: the task's).
    pub horizon: Option<u32>,
    /// Seed of the episodes.
    pub seed: u64,
    /// World fidelity: the training world, or the HIL world in-process.
    pub fidelity: Fidelity,
    /// A blob through the runtime's `Controller` (its rate limiting, its policy clock on the
    /// 1 ms cycle) in the training world too: one step of the HIL path at a time, to measure
    /// where a gap between the two worlds comes from. At the arm fidelity a blob always runs so.
    pub controller: bool,
    /// Only this shard `(I, N)` of the episodes (I, I+N, I+2N, ...).
    pub shard: Option<(usize, usize)>,
    /// The float policy's mean action or a sample (a blob runs its mean, always).
    pub sampling: Sampling,
    /// No progress shown.
    pub quiet: bool,
}

/// What an evaluation measured.
#[derive(Clone, Debug)]
pub struct Evaluated {
    /// Task, policy, sigma, fidelity, design, shape and seed, as `evaluate --json` prints them.
    pub header: serde_json::Value,
    /// Every episode run, in index order.
    pub outcomes: Vec<EpisodeOutcome>,
    /// Their summary.
    pub result: EvalResult,
}

impl Evaluated {
    /// The shard file line of these episodes (`evaluate --shard`), for `codesign merge`.
    pub fn shard(&self, episodes: usize, shard: (usize, usize)) -> Shard {
        Shard {
            header: self.header.clone(),
            episodes,
            shard,
            outcomes: self.outcomes.iter().map(ShardOutcome::from).collect(),
        }
    }

    /// The header with the result: what `evaluate --json` prints.
    pub fn json(&self) -> serde_json::Value {
        with_result(self.header.clone(), &self.result)
    }
}

/// Runs the episodes (all of them, or the spec's shard's) and returns what they measured.
pub fn run(a: &Evaluation) -> Result<Evaluated> {
    let indices = shard_indices(a.episodes, a.shard)?;
    let progress = Progress::new("evaluate", indices.len() as u64, "episodes", a.quiet);
    let done = run_counted(a, &progress);
    progress.finish();
    done
}

/// [`run`], each episode counted on `progress` as it ends (`a.quiet` is not looked at).
pub(crate) fn run_counted(a: &Evaluation, progress: &Progress) -> Result<Evaluated> {
    if a.episodes == 0 {
        return Err(Error::setting("--episodes", " must be at least 1"));
    }
    let arm = a.fidelity == Fidelity::Arm;
    // Off the arm, the controller meets the robot's own state only where the training world is
    // the robot at 1 ms (Scoop's gripper joints); the Panda's joints, for one, exist on the arm
    // alone, and its controller would stop safely at once.
    let training_dt = a.task.spec().timing.physics_dt;
    if a.controller && !arm && training_dt != shared::task::ARM_PHYSICS_DT {
        return Err(Error::setting(
            "--controller",
            format!(
                ": {}'s training world steps {training_dt} s and has no robot state for the controller's 1 ms cycle; use --fidelity arm",
                a.task,
            ),
        ));
    }
    let mut cfg = TaskEnvConfig::new(a.task);
    cfg.shape = crate::inputs::shape(a.task, a.shape.as_deref())?;
    cfg.fidelity = a.fidelity;
    let indices = shard_indices(a.episodes, a.shard)?;
    if a.horizon == Some(0) {
        return Err(Error::setting("--horizon", " must be at least 1 action"));
    }
    let (outcomes, source) = match (&a.policy, &a.blob) {
        (Some(path), None) => {
            if a.controller {
                return Err(Error::setting(
                    "--controller",
                    " runs a blob through the runtime's controller: give --blob FILE",
                ));
            }
            let (path, c) =
                float_policy_world(path, a.task, a.sigma, a.morphology.as_deref(), &mut cfg)?;
            cfg.horizon = a.horizon.unwrap_or(cfg.horizon);
            let policy = FloatPolicy::of(&c, a.sampling);
            (episodes(&policy, &cfg, &indices, a.seed, progress), path)
        }
        (None, Some(path)) => {
            if a.sampling == Sampling::Stochastic {
                return Err(Error::setting(
                    "--stochastic",
                    " samples a trained policy's Gaussian; a blob holds only its int8 mean: give --policy CHECKPOINT",
                ));
            }
            let bytes = read_bounded(path, MAX_BLOB_LEN, "policy blob")?;
            let blob = blob::decode(&bytes).map_err(|e| Error::file(path, e))?;
            if blob.task() != a.task {
                return Err(Error::mismatch(
                    path,
                    format!("the blob is for {}, not {}", blob.task(), a.task),
                ));
            }
            if let Some(m) = crate::inputs::morphology(a.task, a.morphology.as_deref())?
                && m != blob.morphology
            {
                return Err(Error::mismatch(
                    path,
                    format!(
                        "the blob runs with the design {:?}; --morphology cannot change it",
                        blob.morphology.values()
                    ),
                ));
            }
            cfg.sigma = match a.sigma {
                Some(s) => crate::inputs::sigma(s)?,
                None => cfg.sigma,
            };
            cfg.morphology = Some(blob.morphology.clone());
            cfg.horizon = a.horizon.unwrap_or(cfg.horizon);
            let r = if arm || a.controller {
                controller_episodes(&blob, &cfg, &indices, a.seed, progress)?
            } else {
                episodes(&Int8Policy(&blob.network), &cfg, &indices, a.seed, progress)
            };
            (r, path.clone())
        }
        _ => {
            return Err(Error::Request(
                "give --policy CHECKPOINT or --blob FILE".into(),
            ));
        }
    };
    let task = a.task;
    let path_of = source.display().to_string();
    let header = serde_json::json!({
        "task": task.name(),
        "policy": path_of,
        "int8": a.blob.is_some(),
        "sigma": cfg.sigma,
        "horizon": cfg.horizon,
        "fidelity": a.fidelity.name(),
        "controller": a.blob.is_some() && (arm || a.controller),
        "morphology": cfg.morphology.as_ref().map(|m| m.values().to_vec()),
        "shape": cfg.shape.map(|s| task.spec().shapes[s.0 as usize].name),
        "seed": a.seed,
        "sampling": a.sampling,
    });
    let result = summarise(&outcomes);
    Ok(Evaluated {
        header,
        outcomes,
        result,
    })
}

/// The checkpoint `path` names (a run's folder: the file that stands for it), checked to be for
/// `task`, and its world in `cfg`: the training's MEE weight, horizon and reward form, the
/// disturbance (`sigma`, or the training's) and the design (`morphology` pinned, or random per
/// episode).
/// Returns the checkpoint's file and the checkpoint.
pub(crate) fn float_policy_world(
    path: &std::path::Path,
    task: TaskId,
    sigma: Option<f64>,
    morphology: Option<&[f64]>,
    cfg: &mut TaskEnvConfig,
) -> Result<(PathBuf, Checkpoint)> {
    let path = resolve_policy(path)?;
    let c = load_checkpoint(&path)?;
    let trained = c.task().map_err(|e| Error::file(&path, e))?;
    if trained != task {
        return Err(Error::mismatch(
            &path,
            format!("the policy is for {trained}, not {task}"),
        ));
    }
    *cfg = TaskEnvConfig {
        sigma: match sigma {
            Some(s) => crate::inputs::sigma(s)?,
            None => c.env.sigma,
        },
        morphology: crate::inputs::morphology(task, morphology)?,
        shape: cfg.shape,
        fidelity: cfg.fidelity,
        ..TaskEnvConfig::trained(task, &c.env)
    };
    Ok((path, c))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn asked(task: TaskId, controller: bool) -> Evaluation {
        Evaluation {
            policy: None,
            blob: Some(PathBuf::from("/nonexistent/policy.blob")),
            task,
            morphology: None,
            shape: None,
            episodes: 10,
            sigma: None,
            horizon: None,
            seed: 1,
            fidelity: Fidelity::Kinematic,
            controller,
            shard: None,
            sampling: Sampling::Mean,
            quiet: true,
        }
    }

    #[test]
    fn a_checkpoints_world_is_the_one_it_trained_in_with_what_was_asked() {
        let mut c = crate::ppo::checkpoint::tests::checkpoint();
        c.env.shaping = crate::env::task::Shaping::InFlight;
        (c.env.sigma, c.env.mee_weight, c.env.horizon) = (0.7, 0.3, 123);
        let path = written(&c, "world");
        let mut cfg = TaskEnvConfig::new(TaskId::VPush);
        cfg.fidelity = Fidelity::Arm;
        cfg.shape = Some(shared::task::ShapeId(1));
        float_policy_world(&path, TaskId::VPush, None, None, &mut cfg).unwrap();
        assert_eq!(cfg.shaping, crate::env::task::Shaping::InFlight);
        assert_eq!(
            (
                cfg.sigma,
                cfg.mee_weight,
                cfg.horizon,
                cfg.morphology.clone()
            ),
            (0.7, 0.3, 123, None)
        );
        assert_eq!(
            (cfg.fidelity, cfg.shape),
            (Fidelity::Arm, Some(shared::task::ShapeId(1)))
        );
        // What was asked wins over the training's.
        let midpoint = shared::task::Morphology::midpoint(TaskId::VPush);
        float_policy_world(
            &path,
            TaskId::VPush,
            Some(0.0),
            Some(midpoint.values()),
            &mut cfg,
        )
        .unwrap();
        assert_eq!((cfg.sigma, cfg.morphology.clone()), (0.0, Some(midpoint)));
        let e = float_policy_world(&path, TaskId::Catch, None, None, &mut cfg).unwrap_err();
        assert!(e.to_string().contains("not catch"), "{e}");
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    /// An untrained VPush policy (VPush's observation and action sizes, trained on a horizon of
    /// 300 actions), [`written`] for `name`.
    pub(crate) fn untrained_vpush(name: &str) -> PathBuf {
        let mut c = crate::ppo::checkpoint::tests::checkpoint();
        let spec = TaskId::VPush.spec();
        let (obs, act) = (spec.observation.len(), spec.actions.len());
        c.state.agent =
            crate::ppo::agent::Agent::new(obs, act, &[8], &mut shared::rng::Rng::new(4));
        c.state.adam = crate::ppo::adam::Adam::new(c.state.agent.len());
        c.state.obs_stats = crate::ppo::normalize::RunningStats::new(obs);
        written(&c, name)
    }

    /// `c` written to `checkpoint.bin` in a new temporary folder named for `name`; returns the
    /// file.
    fn written(c: &Checkpoint, name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("codesign-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("checkpoint.bin");
        std::fs::write(&path, c.encode()).unwrap();
        path
    }

    #[test]
    fn a_horizon_asked_for_cuts_the_episodes_there_and_is_in_the_header() {
        let path = untrained_vpush("horizon");
        let asked = |horizon| Evaluation {
            policy: Some(path.clone()),
            blob: None,
            horizon,
            episodes: 4,
            ..asked(TaskId::VPush, false)
        };
        let cut = run_counted(&asked(Some(7)), &Progress::hidden()).unwrap();
        assert_eq!(cut.header["horizon"], 7);
        assert!(
            cut.outcomes.iter().all(|o| o.actions <= 7),
            "{:?}",
            cut.outcomes
        );
        assert!(
            cut.outcomes.iter().any(|o| o.actions == 7),
            "{:?}",
            cut.outcomes
        );
        let trained = run_counted(&asked(None), &Progress::hidden()).unwrap();
        assert_eq!(trained.header["horizon"], 300);
        assert!(
            trained.outcomes.iter().any(|o| o.actions > 7),
            "{:?}",
            trained.outcomes
        );
        let e = run_counted(&asked(Some(0)), &Progress::hidden())
            .err()
            .unwrap();
        assert!(e.to_string().contains("--horizon"), "{e}");
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn the_controller_path_is_refused_where_training_physics_is_not_the_1_ms_cycle() {
        // The fine world steps 1 ms too, but only Scoop's holds the robot's state.
        for (task, fidelity) in TaskId::ALL
            .into_iter()
            .flat_map(|t| [(t, Fidelity::Kinematic), (t, Fidelity::KinematicFine)])
        {
            let a = Evaluation {
                fidelity,
                ..asked(task, true)
            };
            let e = run_counted(&a, &Progress::hidden())
                .err()
                .unwrap_or_else(|| panic!("{task}: evaluated a missing blob"))
                .to_string();
            // Scoop steps at 1 ms: it gets as far as reading the (missing) blob.
            let refused = e.contains("--controller");
            assert_eq!(refused, task != TaskId::Scoop, "{task} {fidelity}: {e}");
            assert!(
                refused || e.contains("/nonexistent/policy.blob"),
                "{task} {fidelity}: {e}"
            );
        }
    }
}
