//! Running observation and reward normalisation (gymnasium's `NormalizeObservation` and
//! `NormalizeReward`, as CleanRL wraps its environments), updated in environment order so that
//! the statistics do not depend on how many threads stepped the environments.

use serde::{Deserialize, Serialize};

/// Clip of normalised observations and rewards.
pub const CLIP: f64 = 10.0;
const EPS: f64 = 1e-8;

/// Running mean and variance (Chan et al.'s parallel update).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    /// Per-entry mean.
    pub mean: Vec<f64>,
    /// Per-entry variance.
    pub var: Vec<f64>,
    /// Samples seen (starts at a tiny count, as gymnasium's).
    pub count: f64,
}

impl RunningStats {
    /// Statistics of `dim` entries, mean 0, variance 1.
    pub fn new(dim: usize) -> Self {
        RunningStats {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Folds in a batch of rows.
    pub fn update(&mut self, rows: &[&[f64]]) {
        if rows.is_empty() {
            return;
        }
        let n = rows.len() as f64;
        for k in 0..self.mean.len() {
            let bm = rows.iter().map(|r| r[k]).sum::<f64>() / n;
            let bv = rows.iter().map(|r| (r[k] - bm).powi(2)).sum::<f64>() / n;
            let delta = bm - self.mean[k];
            let total = self.count + n;
            self.mean[k] += delta * n / total;
            let m2 = self.var[k] * self.count + bv * n + delta * delta * self.count * n / total;
            self.var[k] = m2 / total;
        }
        self.count += n;
    }

    /// `clip((x - mean) / sqrt(var + eps), -10, 10)` into `out`.
    pub fn normalise(&self, x: &[f64], out: &mut [f64]) {
        for (k, (o, v)) in out.iter_mut().zip(x).enumerate() {
            *o = ((v - self.mean[k]) / (self.var[k] + EPS).sqrt()).clamp(-CLIP, CLIP);
        }
    }

    /// Standard deviation of entry `k`.
    pub fn std(&self, k: usize) -> f64 {
        (self.var[k] + EPS).sqrt()
    }
}

/// Reward scaling by the running standard deviation of each environment's discounted return.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// The discounted return of each environment so far.
    pub returns: Vec<f64>,
    /// Statistics of those returns.
    pub stats: RunningStats,
    /// Discount.
    pub gamma: f64,
}

impl RewardScaler {
    /// A scaler for `envs` environments.
    pub fn new(envs: usize, gamma: f64) -> Self {
        RewardScaler {
            returns: vec![0.0; envs],
            stats: RunningStats::new(1),
            gamma,
        }
    }

    /// Scales one step's rewards (one per environment, in order) in place; `done[i]` restarts
    /// environment `i`'s return after this step.
    pub fn scale(&mut self, rewards: &mut [f64], done: &[bool]) {
        for (g, r) in self.returns.iter_mut().zip(rewards.iter()) {
            *g = *g * self.gamma + r;
        }
        let rows: Vec<[f64; 1]> = self.returns.iter().map(|g| [*g]).collect();
        let refs: Vec<&[f64]> = rows.iter().map(|r| &r[..]).collect();
        self.stats.update(&refs);
        let std = self.stats.std(0);
        for r in rewards.iter_mut() {
            *r = (*r / std).clamp(-CLIP, CLIP);
        }
        for (g, d) in self.returns.iter_mut().zip(done) {
            if *d {
                *g = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_stats_match_the_batch_statistics() {
        let data: Vec<[f64; 2]> = (0..1000)
            .map(|i| [i as f64, (i % 7) as f64 * 2.0])
            .collect();
        let mut s = RunningStats::new(2);
        for chunk in data.chunks(37) {
            let rows: Vec<&[f64]> = chunk.iter().map(|r| &r[..]).collect();
            s.update(&rows);
        }
        let mean0 = data.iter().map(|r| r[0]).sum::<f64>() / 1000.0;
        let var0 = data.iter().map(|r| (r[0] - mean0).powi(2)).sum::<f64>() / 1000.0;
        assert!((s.mean[0] - mean0).abs() < 1e-3, "{}", s.mean[0]);
        assert!(
            (s.var[0] - var0).abs() / var0 < 1e-3,
            "{} vs {var0}",
            s.var[0]
        );
    }
}
