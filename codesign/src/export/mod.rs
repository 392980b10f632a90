//! Export: the trained float policy quantised into the int8 network of `shared::policy`, checked
//! against the float policy, and written as a policy blob with the chosen design.
//!
//! Quantisation (see `shared/src/policy.rs` for the integer semantics):
//! - input: 16-bit, the step `s = 10 / 32767` of the normalised observation `n` for every entry,
//!   so the int8 network clips where the float policy's normalisation clips (10 std) and rounds
//!   by at most 1.5e-4 std; the blob's gain is `1 / (std_i s)`, its mean the running mean;
//! - weights: per output channel `s_j = max_i |W'_ji| / 127` (symmetric), with layer 0's input
//!   step folded in (`W'_ji = W_ji s`), or coarser where the bias would not fit an `i32` in
//!   accumulator units; biases in accumulator units;
//! - activation tables: per hidden layer a step covering the largest pre-activation seen on the
//!   calibration states (5 % margin, at most 12, beyond which tanh is 1 to 1e-10);
//! - the output layer is linear: the action mean, clamped to [-1, 1] by the action scaling.

use shared::blob::{MAX_BLOB_LEN, PolicyBlob, Provenance, encode};
use shared::policy::{
    ACTIVATION_TABLE_LEN, ACTIVATION_TABLE_OFFSET, Activation, INPUT_LIMIT, LayerParams, Network,
    ObsNorm, TABLE_OUTPUT_UNIT,
};
use shared::task::{MAX_OBSERVATION, Morphology};

use crate::eval::Policy;
use crate::ppo::agent::Agent;
use crate::ppo::normalize::{CLIP, RunningStats};

pub mod breakdown;

/// The owned parts of a quantised network.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantised {
    mean: Vec<f32>,
    gain: Vec<f32>,
    /// The input step of each observation entry in normalised units (folded into layer 0).
    in_step: Vec<f64>,
    layers: Vec<QLayer>,
}

#[derive(Clone, Debug, PartialEq)]
struct QLayer {
    inputs: usize,
    outputs: usize,
    weights: Vec<u8>,
    scales: Vec<f32>,
    biases: Vec<i32>,
    table: Option<(f32, Vec<u8>)>,
}

