//! A disturbance sweep's record: one [`SweepPoint`] per sigma, and its CSV form (`sweep.csv`,
//! `sweep --csv`, `merge --csv`).

use serde::{Deserialize, Serialize};

use crate::eval::EvalResult;

/// One point of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The disturbance sigma.
    pub sigma: f64,
    /// What the episodes measured.
    pub result: EvalResult,
}

/// The sweep as CSV.
pub fn csv(points: &[SweepPoint]) -> String {
    let mut s = String::from("sigma,episodes,successes,success_rate,ci_low,ci_high,mean_mee\n");
    for p in points {
        let r = &p.result;
        s.push_str(&format!(
            "{},{},{},{:.4},{:.4},{:.4},{:.6}\n",
            p.sigma, r.episodes, r.successes, r.success_rate, r.ci_low, r.ci_high, r.mean_mee
        ));
    }
    s
}
