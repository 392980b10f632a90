//! `codesign evaluate`: success rate (with its 95 % interval) and mean MEE of a trained policy
//! or a blob (`codesign::workflow::evaluate`), printed as text, JSON or a shard's line.

use std::io::Write;
use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::task::TaskId;

use crate::eval::EvalResult;
use crate::shard::parse_shard;
use crate::workflow::evaluate::Evaluation;

/// What `evaluate` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct EvaluateArgs {
    /// Checkpoint of a `train` run (`<out>/checkpoint.bin`, `<out>/best.bin`), or the run's folder
    /// for the policy that stands for it (its task's choice of `best.bin`
    /// or `checkpoint.bin`, `docs/tasks.md`): the float policy.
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
    /// Episode length in actions (default: the policy's training horizon; a blob: the task's),
    /// e.g. to ask what a longer episode than the training's would have reached.
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Seed of the episodes.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// World fidelity: kinematic (training world), kinematic-fine (the training world's tool at
    /// the HIL world's 1 ms step and policy period, for telling a gap's causes apart) or arm
    /// (the HIL world, in-process).
    #[arg(long, value_enum, default_value_t = Fidelity::Kinematic)]
    pub fidelity: Fidelity,
    /// With `--blob` in the training world: run it through the runtime's controller (its rate
    /// limiting, its policy clock on the 1 ms cycle), as the HIL path does; for measuring where a
    /// gap between the worlds comes from. Needs a task whose training world is the robot at 1 ms
    /// (Scoop).
    #[arg(long, requires = "blob")]
    pub controller: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Run only shard I of N (episodes I, I+N, I+2N, ...) and print its episodes as JSON for
    /// `codesign merge`, which gives the unsharded result bit for bit.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Sample the trained policy's actions from its Gaussian (seeded per episode, as the
    /// authors' rollouts do) instead of taking its mean; a blob always runs its mean.
    #[arg(long)]
    pub stochastic: bool,
    /// No progress lines or bar (on stderr).
    #[arg(long)]
    pub quiet: bool,
}

impl EvaluateArgs {
    /// The evaluation these arguments ask for.
    pub fn evaluation(&self) -> Evaluation {
        Evaluation {
            policy: self.policy.clone(),
            blob: self.blob.clone(),
            task: self.task,
            morphology: self.morphology.clone(),
            shape: self.shape.clone(),
            episodes: self.episodes,
            sigma: self.sigma,
            horizon: self.horizon,
            seed: self.seed,
            fidelity: self.fidelity,
            controller: self.controller,
            shard: self.shard,
            sampling: crate::eval::Sampling::from_flag(self.stochastic),
            quiet: self.quiet,
        }
    }
}

/// Runs `evaluate` and prints the result.
pub fn run(a: EvaluateArgs, out: &mut impl Write) -> Result<EvalResult, String> {
    let arm = a.fidelity == Fidelity::Arm;
    let done = crate::workflow::evaluate::run(&a.evaluation())?;
    if let Some(shard) = a.shard {
        let json =
            serde_json::to_string(&done.shard(a.episodes, shard)).map_err(|e| e.to_string())?;
        let _ = writeln!(out, "{json}");
        return Ok(done.result);
    }
    let (task, r) = (a.task, done.result);
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if a.json {
        writeln!(out, "{}", done.json())
    } else {
        let path = if a.blob.is_some() {
            if arm {
                "blob through the HIL control path"
            } else if a.controller {
                "blob through the runtime's controller"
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
            "{task} ({path}, {} fidelity): success {:.3} (95% CI {:.3}-{:.3}, {} of {} episodes), mean MEE {:.4} J{ret}; \
             {} ended early without success, {:.1} actions per episode",
            a.fidelity,
            r.success_rate,
            r.ci_low,
            r.ci_high,
            r.successes,
            r.episodes,
            r.mean_mee,
            r.ended_early,
            r.mean_actions
        )
    };
    Ok(r)
}
