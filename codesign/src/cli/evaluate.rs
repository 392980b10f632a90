//! `codesign evaluate`: success rate (with its 95 % interval) and mean MEE of a trained policy,
//! on random designs and shapes or pinned ones, under a chosen disturbance.

use std::io::Write;
use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::task::TaskId;

use super::train::load_checkpoint;
use crate::env::task::TaskEnvConfig;
use crate::eval::{EvalResult, FloatPolicy, evaluate};

/// What `evaluate` was asked.
pub struct EvaluateArgs {
    pub policy: PathBuf,
    pub task: TaskId,
    pub morphology: Option<Vec<f64>>,
    pub shape: Option<String>,
    pub episodes: usize,
    pub sigma: Option<f64>,
    pub seed: u64,
    pub arm: bool,
    pub json: bool,
}

/// Runs `evaluate` and prints the result.
pub fn run(a: EvaluateArgs, out: &mut impl Write) -> Result<EvalResult, String> {
    let c = load_checkpoint(&a.policy)?;
    let task = c.task().map_err(|e| e.to_string())?;
    if task != a.task {
        return Err(format!(
            "{}: the policy is for {task}, not {}",
            a.policy.display(),
            a.task
        ));
    }
    if a.episodes == 0 {
        return Err("--episodes must be at least 1".into());
    }
    let mut cfg = TaskEnvConfig::new(task);
    cfg.mee_weight = c.env.mee_weight;
    cfg.horizon = c.env.horizon;
    cfg.sigma = match a.sigma {
        Some(s) => super::args::sigma(s)?,
        None => c.env.sigma,
    };
    cfg.morphology = super::args::morphology(task, a.morphology.as_deref())?;
    cfg.shape = super::args::shape(task, a.shape.as_deref())?;
    if a.arm {
        cfg.fidelity = Fidelity::Arm;
    }
    let policy = FloatPolicy {
        agent: &c.state.agent,
        obs_stats: &c.state.obs_stats,
    };
    let r = evaluate(&policy, &cfg, a.episodes, a.seed);
    // Writing to stdout can only fail when the reader went away: nothing to report.
    let _ = if a.json {
        writeln!(
            out,
            "{}",
            serde_json::json!({
                "task": task.name(),
                "policy": a.policy.display().to_string(),
                "sigma": cfg.sigma,
                "fidelity": if a.arm { "arm" } else { "kinematic" },
                "morphology": cfg.morphology.as_ref().map(|m| m.values().to_vec()),
                "shape": cfg.shape.map(|s| task.spec().shapes[s.0 as usize].name),
                "seed": a.seed,
                "result": r,
            })
        )
    } else {
        writeln!(
            out,
            "{task}: success {:.3} (95% CI {:.3}-{:.3}, {} of {} episodes), mean MEE {:.4} J, mean return {:.1}",
            r.success_rate, r.ci_low, r.ci_high, r.successes, r.episodes, r.mean_mee, r.mean_return
        )
    };
    Ok(r)
}
