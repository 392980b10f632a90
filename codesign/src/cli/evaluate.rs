//! `codesign evaluate`: success rate (with its 95 % interval) and mean MEE of a trained policy,
//! on random designs and shapes or pinned ones, under a chosen disturbance.

use std::io::Write;
use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::task::TaskId;

use super::train::load_checkpoint;
use crate::env::task::TaskEnvConfig;
use serde::{Deserialize, Serialize};

use crate::eval::{
    EpisodeOutcome, EvalResult, FloatPolicy, controller_episodes, episodes, summarise,
};
use crate::export::Int8Policy;
use crate::io::read_bounded;
use shared::blob::{self, MAX_BLOB_LEN};

/// What `evaluate` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct EvaluateArgs {
    /// Checkpoint of a `train` run (`<out>/checkpoint.bin`): the float policy.
    #[arg(long, conflicts_with = "blob", required_unless_present = "blob")]
    pub policy: Option<PathBuf>,
    /// A policy blob from `codesign export`: the int8 policy with its design. With `--fidelity
    /// arm` it runs exactly the HIL control path (the robot of `firmware-sim serve` and
    /// `shared::control::Controller`) in this process.
    #[arg(long)]
    pub blob: Option<PathBuf>,
    /// The task the policy is for.
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// Pin the design (values in schema order, comma-separated); random per episode otherwise
    /// (a blob runs with its own design).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub morphology: Option<Vec<f64>>,
    /// Pin the shape (name or index); random per episode otherwise.
    #[arg(long)]
    pub shape: Option<String>,
    /// Episodes.
    #[arg(long, default_value_t = 250)]
    pub episodes: usize,
    /// Disturbance sigma (default: the one the policy trained with; a blob: the task's training
    /// sigma).
    #[arg(long, allow_negative_numbers = true)]
    pub sigma: Option<f64>,
    /// Seed of the episodes.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// World fidelity: kinematic (training world) or arm (the HIL world, in-process).
    #[arg(long, value_enum, default_value_t = Fidelity::Kinematic)]
    pub fidelity: Fidelity,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Run only shard I of N (episodes I, I+N, I+2N, ...) and print its episodes as JSON for
    /// `codesign merge`, which gives the unsharded result bit for bit.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
}

/// Parses `I/N` with `I < N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard '{s}': expected I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if i < n { Ok((i, n)) } else { Err(bad()) }
}

/// The episode indices of a shard (all of them without one).
fn shard_indices(episodes: usize, shard: Option<(usize, usize)>) -> Result<Vec<u64>, String> {
    let (i, n) = shard.unwrap_or((0, 1));
    if n > episodes {
        return Err(format!(
            "--shard {i}/{n}: more shards than the {episodes} episodes"
        ));
    }
    Ok((i..episodes).step_by(n).map(|k| k as u64).collect())
}

/// One episode in a shard file (the return as `null` where none is computed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardOutcome {
    /// Episode index.
    pub index: u64,
    /// Success.
    pub success: bool,
    /// Mean MEE, J.
    pub mee: f64,
    /// Return, if computed.
    pub ret: Option<f64>,
}

impl From<&EpisodeOutcome> for ShardOutcome {
    fn from(o: &EpisodeOutcome) -> Self {
        ShardOutcome {
            index: o.index,
            success: o.success,
            mee: o.mee,
            ret: o.ret.is_finite().then_some(o.ret),
        }
    }
}

impl From<&ShardOutcome> for EpisodeOutcome {
    fn from(o: &ShardOutcome) -> Self {
        EpisodeOutcome {
            index: o.index,
            success: o.success,
            mee: o.mee,
            ret: o.ret.unwrap_or(f64::NAN),
        }
    }
}

/// What `evaluate --shard` prints: what was evaluated, and the shard's episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// Task, policy, sigma, fidelity, design, shape and seed, as `evaluate --json` prints them.
    pub header: serde_json::Value,
    /// Episodes of the whole evaluation.
    pub episodes: usize,
    /// (I, N).
    pub shard: (usize, usize),
    /// The shard's episodes.
    pub outcomes: Vec<ShardOutcome>,
}

/// `header` with the result added: what `evaluate --json` prints.
pub fn with_result(header: serde_json::Value, r: &EvalResult) -> serde_json::Value {
    let mut v = header;
    v["result"] = serde_json::to_value(r).unwrap_or(serde_json::Value::Null);
    v
}

