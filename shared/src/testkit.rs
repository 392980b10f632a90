//! Test-only helpers: a seeded generator and random policies as owned parts (unit tests only).

use std::vec::Vec;

use crate::policy::{ACTIVATION_TABLE_LEN, ACTIVATION_TABLE_OFFSET, MAX_WIDTH};
use crate::task::{MAX_OBSERVATION, TaskId};

/// SplitMix64: small, seeded, the same sequence everywhere.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A tanh activation table for pre-activation `step` per index.
pub fn tanh_table(step: f32) -> Vec<u8> {
    (0..ACTIVATION_TABLE_LEN as i64)
        .map(|i| {
            let z = (i - ACTIVATION_TABLE_OFFSET) as f64 * step as f64;
            libm::round(127.0 * libm::tanh(z)) as i8 as u8
        })
        .collect()
}

/// The owned parts of a random policy for `task`.
#[derive(Clone, Debug)]
pub struct RawLayer {
    pub inputs: usize,
    pub outputs: usize,
    pub weights: Vec<u8>,
    pub scales: Vec<f32>,
    pub biases: Vec<i32>,
    /// `None`: linear; `Some(step, table)`.
    pub table: Option<(f32, Vec<u8>)>,
}

#[derive(Clone, Debug)]
pub struct RawPolicy {
    pub task: TaskId,
    pub morphology: Vec<f64>,
    pub mean: Vec<f32>,
    pub gain: Vec<f32>,
    pub layers: Vec<RawLayer>,
}

impl RawPolicy {
    /// Hidden widths from `hidden` (each <= MAX_WIDTH), random weights, scales and biases.
    pub fn random(task: TaskId, hidden: &[usize], rng: &mut Rng) -> RawPolicy {
        let spec = task.spec();
        let obs = spec.observation.len();
        assert!(obs <= MAX_OBSERVATION && hidden.iter().all(|&h| h <= MAX_WIDTH));
        let morphology = crate::task::Morphology::midpoint(task).values().to_vec();
        let mut widths = Vec::from([obs]);
        widths.extend_from_slice(hidden);
        widths.push(spec.actions.len());
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(l, w)| {
                let (inputs, outputs) = (w[0], w[1]);
                let last = l + 2 == widths.len();
                RawLayer {
                    inputs,
                    outputs,
                    weights: (0..inputs * outputs)
                        .map(|_| rng.next_u64() as u8)
                        .collect(),
                    scales: (0..outputs).map(|_| rng.range(1e-3, 2e-2) as f32).collect(),
                    biases: (0..outputs)
                        .map(|_| rng.range(-3000.0, 3000.0) as i32)
                        .collect(),
                    table: (!last).then(|| {
                        let step = rng.range(1e-3, 4e-3) as f32;
                        (step, tanh_table(step))
                    }),
                }
            })
            .collect();
        RawPolicy {
            task,
            morphology,
            mean: (0..obs).map(|_| rng.range(-1.0, 1.0) as f32).collect(),
            gain: (0..obs).map(|_| rng.range(5.0, 60.0) as f32).collect(),
            layers,
        }
    }

    /// The network over these parts.
    pub fn network(&self) -> crate::policy::Network<'_> {
        use crate::policy::{Activation, LayerParams, Network, ObsNorm};
        let mut norm = ObsNorm {
            len: self.mean.len(),
            mean: [0.0; MAX_OBSERVATION],
            gain: [0.0; MAX_OBSERVATION],
        };
        norm.mean[..self.mean.len()].copy_from_slice(&self.mean);
        norm.gain[..self.gain.len()].copy_from_slice(&self.gain);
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
                    Some((step, table)) => Activation::Table { step: *step, table },
                },
            })
            .collect();
        Network::new(norm, &params).expect("random networks are valid")
    }

    /// A blob over these parts.
    pub fn blob(&self) -> crate::blob::PolicyBlob<'_> {
        let spec = self.task.spec();
        crate::blob::PolicyBlob {
            morphology: crate::task::Morphology::new(self.task, &self.morphology).unwrap(),
            network: self.network(),
            action_scale: spec.actions.iter().map(|a| a.scale as f32).collect(),
            period_cycles: spec.timing.period_cycles,
            provenance: crate::blob::Provenance {
                seed: 7,
                training_steps: 1_000_000,
                success_rate: 0.875,
            },
        }
    }
}