/// Why a policy cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The network does not fit the blob's limits or its numbers are out of range.
    #[error("the quantised network is not valid: {0}")]
    Network(#[from] shared::policy::NetworkError),
    /// The blob could not be encoded.
    #[error(transparent)]
    Blob(#[from] shared::blob::BlobError),
    /// No calibration states.
    #[error("no calibration states")]
    NoStates,
}

/// Quantises `agent`'s actor behind `stats`, calibrated on raw observations `states`.
pub fn quantise(
    agent: &Agent,
    stats: &RunningStats,
    states: &[Vec<f64>],
) -> Result<Quantised, ExportError> {
    if states.is_empty() {
        return Err(ExportError::NoStates);
    }
    let dim = stats.mean.len();
    let mut norm = vec![0.0; dim];
    let n_layers = agent.actor.layers.len();
    let mut z_max = vec![0.0f64; n_layers];
    for s in states {
        stats.normalise(s, &mut norm);
        for (l, z) in agent.actor.pre_activations(&norm).iter().enumerate() {
            z_max[l] = z.iter().fold(z_max[l], |m, v| m.max(v.abs()));
        }
    }
    let in_step = vec![CLIP / INPUT_LIMIT as f64; dim];
    let mean: Vec<f32> = stats.mean.iter().map(|m| *m as f32).collect();
    let gain: Vec<f32> = (0..dim)
        .map(|i| (1.0 / (stats.std(i) * in_step[i])) as f32)
        .collect();
    let mut layers = Vec::new();
    for (l, layer) in agent.actor.layers.iter().enumerate() {
        let unit = if l == 0 { 1.0 } else { TABLE_OUTPUT_UNIT };
        let folded = |j: usize, i: usize| {
            let w = layer.w[j * layer.inputs + i];
            if l == 0 { w * in_step[i] } else { w }
        };
        let mut weights = Vec::with_capacity(layer.w.len());
        let mut scales = Vec::with_capacity(layer.outputs);
        let mut biases = Vec::with_capacity(layer.outputs);
        for j in 0..layer.outputs {
            let max = (0..layer.inputs)
                .map(|i| folded(j, i).abs())
                .fold(0.0, f64::max);
            // A dead channel (all weights 0) keeps a small valid scale; the bias must fit.
            let s = (max / 127.0)
                .max(layer.b[j].abs() / (unit * 2f64.powi(30)))
                .max(1e-9) as f32;
            for i in 0..layer.inputs {
                let q = (folded(j, i) / s as f64).round().clamp(-127.0, 127.0) as i8;
                weights.push(q as u8);
            }
            scales.push(s);
            let b = (layer.b[j] / (unit * s as f64)).round();
            biases.push(b.clamp(i32::MIN as f64, i32::MAX as f64) as i32);
        }
        let table = (l + 1 < n_layers).then(|| {
            let zmax = (z_max[l] * 1.05).clamp(0.5, 12.0);
            let step = (zmax / (ACTIVATION_TABLE_OFFSET as f64 - 0.5)) as f32;
            let entries = (0..ACTIVATION_TABLE_LEN as i64)
                .map(|k| {
                    let z = (k - ACTIVATION_TABLE_OFFSET) as f64 * step as f64;
                    (127.0 * libm::tanh(z)).round() as i8 as u8
                })
                .collect();
            (step, entries)
        });
        layers.push(QLayer {
            inputs: layer.inputs,
            outputs: layer.outputs,
            weights,
            scales,
            biases,
            table,
        });
    }
    let q = Quantised {
        mean,
        gain,
        in_step,
        layers,
    };
    q.network()?;
    Ok(q)
}

impl Quantised {
    /// The runnable network over these parts.
    pub fn network(&self) -> Result<Network<'_>, shared::policy::NetworkError> {
        let mut norm = ObsNorm {
            len: self.mean.len(),
            mean: [0.0; MAX_OBSERVATION],
            gain: [0.0; MAX_OBSERVATION],
        };
        let n = self.mean.len().min(MAX_OBSERVATION);
        norm.mean[..n].copy_from_slice(&self.mean[..n]);
        norm.gain[..n].copy_from_slice(&self.gain[..n]);
        let params: Vec<LayerParams<'_, '_>> = self
            .layers
            .iter()
            .map(|l| LayerParams {
                inputs: l.inputs,
                outputs: l.outputs,
                weights: &l.weights,
                scales: &l.scales,
                biases: &l.biases,
                activation: match &l.table {
                    None => Activation::Linear,
                    Some((step, t)) => Activation::Table {
                        step: *step,
                        table: t,
                    },
                },
            })
            .collect();
        Network::new(norm, &params)
    }

    /// The encoded blob for `morphology`.
    pub fn encode(
        &self,
        morphology: &Morphology,
        provenance: Provenance,
    ) -> Result<Vec<u8>, ExportError> {
        let spec = morphology.task().spec();
        let blob = PolicyBlob {
            morphology: morphology.clone(),
            network: self.network()?,
            action_scale: spec.actions.iter().map(|a| a.scale as f32).collect(),
            period_cycles: spec.timing.period_cycles,
            provenance,
        };
        let mut buf = vec![0u8; MAX_BLOB_LEN];
        let n = encode(&blob, &mut buf)?;
        buf.truncate(n);
        Ok(buf)
    }
}

/// A network from `shared::policy` as an evaluation policy (actions clamped to [-1, 1] by the
/// environment, as the blob's action scaling does on the real-time path).
pub struct Int8Policy<'a>(pub &'a Network<'a>);

