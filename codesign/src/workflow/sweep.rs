//! The paper's disturbance sweep as a library call: the same episodes of a policy or a blob
//! evaluated at each of a list of disturbance sigmas (default: the task's grid), all episodes
//! or one shard of them at every sigma; and the sweep's CSV.

use std::path::PathBuf;

use firmware_sim::Fidelity;
use shared::task::TaskId;

use crate::error::{Error, Result};
use crate::eval::Sampling;
use crate::progress::Progress;
use crate::runs::sweep::SweepPoint;
use crate::shard::shard_indices;
use crate::workflow::evaluate::{self, Evaluated, Evaluation};

/// The seed of a sweep's episodes unless one is given (`codesign sweep --seed`).
pub const SEED: u64 = 12345;

/// The seed of the paper comparison's sweep of the policy trained on `policy_seed`
/// (`codesign sweep --policy-seed`, `codesign pipeline --budget paper`, `docs/paper-sweeps.sh`):
/// [`SEED`] plus the policy seed. Every policy seed's sweep runs episodes of its own, as every
/// rollout of the authors' sweep has its own start, so a point pooled over five seeds is five
/// sets of starts, not one set five times; the conditions trained on one seed share that seed's
/// episodes, so their curves stay paired.
pub fn policy_seed_sweep(policy_seed: u64) -> u64 {
    SEED.wrapping_add(policy_seed)
}

/// One sweep: the policy (a checkpoint or a blob), the sigmas, and which episodes.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// Checkpoint of a `train` run: the float policy.
    pub policy: Option<PathBuf>,
    /// Or a policy blob: the int8 policy with its design.
    pub blob: Option<PathBuf>,
    /// The task.
    pub task: TaskId,
    /// Pin the design (values in schema order); random per episode otherwise.
    pub morphology: Option<Vec<f64>>,
    /// Disturbance sigmas; `None`: the paper's grid for the task.
    pub sigmas: Option<Vec<f64>>,
    /// Episodes per sigma.
    pub episodes: usize,
    /// Episode length in actions; `None`: the policy's training horizon (a blob: the task's).
    pub horizon: Option<u32>,
    /// Seed of the episodes (the same episodes at every sigma).
    pub seed: u64,
    /// World fidelity.
    pub fidelity: Fidelity,
    /// Only this shard `(I, N)` of every sigma's episodes.
    pub shard: Option<(usize, usize)>,
    /// The float policy's mean action or a sample.
    pub sampling: Sampling,
    /// No progress shown.
    pub quiet: bool,
}

/// Evaluates every sigma of the sweep: (sigma, what its episodes measured), in order.
pub fn run(a: &Sweep) -> Result<Vec<(f64, Evaluated)>> {
    let spec = a.task.spec();
    let sigmas = a.sigmas.clone().unwrap_or_else(|| {
        (0..spec.disturbance.sweep_points)
            .map(|k| spec.sweep_sigma(k))
            .collect()
    });
    if sigmas.is_empty() {
        return Err(Error::setting("--sigmas", " is empty"));
    }
    let per_sigma = shard_indices(a.episodes, a.shard)?.len();
    let progress = Progress::new(
        "sweep",
        (sigmas.len() * per_sigma) as u64,
        "episodes",
        a.quiet,
    );
    let swept = sigmas
        .into_iter()
        .map(|sigma| {
            progress.set_message(format!("sigma {sigma}"));
            let e = evaluate::run_counted(
                &Evaluation {
                    policy: a.policy.clone(),
                    blob: a.blob.clone(),
                    task: a.task,
                    morphology: a.morphology.clone(),
                    shape: None,
                    episodes: a.episodes,
                    sigma: Some(sigma),
                    horizon: a.horizon,
                    seed: a.seed,
                    fidelity: a.fidelity,
                    controller: false,
                    shard: a.shard,
                    sampling: a.sampling,
                    quiet: true,
                },
                &progress,
            )?;
            Ok((sigma, e))
        })
        .collect();
    progress.finish();
    swept
}

/// The points of an evaluated sweep.
pub fn points(evaluated: &[(f64, Evaluated)]) -> Vec<SweepPoint> {
    evaluated
        .iter()
        .map(|(sigma, e)| SweepPoint {
            sigma: *sigma,
            result: e.result,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sigma_of_a_sweep_runs_at_the_horizon_asked_for() {
        let path = crate::workflow::evaluate::tests::untrained_vpush("sweep-horizon");
        let asked = |horizon| Sweep {
            policy: Some(path.clone()),
            blob: None,
            task: TaskId::VPush,
            morphology: None,
            sigmas: Some(vec![0.0, 0.3]),
            episodes: 3,
            horizon,
            seed: 2,
            fidelity: Fidelity::Kinematic,
            shard: None,
            sampling: Sampling::Mean,
            quiet: true,
        };
        for (horizon, header) in [(Some(6), 6), (None, 300)] {
            let swept = run(&asked(horizon)).unwrap();
            assert_eq!(swept.len(), 2);
            for (_, e) in &swept {
                assert_eq!(e.header["horizon"], header);
                assert!(
                    e.outcomes.iter().all(|o| o.actions <= header),
                    "{:?}",
                    e.outcomes
                );
            }
        }
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }
}
