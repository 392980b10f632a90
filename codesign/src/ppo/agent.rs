//! The actor-critic: a Gaussian policy with a state-independent log standard deviation and a
//! value function, both MLPs, and the PPO loss with its gradient.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use shared::rng::Rng;

use super::mlp::Mlp;

const LOG_2PI: f64 = 1.8378770664093453;

/// The trainable parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Agent {
    /// Policy mean.
    pub actor: Mlp,
    /// Log standard deviation per action entry (state-independent).
    pub log_std: Vec<f64>,
    /// Value function.
    pub critic: Mlp,
}

/// Hyperparameters of the loss.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// Surrogate clipping epsilon (ratio deviation, dimensionless). Default 0.2.
    pub clip: f64,
    /// Clip the value loss too (CleanRL's `clip_vloss`). Default true.
    pub clip_value: bool,
    /// Entropy bonus coefficient (per nat). Default 0: a bonus of 0.001 and a small penalty
    /// both made Catch worse (BENCHMARKS.md).
    pub entropy_coef: f64,
    /// Value loss coefficient (dimensionless). Default 0.5.
    pub value_coef: f64,
}

/// One minibatch, as the loss sees it.
pub struct Batch<'a> {
    /// Normalised observations, `batch x obs`.
    pub obs: &'a DMatrix<f64>,
    /// Actions taken (unclipped samples), `batch x act`.
    pub actions: &'a DMatrix<f64>,
    /// Log-probabilities of the actions under the policy that collected them.
    pub old_logp: &'a [f64],
    /// Advantages (already normalised if asked).
    pub advantages: &'a [f64],
    /// Value targets (returns).
    pub returns: &'a [f64],
    /// Values under the collecting critic.
    pub old_values: &'a [f64],
}

/// The parts of the loss and the diagnostics of one minibatch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossStats {
    /// Total loss.
    pub loss: f64,
    /// Clipped surrogate (policy) loss.
    pub policy: f64,
    /// Value loss.
    pub value: f64,
    /// Entropy of the policy.
    pub entropy: f64,
    /// Approximate KL divergence `mean((r - 1) - log r)` (Schulman's k3 estimator).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: f64,
}

impl Agent {
    /// A new agent for `obs` inputs and `act` actions with the given hidden widths.
    pub fn new(obs: usize, act: usize, hidden: &[usize], rng: &mut Rng) -> Agent {
        let widths = |out: usize| {
            let mut w = vec![obs];
            w.extend_from_slice(hidden);
            w.push(out);
            w
        };
        Agent {
            actor: Mlp::new(&widths(act), 0.01, rng),
            log_std: vec![0.0; act],
            critic: Mlp::new(&widths(1), 1.0, rng),
        }
    }

    /// Number of parameters (actor, log-std, critic).
    pub fn len(&self) -> usize {
        self.actor.len() + self.log_std.len() + self.critic.len()
    }

    /// Whether there are no parameters (never, for a built agent).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All parameters flattened: actor, log-std, critic.
    pub fn params(&self) -> Vec<f64> {
        self.actor
            .params()
            .chain(&self.log_std)
            .chain(self.critic.params())
            .copied()
            .collect()
    }

    /// Overwrites all parameters from a flat slice laid out as [`Self::params`].
    ///
    /// # Panics
    /// If the slice is not [`Self::len`] long.
    pub fn set_params(&mut self, p: &[f64]) {
        assert_eq!(p.len(), self.len(), "parameter count");
        let (na, nl) = (self.actor.len(), self.log_std.len());
        self.actor.set_params(&p[..na]);
        self.log_std.copy_from_slice(&p[na..na + nl]);
        self.critic.set_params(&p[na + nl..]);
    }

    /// Log-density of `a` under `N(mean, exp(log_std)^2)`.
    pub fn log_prob(&self, mean: &[f64], a: &[f64]) -> f64 {
        mean.iter()
            .zip(a)
            .zip(&self.log_std)
            .map(|((m, a), ls)| {
                let z = (a - m) / ls.exp();
                -0.5 * z * z - ls - 0.5 * LOG_2PI
            })
            .sum()
    }

    /// Entropy of the policy (the same in every state).
    pub fn entropy(&self) -> f64 {
        self.log_std
            .iter()
            .map(|ls| ls + 0.5 * (LOG_2PI + 1.0))
            .sum()
    }

    /// The PPO loss of a minibatch and its gradient with respect to every parameter, laid out as
    /// [`Self::params`] (overwritten).
    ///
    /// Computed as the two fixed halves of [`Self::halves`] added in a fixed order
    /// ([`Self::combine`]), which is how the trainer computes it on two threads: the result is the
    /// same bits either way.
    pub fn loss_and_grad(
        &self,
        batch: &Batch<'_>,
        cfg: &LossConfig,
        grad: &mut [f64],
    ) -> LossStats {
        let (first, second) = Self::halves(batch.obs.nrows());
        let mut other = vec![0.0; grad.len()];
        let a = self.partial_loss_and_grad(batch, first, cfg, grad);
        let b = self.partial_loss_and_grad(batch, second, cfg, &mut other);
        self.combine(a, b, grad, &other, cfg)
    }

