//! Where an int8 network's action error comes from: the float policy run in f64 with one
//! quantisation stage switched on after another (the input, then the weights and biases, then
//! the activation tables), each measured against the float policy as [`super::action_error`]
//! measures the whole network.

use crate::ppo::agent::Agent;
use crate::ppo::normalize::RunningStats;
use crate::ppo::tanh::tanh;

use super::{ActionError, Quantised, action_error_of};
use shared::policy::{ACTIVATION_TABLE_OFFSET, INPUT_LIMIT, TABLE_OUTPUT_UNIT};

/// The quantisation stages an emulated forward pass applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stages {
    /// The observation rounded to the network's 16-bit input steps (and clamped to their range).
    pub input: bool,
    /// The int8 weights and the integer biases instead of the float ones.
    pub weights: bool,
    /// The hidden activations looked up in the int8 tables instead of computed.
    pub activations: bool,
}

/// The action error of each cumulative stage, % of the action range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Breakdown {
    /// Input quantisation alone.
    pub input: ActionError,
    /// Input and weights.
    pub weights: ActionError,
    /// Input, weights and activation tables: the int8 network up to its fixed-point rounding.
    pub activations: ActionError,
}

/// The float policy's action mean (before clamping) with `stages` of `q` applied, in f64.
pub fn emulate(
    agent: &Agent,
    stats: &RunningStats,
    q: &Quantised,
    stages: Stages,
    obs: &[f64],
) -> Vec<f64> {
    let dim = stats.mean.len();
    let mut x = vec![0.0; dim];
    stats.normalise(obs, &mut x);
    if stages.input {
        for (i, v) in x.iter_mut().enumerate() {
            let k = ((obs[i] - q.mean[i] as f64) * q.gain[i] as f64)
                .round()
                .clamp(-INPUT_LIMIT as f64, INPUT_LIMIT as f64);
            *v = k * q.in_step[i];
        }
    }
    let n_layers = agent.actor.layers.len();
    for (l, (layer, ql)) in agent.actor.layers.iter().zip(&q.layers).enumerate() {
        let unit = if l == 0 { 1.0 } else { TABLE_OUTPUT_UNIT };
        let mut z = vec![0.0; layer.outputs];
        for (j, zj) in z.iter_mut().enumerate() {
            let s = ql.scales[j] as f64;
            *zj = if stages.weights {
                ql.biases[j] as f64 * unit * s
            } else {
                layer.b[j]
            };
            for (i, xi) in x.iter().enumerate() {
                let w = if stages.weights {
                    let real = ql.weights[j * layer.inputs + i] as i8 as f64 * s;
                    if l == 0 { real / q.in_step[i] } else { real }
                } else {
                    layer.w[j * layer.inputs + i]
                };
                *zj += w * xi;
            }
        }
        if l + 1 == n_layers {
            return z;
        }
        x = match (&ql.table, stages.activations) {
            (Some((step, table)), true) => z
                .iter()
                .map(|v| {
                    let k = (v / *step as f64).round().clamp(
                        -ACTIVATION_TABLE_OFFSET as f64,
                        ACTIVATION_TABLE_OFFSET as f64 - 1.0,
                    ) as i64;
                    table[(k + ACTIVATION_TABLE_OFFSET) as usize] as i8 as f64 * TABLE_OUTPUT_UNIT
                })
                .collect(),
            _ => z.iter().map(|v| tanh(*v)).collect(),
        };
    }
    unreachable!("an MLP has an output layer")
}

/// The error of each cumulative stage against the float policy over `states`.
pub fn breakdown(
    agent: &Agent,
    stats: &RunningStats,
    q: &Quantised,
    states: &[Vec<f64>],
) -> Breakdown {
    // The reference is the float policy's own forward pass, as export's verification runs it.
    let mut norm = vec![0.0; stats.mean.len()];
    let mut with = |stages: Stages| {
        action_error_of(states, |s, a, b| {
            stats.normalise(s, &mut norm);
            agent.actor.forward_one(&norm, a);
            *b = emulate(agent, stats, q, stages, s);
        })
    };
    Breakdown {
        input: with(Stages {
            input: true,
            ..Stages::NONE
        }),
        weights: with(Stages {
            input: true,
            weights: true,
            activations: false,
        }),
        activations: with(Stages::ALL),
    }
}

impl Stages {
    /// The float policy.
    pub const NONE: Stages = Stages {
        input: false,
        weights: false,
        activations: false,
    };
    /// The whole quantisation.
    pub const ALL: Stages = Stages {
        input: true,
        weights: true,
        activations: true,
    };
}

impl Breakdown {
    /// The cumulative stages in words.
    pub fn describe(&self) -> String {
        let (i, w, a) = (self.input, self.weights, self.activations);
        format!(
            "by stage (cumulative): input rounding max {:.3} %, p99 {:.3} %; + int8 weights max {:.3} %, p99 {:.3} %; + activation tables max {:.3} %, p99 {:.3} %",
            i.max, i.p99, w.max, w.p99, a.max, a.p99
        )
    }
}