/// Runs `evaluate` and prints the result.
pub fn run(a: EvaluateArgs, out: &mut impl Write) -> Result<EvalResult, String> {
    if a.episodes == 0 {
        return Err("--episodes must be at least 1".into());
    }
    let arm = a.fidelity == Fidelity::Arm;
    let mut cfg = TaskEnvConfig::new(a.task);
    cfg.shape = super::args::shape(a.task, a.shape.as_deref())?;
    if arm {
        cfg.fidelity = Fidelity::Arm;
    }
    let indices = shard_indices(a.episodes, a.shard)?;
    let (outcomes, source) = match (&a.policy, &a.blob) {
        (Some(path), None) => {
            let c = load_checkpoint(path)?;
            let task = c.task().map_err(|e| e.to_string())?;
            if task != a.task {
                return Err(format!(
                    "{}: the policy is for {task}, not {}",
                    path.display(),
                    a.task
                ));
            }
            cfg.mee_weight = c.env.mee_weight;
            cfg.horizon = c.env.horizon;
            cfg.sigma = match a.sigma {
                Some(s) => super::args::sigma(s)?,
                None => c.env.sigma,
            };
            cfg.morphology = super::args::morphology(task, a.morphology.as_deref())?;
            let policy = FloatPolicy {
                agent: &c.state.agent,
                obs_stats: &c.state.obs_stats,
            };
            (episodes(&policy, &cfg, &indices, a.seed), path)
        }
        (None, Some(path)) => {
            let bytes =
                read_bounded(path, MAX_BLOB_LEN, "policy blob").map_err(|e| e.to_string())?;
            let blob = blob::decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
            if blob.task() != a.task {
                return Err(format!(
                    "{}: the blob is for {}, not {}",
                    path.display(),
                    blob.task(),
                    a.task
                ));
            }
            if let Some(m) = super::args::morphology(a.task, a.morphology.as_deref())?
                && m != blob.morphology
            {
                return Err(format!(
                    "{}: the blob runs with the design {:?}; --morphology cannot change it",
                    path.display(),
                    blob.morphology.values()
                ));
            }
            cfg.sigma = match a.sigma {
                Some(s) => super::args::sigma(s)?,
                None => cfg.sigma,
            };
            cfg.morphology = Some(blob.morphology.clone());
            let r = if arm {
                controller_episodes(&blob, &cfg, &indices, a.seed)?
            } else {
                episodes(&Int8Policy(&blob.network), &cfg, &indices, a.seed)
            };
            (r, path)
        }
        _ => return Err("give --policy CHECKPOINT or --blob FILE".into()),
    };
    let task = a.task;
    let path_of = source.display().to_string();
    let header = serde_json::json!({
        "task": task.name(),
        "policy": path_of,
        "int8": a.blob.is_some(),
        "sigma": cfg.sigma,
        "fidelity": a.fidelity.name(),
        "morphology": cfg.morphology.as_ref().map(|m| m.values().to_vec()),
        "shape": cfg.shape.map(|s| task.spec().shapes[s.0 as usize].name),
        "seed": a.seed,
    });
    if let Some((i, n)) = a.shard {
        let shard = Shard {
            header,
            episodes: a.episodes,
            shard: (i, n),
            outcomes: outcomes.iter().map(ShardOutcome::from).collect(),
        };
        let json = serde_json::to_string(&shard).map_err(|e| e.to_string())?;
        let _ = writeln!(out, "{json}");
        return Ok(summarise(&outcomes));
    }
    let r = summarise(&outcomes);
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if a.json {
        writeln!(out, "{}", with_result(header, &r))
    } else {
        let path = if a.blob.is_some() {
            if arm {
                "blob through the HIL control path"
            } else {
                "blob (int8)"
            }
        } else {
            "float policy"
        };
        let ret = if r.mean_return.is_finite() {
            format!(", mean return {:.1}", r.mean_return)
        } else {
            String::new()
        };
        writeln!(
            out,
            "{task} ({path}, {} fidelity): success {:.3} (95% CI {:.3}-{:.3}, {} of {} episodes), mean MEE {:.4} J{ret}",
            a.fidelity, r.success_rate, r.ci_low, r.ci_high, r.successes, r.episodes, r.mean_mee
        )
    };
    Ok(r)
}
