//! `codesign export`: quantise a trained policy to int8, verify it against the float policy, and
//! write the policy blob with the chosen design (atomically, only after verification).

use std::io::Write;
use std::path::PathBuf;

use shared::blob::{Provenance, decode};

use super::train::load_checkpoint;
use crate::env::task::TaskEnvConfig;
use crate::eval::{FloatPolicy, evaluate, rollout_states};
use crate::export::{Int8Policy, action_error, quantise};
use crate::io::write_atomically;

/// What `export` was asked.
pub struct ExportArgs {
    pub policy: PathBuf,
    pub morphology: Option<Vec<f64>>,
    pub from_optimize: Option<PathBuf>,
    pub out: PathBuf,
    pub states: usize,
    pub episodes: usize,
    pub seed: u64,
}

/// Runs `export` and prints what it verified.
pub fn run(a: ExportArgs, out: &mut impl Write) -> Result<(), String> {
    let c = load_checkpoint(&a.policy)?;
    let task = c.task().map_err(|e| e.to_string())?;
    let values = match (&a.morphology, &a.from_optimize) {
        (Some(_), Some(_)) => return Err("give --morphology or --from-optimize, not both".into()),
        (Some(v), None) => v.clone(),
        (None, Some(dir)) => {
            let best = super::optimize::load_best(dir)?;
            if best.task != task.name() {
                return Err(format!(
                    "{}: the search is for {}, the policy for {task}",
                    dir.join(super::optimize::BEST).display(),
                    best.task
                ));
            }
            best.morphology
        }
        (None, None) => {
            return Err(
                "the design the blob runs with: --morphology v1,v2,... or --from-optimize DIR"
                    .into(),
            );
        }
    };
    let morphology =
        super::args::morphology(task, Some(&values))?.ok_or("--morphology is empty")?;
    if a.states < 100 || a.episodes == 0 {
        return Err("--states must be at least 100 and --episodes at least 1".into());
    }
    let mut cfg = TaskEnvConfig::new(task);
    cfg.sigma = c.env.sigma;
    cfg.mee_weight = c.env.mee_weight;
    cfg.horizon = c.env.horizon;
    cfg.morphology = Some(morphology.clone());
    let float = FloatPolicy {
        agent: &c.state.agent,
        obs_stats: &c.state.obs_stats,
    };
    // Calibrate on one set of rollout states, verify on another.
    let calib = rollout_states(&float, &cfg, a.states, a.seed);
    let verify = rollout_states(&float, &cfg, a.states, a.seed ^ 0x5eed);
    let q = quantise(&c.state.agent, &c.state.obs_stats, &calib).map_err(|e| e.to_string())?;
    let net = q.network().map_err(|e| e.to_string())?;
    let int8 = Int8Policy(&net);
    let (max_err, p99_err) = action_error(&float, &int8, &verify);
    let f = evaluate(&float, &cfg, a.episodes, a.seed);
    let i = evaluate(&int8, &cfg, a.episodes, a.seed);
    let provenance = Provenance {
        seed: c.state.seed,
        training_steps: c.state.global_step,
        success_rate: i.success_rate as f32,
    };
    let bytes = q
        .encode(&morphology, provenance)
        .map_err(|e| e.to_string())?;
    // The bytes as the runtime will read them must give exactly the actions verified above.
    let blob = decode(&bytes).map_err(|e| format!("the encoded blob does not decode: {e}"))?;
    let decoded = Int8Policy(&blob.network);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    use crate::eval::Policy;
    for s in &verify {
        int8.act(s, &mut x);
        decoded.act(s, &mut y);
        if x.iter().zip(&y).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(
                "the decoded blob's actions differ from the verified network's: not written".into(),
            );
        }
    }
    write_atomically(&a.out, &bytes).map_err(|e| e.to_string())?;
    let _ = writeln!(
        out,
        "{task}: wrote {} ({} bytes)\n  action error int8 vs float over {} rollout states: max {max_err:.3} %, p99 {p99_err:.3} % of the action range\n  success over {} episodes: float {:.3} (95% CI {:.3}-{:.3}), int8 {:.3} (95% CI {:.3}-{:.3})",
        a.out.display(),
        bytes.len(),
        verify.len(),
        a.episodes,
        f.success_rate,
        f.ci_low,
        f.ci_high,
        i.success_rate,
        i.ci_low,
        i.ci_high
    );
    Ok(())
}
