//! `codesign mee-validate`: the fast MEE against the reference over rollout states
//! (`codesign::mee::validate`), with a scatter plot.

use std::io::Write;
use std::path::PathBuf;

use shared::task::TaskId;

use super::mee_solver::{MeeMethod, SolverArgs};
use crate::mee::validate::{Reference, Validate, Validation};

/// What `mee-validate` was asked.
#[derive(Clone, Debug, clap::Args)]
pub struct ValidateArgs {
    /// The task (catch, vpush, panda-upush, scoop).
    #[arg(long, value_parser = str::parse::<TaskId>)]
    pub task: TaskId,
    /// States to compare.
    #[arg(long, default_value_t = 200)]
    pub states: usize,
    /// Seed of the rollouts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Roll out this trained policy (a `train` checkpoint, or a run's folder as `evaluate
    /// --policy`); uniform random actions otherwise.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Take a state every this many policy actions.
    #[arg(long, default_value_t = 10)]
    pub stride: usize,
    /// Reference solver.
    #[arg(long, value_enum, default_value = "grid")]
    pub method: MeeMethod,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Folder for states.csv (per state: design, shape, the tool's joints, the object in the
    /// tool frame, contact tolerance, fast and reference MEE), summary.json and
    /// scatter.{svg,png}.
    #[arg(long)]
    pub out: PathBuf,
    /// No progress lines or bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `mee-validate` and prints its statistics.
pub fn validate(a: ValidateArgs, out: &mut impl Write) -> Result<Validation, String> {
    let reference = match a.method {
        MeeMethod::Grid => Reference::Grid(a.solver.grid()?),
        MeeMethod::Sampling => Reference::Sampling(a.solver.sampling()?),
        MeeMethod::Fast | MeeMethod::All => {
            return Err("--method must be grid or sampling (the reference to compare with)".into());
        }
    };
    let v = crate::mee::validate::run(&Validate {
        task: a.task,
        states: a.states,
        seed: a.seed,
        policy: a.policy.clone(),
        stride: a.stride,
        reference,
        out: a.out.clone(),
        quiet: a.quiet,
    })?;
    writeln!(
        out,
        "{}: {} states ({} skipped); |fast - reference| mean {:.3e} J, p95 {:.3e} J, max {:.3e} J; relative mean {:.1} %, p95 {:.1} %, max {:.1} %; Spearman {:.3}; false caged {:.1} % ({:.1} % beyond the reference's resolution), false free {:.1} % ({:.1} % beyond it); off by > 10 %: {:.1} % of states ({:.1} % by more than the resolution too); caged by the reference {}, by both {} (median fast / reference {}); {:.1} ms per reference query; wrote {}",
        a.task,
        v.states,
        v.skipped,
        v.abs_mean,
        v.abs_p95,
        v.abs_max,
        100.0 * v.rel_mean,
        100.0 * v.rel_p95,
        100.0 * v.rel_max,
        v.spearman,
        100.0 * v.false_caged,
        100.0 * v.false_caged_resolved,
        100.0 * v.false_free,
        100.0 * v.false_free_resolved,
        100.0 * v.off_by_10_percent,
        100.0 * v.off_by_10_percent_resolved,
        v.reference_caged,
        v.both_caged,
        v.both_caged_median_ratio
            .map_or_else(|| "-".to_string(), |r| format!("{r:.3}")),
        v.ms_per_query,
        a.out.display()
    )
    .map_err(|e| e.to_string())?;
    Ok(v)
}