impl Policy for Int8Policy<'_> {
    fn act(&self, obs: &[f64], action: &mut Vec<f64>) {
        let o: Vec<f32> = obs.iter().map(|v| *v as f32).collect();
        let mut out = [0.0f32; shared::task::MAX_ACTION];
        action.clear();
        if self.0.infer(&o, &mut out).is_ok() {
            action.extend(out[..self.0.output_width()].iter().map(|v| *v as f64));
        } else {
            action.resize(self.0.output_width(), 0.0);
        }
    }
}

/// An action error in % of the action range (2, for `[-1, 1]`), after clamping both actions
/// to `[-1, 1]`: the largest over a set of states and its 99th percentile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionError {
    /// Largest.
    pub max: f64,
    /// 99th percentile.
    pub p99: f64,
}

/// Action error of the int8 network against the float policy over `states`.
pub fn action_error(float: &dyn Policy, int8: &dyn Policy, states: &[Vec<f64>]) -> ActionError {
    action_error_of(states, |s, a, b| {
        float.act(s, a);
        int8.act(s, b);
    })
}

/// Action error over `states` of the two actions `act(state, a, b)` writes.
pub(crate) fn action_error_of(
    states: &[Vec<f64>],
    mut act: impl FnMut(&[f64], &mut Vec<f64>, &mut Vec<f64>),
) -> ActionError {
    let mut errs = Vec::with_capacity(states.len());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for s in states {
        act(s, &mut a, &mut b);
        let e = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x.clamp(-1.0, 1.0) - y.clamp(-1.0, 1.0)).abs())
            .fold(0.0, f64::max);
        errs.push(e / 2.0 * 100.0);
    }
    if errs.is_empty() {
        return ActionError { max: 0.0, p99: 0.0 };
    }
    errs.sort_by(f64::total_cmp);
    let p99 = errs[((errs.len() as f64 * 0.99) as usize).min(errs.len() - 1)];
    ActionError {
        max: errs[errs.len() - 1],
        p99,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::FloatPolicy;
    use shared::rng::Rng;
    use shared::task::TaskId;

    #[test]
    fn quantised_actions_follow_the_float_policy_and_survive_the_blob() {
        let mut rng = Rng::new(4);
        let task = TaskId::VPush;
        let (obs, act) = (task.spec().observation.len(), task.spec().actions.len());
        let mut agent = Agent::new(obs, act, &[64, 64], &mut rng);
        // Output weights of a trained size, not the 0.01-gain initial ones.
        for w in &mut agent.actor.layers[2].w {
            *w *= 50.0;
        }
        let mut stats = RunningStats::new(obs);
        let states: Vec<Vec<f64>> = (0..4000)
            .map(|_| {
                (0..obs)
                    .map(|k| rng.normal(k as f64, 1.0 + k as f64))
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = states.iter().map(|s| &s[..]).collect();
        stats.update(&refs);
        let q = quantise(&agent, &stats, &states[..2000]).unwrap();
        let net = q.network().unwrap();
        let float = FloatPolicy {
            agent: &agent,
            obs_stats: &stats,
            sampling: crate::eval::Sampling::Mean,
        };
        let ActionError { max, p99 } = action_error(&float, &Int8Policy(&net), &states[2000..]);
        assert!(
            p99 <= 2.0 && max <= 5.0,
            "int8 error max {max} %, p99 {p99} %"
        );
        let m = Morphology::midpoint(task);
        let bytes = q
            .encode(
                &m,
                Provenance {
                    seed: 1,
                    training_steps: 2,
                    success_rate: 0.5,
                },
            )
            .unwrap();
        let blob = shared::blob::decode(&bytes).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for s in &states[2000..2100] {
            Int8Policy(&net).act(s, &mut a);
            Int8Policy(&blob.network).act(s, &mut b);
            assert_eq!(a, b);
        }
        assert_eq!(blob.morphology, m);
    }
}

/// The derived bound on the int8 network's action error, tested on networks of the sizes
/// training produces, for every task.
#[cfg(test)]
mod bound_tests {
    use super::*;
    use crate::eval::{FloatPolicy, Sampling};
    use crate::ppo::tanh::tanh;
    use shared::rng::Rng;
    use shared::task::TaskId;
    use shared::task::observation::Read;

    /// An actor of the sizes training produces, and training's observation statistics.
    /// Measured on trained checkpoints (Scoop 1 M and VPush steps, seed 1): RMS weight times
    /// sqrt(fan-in) about 0.75, 1.7 and 0.5-0.9 by layer, biases about 0.15 RMS.
    fn trained_like(task: TaskId, seed: u64) -> (Agent, RunningStats, Vec<Vec<f64>>) {
        let spec = task.spec();
        let (obs, act) = (spec.observation.len(), spec.actions.len());
        let mut rng = Rng::new(seed);
        let mut agent = Agent::new(obs, act, &[64, 64], &mut rng);
        for (layer, gain) in agent.actor.layers.iter_mut().zip([0.75, 1.7, 0.8]) {
            let rms = (layer.w.iter().map(|w| w * w).sum::<f64>() / layer.w.len() as f64).sqrt();
            let k = gain / (rms * (layer.inputs as f64).sqrt());
            layer.w.iter_mut().for_each(|w| *w *= k);
            layer.b.iter_mut().for_each(|b| *b = rng.normal(0.0, 0.15));
        }
        // Entries of every spread, some far from 0 in units of their spread (a coordinate of a
        // few decimetres that moves by centimetres), as rollouts see them.
        let centre: Vec<f64> = (0..obs).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let spread: Vec<f64> = (0..obs)
            .map(|_| 10f64.powf(rng.uniform(-2.0, 0.0)))
            .collect();
        let draw = |rng: &mut Rng, fixed: bool| -> Vec<f64> {
            (0..obs)
                .map(|k| {
                    let design = matches!(
                        spec.observation[k].read,
                        Read::Design(_) | Read::Shape | Read::ShapeRadius | Read::CubeHalf
                    );
                    if fixed && design {
                        centre[k] + 0.5 * spread[k]
                    } else {
                        rng.normal(centre[k], spread[k])
                    }
                })
                .collect()
        };
        let training: Vec<Vec<f64>> = (0..4000).map(|_| draw(&mut rng, false)).collect();
        let mut stats = RunningStats::new(obs);
        let rows: Vec<&[f64]> = training.iter().map(|s| &s[..]).collect();
        stats.update(&rows);
        // The exported design's states: its design entries fixed.
        let states = (0..4000).map(|_| draw(&mut rng, true)).collect();
        (agent, stats, states)
    }

    /// The worst-case |int8 - float| of each action at `obs` before clamping, from the
    /// quantisation's parts:
    /// - input: half the 16-bit step, plus the f32 roundings of the observation, mean, gain and
    ///   their difference and product (each at most 2^-24 relative);
    /// - each layer: `z - z^ = sum (W - W^) x + sum W^ (x - x^) + (b - b^)`, with the actual
    ///   rounded weights and biases, so `e_z <= sum |W - W^| |x| + sum |W^| e_x + |b - b^|`;
    /// - hidden: tanh is 1-Lipschitz, so `e_y <= e_z + step/2 + |z^| 2^-30 + 1/254` (index
    ///   rounding, the fixed-point multiplier's error, the entry's rounding), plus
    ///   `1 - tanh(2047 step)` where the index saturates;
    /// - output: `e_z` plus the f32 roundings of the final multiply.
    fn bound(agent: &Agent, stats: &RunningStats, q: &Quantised, obs: &[f64]) -> Vec<f64> {
        let f32_eps = 2f64.powi(-24);
        let dim = obs.len();
        let mut x = vec![0.0; dim];
        stats.normalise(obs, &mut x);
        let mut e: Vec<f64> = (0..dim)
            .map(|i| {
                let (m, g) = (q.mean[i] as f64, q.gain[i] as f64);
                let step = q.in_step[i];
                let rounding =
                    f32_eps * (obs[i].abs() + m.abs() + 2.0 * (obs[i] - m).abs()) * g * step;
                step / 2.0 + rounding + (obs[i] - stats.mean[i]).abs() * f32_eps / stats.std(i)
            })
            .collect();
        let n = agent.actor.layers.len();
        for (l, (layer, ql)) in agent.actor.layers.iter().zip(&q.layers).enumerate() {
            let unit = if l == 0 { 1.0 } else { TABLE_OUTPUT_UNIT };
            let mut z = vec![0.0; layer.outputs];
            let mut ez = vec![0.0; layer.outputs];
            for j in 0..layer.outputs {
                let s = ql.scales[j] as f64;
                let bq = ql.biases[j] as f64 * unit * s;
                z[j] = layer.b[j];
                ez[j] = (layer.b[j] - bq).abs();
                for i in 0..layer.inputs {
                    let w = layer.w[j * layer.inputs + i];
                    let wq = ql.weights[j * layer.inputs + i] as i8 as f64 * s
                        / if l == 0 { q.in_step[i] } else { 1.0 };
                    z[j] += w * x[i];
                    ez[j] += (w - wq).abs() * x[i].abs() + wq.abs() * e[i];
                }
            }
            if l + 1 == n {
                return z
                    .iter()
                    .zip(&ez)
                    .map(|(z, e)| e + (z.abs() + e) * 2f64.powi(-22))
                    .collect();
            }
            let (step, _) = ql.table.as_ref().expect("hidden layers have tables");
            let step = *step as f64;
            let edge = (ACTIVATION_TABLE_OFFSET as f64 - 1.0) * step;
            e = z
                .iter()
                .zip(&ez)
                .map(|(z, ez)| {
                    let zq = z.abs() + ez;
                    let sat = if zq + step >= edge {
                        1.0 - libm::tanh(edge)
                    } else {
                        0.0
                    };
                    (ez + step / 2.0 + zq * 2f64.powi(-30) + 0.5 / 127.0 + sat).min(2.0)
                })
                .collect();
            x = z.iter().map(|v| tanh(*v)).collect();
        }
        unreachable!("an MLP has an output layer")
    }

    /// When this was written: int8 error p99 0.71-0.89 %, max 0.86-1.11 % over the four
    /// tasks, while the worst-case bound's p99 was 49-60 % of the action range (a guarantee
    /// against gross faults, not the figure the export bound is met by).
    #[test]
    fn the_int8_error_of_trained_like_networks_is_within_the_derived_bound_and_the_export_bound() {
        for (k, task) in TaskId::ALL.into_iter().enumerate() {
            let (agent, stats, states) = trained_like(task, 40 + k as u64);
            let q = quantise(&agent, &stats, &states[..2000]).unwrap();
            let net = q.network().unwrap();
            let float = FloatPolicy {
                agent: &agent,
                obs_stats: &stats,
                sampling: Sampling::Mean,
            };
            let int8 = Int8Policy(&net);
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let mut worst = 0.0f64;
            for s in &states[2000..] {
                float.act(s, &mut a);
                int8.act(s, &mut b);
                let bound = bound(&agent, &stats, &q, s);
                for j in 0..a.len() {
                    let err = (a[j] - b[j]).abs();
                    assert!(
                        err <= bound[j],
                        "{task}: action {j} off by {err}, above its derived bound {}",
                        bound[j]
                    );
                    worst = worst.max(err / bound[j]);
                }
            }
            // The bound adds 64 units' worst cases, which in practice partly cancel: the worst
            // state used 0.02-0.03 of it when this was written; 100 times less would make the
            // bound a formality.
            assert!(
                worst > 0.01,
                "{task}: bound is loose, worst err/bound {worst}"
            );
            let err = action_error(&float, &int8, &states[2000..]);
            assert!(
                err.p99 <= 2.0 && err.max <= 5.0,
                "{task}: int8 error max {} %, p99 {} %",
                err.max,
                err.p99
            );
        }
    }
}