    /// The two halves of a minibatch of `n` rows.
    pub fn halves(n: usize) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        (0..n / 2, n / 2..n)
    }

    /// The loss and gradient of a minibatch from those of its two halves: `grad` (the first
    /// half's) gets `other` (the second's) added, then the entropy term.
    pub fn combine(
        &self,
        a: LossStats,
        b: LossStats,
        grad: &mut [f64],
        other: &[f64],
        cfg: &LossConfig,
    ) -> LossStats {
        super::wide::widest(|| {
            for (g, o) in grad.iter_mut().zip(other) {
                *g += o;
            }
        });
        // The entropy bonus does not depend on the state: its gradient is added once.
        let (na, nl) = (self.actor.len(), self.log_std.len());
        for g in &mut grad[na..na + nl] {
            *g -= cfg.entropy_coef;
        }
        let mut stats = LossStats {
            policy: a.policy + b.policy,
            value: a.value + b.value,
            approx_kl: a.approx_kl + b.approx_kl,
            clip_fraction: a.clip_fraction + b.clip_fraction,
            entropy: self.entropy(),
            loss: 0.0,
        };
        stats.loss = stats.policy - cfg.entropy_coef * stats.entropy + cfg.value_coef * stats.value;
        stats
    }

    /// The contribution of the minibatch's rows `rows` (each weighted by one over the
    /// minibatch's size) to the loss terms and their gradient (written into `grad`), without the
    /// entropy term.
    pub fn partial_loss_and_grad(
        &self,
        batch: &Batch<'_>,
        rows: std::ops::Range<usize>,
        cfg: &LossConfig,
        grad: &mut [f64],
    ) -> LossStats {
        let inv_n = 1.0 / batch.obs.nrows() as f64;
        let act = self.log_std.len();
        let (na, nl) = (self.actor.len(), self.log_std.len());
        grad.iter_mut().for_each(|g| *g = 0.0);
        let mut stats = LossStats::default();
        let m = rows.len();
        if m == 0 {
            return stats;
        }
        let obs = batch.obs.rows(rows.start, m).into_owned();

        // Policy: clipped surrogate.
        let actor_cache = self.actor.forward(obs.clone());
        let mean = Mlp::output(&actor_cache);
        let std: Vec<f64> = self.log_std.iter().map(|l| l.exp()).collect();
        let mut d_mean = DMatrix::zeros(m, act);
        let mut d_log_std = vec![0.0; act];
        for (r, i) in rows.clone().enumerate() {
            let mut logp = 0.0;
            for k in 0..act {
                let z = (batch.actions[(i, k)] - mean[(r, k)]) / std[k];
                logp += -0.5 * z * z - self.log_std[k] - 0.5 * LOG_2PI;
            }
            let log_ratio = logp - batch.old_logp[i];
            let ratio = log_ratio.exp();
            let adv = batch.advantages[i];
            let unclipped = -adv * ratio;
            let clipped = -adv * ratio.clamp(1.0 - cfg.clip, 1.0 + cfg.clip);
            stats.policy += unclipped.max(clipped) * inv_n;
            stats.approx_kl += ((ratio - 1.0) - log_ratio) * inv_n;
            if (ratio - 1.0).abs() > cfg.clip {
                stats.clip_fraction += inv_n;
            }
            // The max picks the unclipped term (gradient -A r dlogp) unless the clipped one is
            // strictly larger, where the clip is active and the gradient is 0.
            if unclipped >= clipped {
                let d_logp = -adv * ratio * inv_n;
                for k in 0..act {
                    let z = (batch.actions[(i, k)] - mean[(r, k)]) / std[k];
                    d_mean[(r, k)] += d_logp * z / std[k];
                    d_log_std[k] += d_logp * (z * z - 1.0);
                }
            }
        }
        self.actor.backward(&actor_cache, d_mean, &mut grad[..na]);
        grad[na..na + nl].copy_from_slice(&d_log_std);

        // Value.
        let critic_cache = self.critic.forward(obs);
        let v = Mlp::output(&critic_cache);
        let mut d_v = DMatrix::zeros(m, 1);
        for (r, i) in rows.enumerate() {
            let (vi, ret, v_old) = (v[(r, 0)], batch.returns[i], batch.old_values[i]);
            let unclipped = (vi - ret).powi(2);
            if cfg.clip_value {
                let v_clipped = v_old + (vi - v_old).clamp(-cfg.clip, cfg.clip);
                let clipped = (v_clipped - ret).powi(2);
                stats.value += 0.5 * unclipped.max(clipped) * inv_n;
                let inside = (vi - v_old).abs() < cfg.clip;
                d_v[(r, 0)] = if unclipped >= clipped {
                    cfg.value_coef * (vi - ret) * inv_n
                } else if inside {
                    cfg.value_coef * (v_clipped - ret) * inv_n
                } else {
                    0.0
                };
            } else {
                stats.value += 0.5 * unclipped * inv_n;
                d_v[(r, 0)] = cfg.value_coef * (vi - ret) * inv_n;
            }
        }
        self.critic
            .backward(&critic_cache, d_v, &mut grad[na + nl..]);
        stats
    }

    /// Samples an action for one (normalised) observation: mean plus `std * N(0, 1)`. Writes the
    /// action and returns its log-probability and the state's value.
    pub fn act(&self, obs: &[f64], rng: &mut Rng, action: &mut Vec<f64>) -> (f64, f64) {
        let mut mean = Vec::new();
        self.actor.forward_one(obs, &mut mean);
        action.clear();
        action.extend(
            mean.iter()
                .zip(&self.log_std)
                .map(|(m, ls)| m + ls.exp() * rng.standard_normal()),
        );
        let logp = self.log_prob(&mean, action);
        (logp, self.value(obs))
    }

    /// The deterministic action (the mean) for one observation.
    pub fn mean_action(&self, obs: &[f64], out: &mut Vec<f64>) {
        self.actor.forward_one(obs, out);
    }

    /// The value of one observation.
    pub fn value(&self, obs: &[f64]) -> f64 {
        let mut v = Vec::new();
        self.critic.forward_one(obs, &mut v);
        v[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loss with everything but the parameters fixed, for finite differences.
    fn loss_at(agent: &Agent, p: &[f64], batch: &Batch<'_>, cfg: &LossConfig) -> f64 {
        let mut a = agent.clone();
        a.set_params(p);
        let mut g = vec![0.0; a.len()];
        a.loss_and_grad(batch, cfg, &mut g).loss
    }

    #[test]
    fn analytic_gradient_matches_central_differences_for_every_parameter() {
        let mut rng = Rng::new(1);
        let (obs, act, n) = (5, 2, 16);
        let mut agent = Agent::new(obs, act, &[8, 6], &mut rng);
        // Move off the initial values so that no term is trivially zero.
        let p: Vec<f64> = agent
            .params()
            .iter()
            .map(|v| v + 0.3 * rng.standard_normal())
            .collect();
        agent.set_params(&p);
        let o = DMatrix::from_fn(n, obs, |_, _| rng.standard_normal());
        let a = DMatrix::from_fn(n, act, |_, _| rng.standard_normal());
        let mut old_logp = Vec::new();
        let mut old_values = Vec::new();
        let mut mean = Vec::new();
        for i in 0..n {
            let row: Vec<f64> = o.row(i).iter().copied().collect();
            agent.mean_action(&row, &mut mean);
            let ar: Vec<f64> = a.row(i).iter().copied().collect();
            // Old policy slightly different, so ratios spread around 1 and some get clipped.
            old_logp.push(agent.log_prob(&mean, &ar) + 0.4 * rng.standard_normal());
            old_values.push(agent.value(&row) + 0.3 * rng.standard_normal());
        }
        let advantages: Vec<f64> = (0..n).map(|_| rng.standard_normal()).collect();
        let returns: Vec<f64> = (0..n).map(|_| rng.standard_normal()).collect();
        let batch = Batch {
            obs: &o,
            actions: &a,
            old_logp: &old_logp,
            advantages: &advantages,
            returns: &returns,
            old_values: &old_values,
        };
        for clip_value in [false, true] {
            let cfg = LossConfig {
                clip: 0.2,
                clip_value,
                entropy_coef: 0.01,
                value_coef: 0.5,
            };
            let mut grad = vec![0.0; agent.len()];
            let stats = agent.loss_and_grad(&batch, &cfg, &mut grad);
            assert!(
                stats.clip_fraction > 0.0 && stats.clip_fraction < 1.0,
                "{stats:?}"
            );
            let p = agent.params();
            let h = 1e-6;
            let mut worst: f64 = 0.0;
            for k in 0..p.len() {
                let (mut up, mut down) = (p.clone(), p.clone());
                up[k] += h;
                down[k] -= h;
                let fd = (loss_at(&agent, &up, &batch, &cfg)
                    - loss_at(&agent, &down, &batch, &cfg))
                    / (2.0 * h);
                let err = (fd - grad[k]).abs() / (fd.abs().max(grad[k].abs()).max(1e-3));
                worst = worst.max(err);
                assert!(
                    err < 1e-4,
                    "param {k}: analytic {} vs numeric {fd}",
                    grad[k]
                );
            }
            assert!(worst < 1e-4);
        }
    }
}
