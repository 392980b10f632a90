//! Export: the trained float policy quantised into the int8 network of `shared::policy`, checked
//! against the float policy, and written as a policy blob with the chosen design.
//!
//! Quantisation (see `shared/src/policy.rs` for the integer semantics):
//! - input: per observation entry a step `s_i = max|n_i| / 127` over calibration states, `n` the
//!   normalised observation; the blob's gain is `1 / (std_i s_i)`, its mean the running mean;
//! - weights: per output channel `s_j = max_i |W'_ji| / 127` (symmetric), with layer 0's input
//!   steps folded in (`W'_ji = W_ji s_i`); biases in accumulator units;
//! - activation tables: per hidden layer a step covering the largest pre-activation seen on the
//!   calibration states (5 % margin, at most 12, beyond which tanh is 1 to 1e-10);
//! - the output layer is linear: the action mean, clamped to [-1, 1] by the action scaling.

use shared::blob::{MAX_BLOB_LEN, PolicyBlob, Provenance, encode};
use shared::policy::{
    ACTIVATION_TABLE_LEN, ACTIVATION_TABLE_OFFSET, Activation, LayerParams, Network, ObsNorm,
    TABLE_OUTPUT_UNIT,
};
use shared::task::{MAX_OBSERVATION, Morphology};

use crate::eval::Policy;
use crate::ppo::agent::Agent;
use crate::ppo::normalize::{CLIP, RunningStats};

/// The owned parts of a quantised network.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantised {
    mean: Vec<f32>,
    gain: Vec<f32>,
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
    let mut in_max = vec![0.0f64; dim];
    let mut z_max = vec![0.0f64; n_layers];
    for s in states {
        stats.normalise(s, &mut norm);
        for (m, v) in in_max.iter_mut().zip(&norm) {
            *m = m.max(v.abs());
        }
        for (l, z) in agent.actor.pre_activations(&norm).iter().enumerate() {
            z_max[l] = z.iter().fold(z_max[l], |m, v| m.max(v.abs()));
        }
    }
    // An entry that never moved still gets a usable step.
    let in_step: Vec<f64> = in_max.iter().map(|m| m.clamp(1e-3, CLIP) / 127.0).collect();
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
            // A dead channel (all weights 0) keeps a small valid scale.
            let s = (max / 127.0).max(1e-6) as f32;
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
    let q = Quantised { mean, gain, layers };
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

/// Action error of the int8 network against the float policy over `states`, in % of the action
/// range (2, for `[-1, 1]`), after clamping both to `[-1, 1]`: (max, p99).
pub fn action_error(float: &dyn Policy, int8: &dyn Policy, states: &[Vec<f64>]) -> (f64, f64) {
    let mut errs = Vec::with_capacity(states.len());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for s in states {
        float.act(s, &mut a);
        int8.act(s, &mut b);
        let e = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x.clamp(-1.0, 1.0) - y.clamp(-1.0, 1.0)).abs())
            .fold(0.0, f64::max);
        errs.push(e / 2.0 * 100.0);
    }
    errs.sort_by(f64::total_cmp);
    let p99 = errs[((errs.len() as f64 * 0.99) as usize).min(errs.len() - 1)];
    (errs[errs.len() - 1], p99)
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
        let (max, p99) = action_error(&float, &Int8Policy(&net), &states[2000..]);
        assert!(
            p99 < 3.0 && max < 6.0,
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
