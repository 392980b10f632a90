//! Export as a library call: quantise a trained policy to int8 (calibrated on rollout states
//! of the chosen design), verify it against the float policy on other states, and write the
//! policy blob with the design, atomically and only once its decoded bytes reproduce the
//! verified actions bit for bit.

use std::path::PathBuf;

use shared::blob::{Provenance, decode};
use shared::task::TaskId;

use crate::env::task::TaskEnvConfig;
use crate::error::{Error, Result};
use crate::eval::{EvalResult, FloatPolicy, Sampling, episodes, rollout_states, summarise};
use crate::export::breakdown::{Breakdown, breakdown};
use crate::export::{ActionError, Int8Policy, action_error, quantise};
use crate::io::write_atomically;
use crate::progress::Progress;
use crate::runs::train::load_checkpoint;

/// One export: the policy, the design, the file, and how much to verify.
#[derive(Clone, Debug)]
pub struct Export {
    /// Checkpoint of a `train` run.
    pub policy: PathBuf,
    /// The design the blob runs with (values in schema order).
    pub morphology: Option<Vec<f64>>,
    /// Or: the design of a `codesign optimize` folder (its best.json).
    pub from_optimize: Option<PathBuf>,
    /// The blob file to write.
    pub out: PathBuf,
    /// Rollout states for calibration, and as many again for verification.
    pub states: usize,
    /// Episodes of the float-vs-int8 success comparison.
    pub episodes: usize,
    /// Seed of the rollouts.
    pub seed: u64,
    /// The largest action error written without `accept_error` ([`ERROR_BOUND`] by default).
    pub bound: ActionError,
    /// Write the blob even if its action error exceeds `bound`.
    pub accept_error: bool,
    /// No progress shown.
    pub quiet: bool,
}

/// The int8-vs-float action error a blob may have, % of the action range: what a deployable
/// policy must meet (p99 2 %, max 5 %).
pub const ERROR_BOUND: ActionError = ActionError { max: 5.0, p99: 2.0 };

/// What an export wrote and verified.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The task.
    pub task: TaskId,
    /// The blob written.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: usize,
    /// Verification states.
    pub states: usize,
    /// The int8-vs-float action error over the verification states.
    pub error: ActionError,
    /// The same error with one quantisation stage after another applied (in f64).
    pub breakdown: Breakdown,
    /// Success of the float policy on the design.
    pub float: EvalResult,
    /// Success of the int8 policy on the same episodes.
    pub int8: EvalResult,
}

impl Exported {
    /// What was written and verified, for a person.
    pub fn describe(&self, episodes: usize) -> String {
        let (f, i) = (&self.float, &self.int8);
        format!(
            "{}: wrote {} ({} bytes)\n  action error int8 vs float over {} rollout states: max {:.3} %, p99 {:.3} % of the action range\n    {}\n  success over {} episodes: float {:.3} (95% CI {:.3}-{:.3}), int8 {:.3} (95% CI {:.3}-{:.3})",
            self.task,
            self.path.display(),
            self.bytes,
            self.states,
            self.error.max,
            self.error.p99,
            self.breakdown.describe(),
            episodes,
            f.success_rate,
            f.ci_low,
            f.ci_high,
            i.success_rate,
            i.ci_low,
            i.ci_high
        )
    }
}

/// Quantises, verifies and writes the blob; returns what it verified.
pub fn run(a: &Export) -> Result<Exported> {
    let c = load_checkpoint(&a.policy)?;
    let task = c.task().map_err(|e| Error::file(&a.policy, e))?;
    let values = match (&a.morphology, &a.from_optimize) {
        (Some(_), Some(_)) => {
            return Err(Error::Request(
                "give --morphology or --from-optimize, not both".into(),
            ));
        }
        (Some(v), None) => v.clone(),
        (None, Some(dir)) => {
            let best = crate::runs::optimize::load_best(dir)?;
            if best.task != task.name() {
                return Err(Error::mismatch(
                    dir.join(crate::runs::optimize::BEST),
                    format!("the search is for {}, the policy for {task}", best.task),
                ));
            }
            best.morphology
        }
        (None, None) => {
            return Err(Error::Request(
                "the design the blob runs with: --morphology v1,v2,... or --from-optimize DIR"
                    .into(),
            ));
        }
    };
    let morphology = crate::inputs::morphology(task, Some(&values))?
        .ok_or_else(|| Error::setting("--morphology", " is empty"))?;
    if a.states < 100 || a.episodes == 0 {
        return Err(Error::setting(
            "--states",
            " must be at least 100 and --episodes at least 1",
        ));
    }
    for (flag, v) in [
        ("--max-error", a.bound.max),
        ("--max-error-p99", a.bound.p99),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::setting(
                flag,
                format!(" {v} must be a percentage of the action range, 0 or more"),
            ));
        }
    }
    let mut cfg = TaskEnvConfig::trained(task, &c.env);
    cfg.morphology = Some(morphology.clone());
    let float = FloatPolicy::of(&c, Sampling::Mean);
    // Calibrate on one set of rollout states, verify on another.
    let calib = rollout_states(&float, &cfg, a.states, a.seed);
    let verify = rollout_states(&float, &cfg, a.states, a.seed ^ 0x5eed);
    let q = quantise(&c.state.agent, &c.state.obs_stats, &calib)?;
    let net = q.network().map_err(Error::Network)?;
    let int8 = Int8Policy(&net);
    let error = action_error(&float, &int8, &verify);
    let stages = breakdown(&c.state.agent, &c.state.obs_stats, &q, &verify);
    if (error.max > a.bound.max || error.p99 > a.bound.p99) && !a.accept_error {
        return Err(Error::Request(format!(
            "{}: not written: the int8 network's action error over {} rollout states, max {:.3} % and p99 {:.3} % of the action range, exceeds the bound (max {} %, p99 {} %); {}; --accept-error writes it anyway",
            a.out.display(),
            verify.len(),
            error.max,
            error.p99,
            a.bound.max,
            a.bound.p99,
            stages.describe()
        )));
    }
    // The same episodes for both policies (their seeds are those of `eval::evaluate`).
    let all: Vec<u64> = (0..a.episodes as u64).collect();
    let progress = Progress::new(
        "export",
        2 * a.episodes as u64,
        "verification episodes (float, then int8)",
        a.quiet,
    );
    let f = summarise(&episodes(&float, &cfg, &all, a.seed, &progress));
    let i = summarise(&episodes(&int8, &cfg, &all, a.seed, &progress));
    progress.finish();
    let provenance = Provenance {
        seed: c.state.seed,
        training_steps: c.state.global_step,
        success_rate: i.success_rate as f32,
    };
    let bytes = q.encode(&morphology, provenance)?;
    // The bytes as the runtime will read them must give exactly the actions verified above.
    let blob = decode(&bytes).map_err(|e| {
        Error::mismatch(
            &a.out,
            format!("the encoded blob does not decode: {e}; not written"),
        )
    })?;
    let decoded = Int8Policy(&blob.network);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    use crate::eval::Policy;
    for s in &verify {
        int8.act(s, &mut x);
        decoded.act(s, &mut y);
        if x.iter().zip(&y).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(Error::mismatch(
                &a.out,
                "the decoded blob's actions differ from the verified network's: not written",
            ));
        }
    }
    write_atomically(&a.out, &bytes)?;
    Ok(Exported {
        task,
        path: a.out.clone(),
        bytes: bytes.len(),
        states: verify.len(),
        error,
        breakdown: stages,
        float: f,
        int8: i,
    })
}
