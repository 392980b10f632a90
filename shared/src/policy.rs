//! Integer-only int8 MLP inference, bit-exact on every platform.
//!
//! The network maps an observation to a policy action in `[-1, 1]` (the mean of the trained
//! Gaussian policy; [`crate::task::action::scale_action`] clamps and scales it). Weights and
//! hidden activations are int8; the input is 16-bit ([`INPUT_LIMIT`]): rounded to 8 bits, the
//! observation alone cost part-trained VPush and Scoop policies 6.7-8.7 % of the action range
//! (p99), more than every other stage together, because a policy acts on small differences of
//! large coordinates.
//!
//! 1. Input: `q_i = clamp(round((x_i - mean_i) * gain_i), -32767, 32767)`. `gain_i` folds the
//!    observation normalisation `1/std_i` and the input quantisation step together, so layer 0
//!    sees integers in units of 1.
//! 2. Each layer: `acc_j = sum_i W_ji q_i + b_j` in `i32` (int8 weights, i32 biases); the real
//!    pre-activation is `acc_j * s_in * s_j` with `s_j` the per-output-channel weight scale and
//!    `s_in` the layer's input unit (1 for layer 0, 1/127 after an activation table).
//! 3. Hidden layers: the pre-activation is requantised by a fixed-point multiplier to an index
//!    `k = round(acc_j * s_in * s_j / step)` (i64 multiply, round-half-up shift), clamped to
//!    `[-2048, 2047]`, and looked up in a 4096-entry int8 activation table (`table[k + 2048]`,
//!    written at export as `round(127 * act(k * step))`); the output is int8 in units of 1/127.
//! 4. The last layer is linear: `out_j = acc_j as f32 * (s_in * s_j)`.
//!
//! Accuracy against the float network with the same (dequantised) weights on the same quantised
//! input: a hidden unit's output is off by at most `e_z + step/2 + |z| 2^-30 + 1/254` (plus
//! `1 - tanh(2047 step)` where the table saturates), `e_z = sum_i |w_ji| e_in` being what its
//! inputs' errors contribute; an output is off by `sum_i |w_ji| e_in` plus one f32 rounding.
//! The unit tests check this bound on random networks of trained-like weight sizes.
//!
//! Everything after the input quantisation is integer arithmetic, except the last multiply,
//! whose IEEE-754 rounding is the same everywhere. Multipliers are derived from the scales once,
//! when the network is built, never in [`Network::infer`].

use core::fmt;

use crate::limits::MAX_OBSERVATION;

/// Largest magnitude of a quantised input entry (16-bit, symmetric).
pub const INPUT_LIMIT: i32 = 32767;
/// Most layers of a network (hidden layers plus the output layer).
pub const MAX_LAYERS: usize = 4;
/// Widest layer (inputs or outputs).
pub const MAX_WIDTH: usize = 256;
/// Entries of an activation table.
pub const ACTIVATION_TABLE_LEN: usize = 4096;
/// Table index offset: index `k` in `[-2048, 2047]` is entry `k + 2048`.
pub const ACTIVATION_TABLE_OFFSET: i64 = (ACTIVATION_TABLE_LEN / 2) as i64;
/// The output unit of a table layer (int8 `127` is `1.0`).
pub const TABLE_OUTPUT_UNIT: f64 = 1.0 / 127.0;

/// How a layer turns its accumulators into outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation<'a> {
    /// The output layer: real outputs `acc * s_in * s_j`.
    Linear,
    /// A hidden layer: activation by table lookup.
    Table {
        /// Pre-activation per table index, > 0.
        step: f32,
        /// [`ACTIVATION_TABLE_LEN`] int8 entries (stored as bytes).
        table: &'a [u8],
    },
}

/// A fixed-point multiplier: `y = (x * mult + 2^(shift-1)) >> shift`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Requant {
    /// Multiplier in `[2^30, 2^31)`.
    pub mult: i64,
    /// Right shift, 1 to 62.
    pub shift: u32,
}

impl Requant {
    /// The fixed-point form of a real multiplier `r`, or `None` if `r` is not finite, not
    /// positive, below `2^-31` (every index would round to 0) or `>= 2^31`.
    pub fn from_real(r: f64) -> Option<Requant> {
        if !(r.is_finite() && r > 0.0) || r >= 2147483648.0 {
            return None;
        }
        let (mut x, mut shift) = (r, 0u32);
        while x < 1073741824.0 {
            x *= 2.0;
            shift += 1;
            if shift > 62 {
                return None;
            }
        }
        let mut mult = libm::round(x) as i64;
        if mult == 1 << 31 {
            mult >>= 1;
            if shift == 0 {
                return None;
            }
            shift -= 1;
        }
        if shift == 0 {
            return None;
        }
        Some(Requant { mult, shift })
    }

    /// `round(x * r)`, rounding halves up.
    #[inline]
    pub fn apply(self, x: i32) -> i64 {
        (x as i64 * self.mult + (1i64 << (self.shift - 1))) >> self.shift
    }
}

/// Observation normalisation folded with input quantisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsNorm {
    /// Entries in use.
    pub len: usize,
    /// Subtracted from each observation entry.
    pub mean: [f32; MAX_OBSERVATION],
    /// Multiplied after subtracting the mean: `1 / (std * input step)`.
    pub gain: [f32; MAX_OBSERVATION],
}

/// One dense layer, weights borrowed from the blob's bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer<'a> {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `outputs x inputs` int8 weights, row-major (stored as bytes).
    pub weights: &'a [u8],
    /// Per-output-channel weight scale: the real weight is `W_ji * scales[j]`.
    pub scales: [f32; MAX_WIDTH],
    /// Per-output bias in accumulator units (`s_in * scales[j]`).
    pub biases: [i32; MAX_WIDTH],
    /// The activation.
    pub activation: Activation<'a>,
    requant: [Requant; MAX_WIDTH],
    dequant: [f32; MAX_WIDTH],
}

/// Why a set of layers is not a network this module can run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NetworkError {
    /// No layers, or more than [`MAX_LAYERS`].
    LayerCount {
        /// Layers given.
        count: usize,
    },
    /// A width is 0 or above [`MAX_WIDTH`] (inputs of layer 0: above the observation limit).
    Width {
        /// The layer.
        layer: usize,
        /// The width.
        width: usize,
        /// The limit.
        max: usize,
    },
    /// A layer's inputs differ from the previous layer's outputs (or the observation length).
    Chain {
        /// The layer.
        layer: usize,
        /// Its input width.
        inputs: usize,
        /// What feeds it.
        fed: usize,
    },
    /// The weight bytes are not `inputs x outputs`.
    WeightCount {
        /// The layer.
        layer: usize,
        /// `inputs x outputs`.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// A weight scale is NaN, infinite or not positive.
    BadScale {
        /// The layer.
        layer: usize,
        /// The output channel.
        channel: usize,
    },
    /// A scale gives a requantisation multiplier outside `[2^-31, 2^31)`.
    ScaleOutOfRange {
        /// The layer.
        layer: usize,
        /// The output channel.
        channel: usize,
    },
    /// An activation table's step is NaN, infinite or not positive.
    BadTableStep {
        /// The layer.
        layer: usize,
    },
    /// An activation table does not have [`ACTIVATION_TABLE_LEN`] entries.
    TableLength {
        /// The layer.
        layer: usize,
        /// Entries given.
        got: usize,
    },
    /// A hidden layer is linear, or the last layer is not.
    ActivationPlacement {
        /// The layer.
        layer: usize,
    },
    /// A normalisation mean or gain is NaN or infinite.
    BadNormalisation {
        /// The observation entry.
        index: usize,
    },
}

impl fmt::Display for NetworkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            NetworkError::LayerCount { count } => {
                write!(f, "{count} layers, expected 1 to {MAX_LAYERS}")
            }
            NetworkError::Width { layer, width, max } => {
                write!(f, "layer {layer}: width {width} is outside 1..={max}")
            }
            NetworkError::Chain { layer, inputs, fed } => {
                write!(f, "layer {layer} takes {inputs} inputs but is fed {fed}")
            }
            NetworkError::WeightCount {
                layer,
                expected,
                got,
            } => write!(f, "layer {layer}: {got} weights, expected {expected}"),
            NetworkError::BadScale { layer, channel } => write!(
                f,
                "layer {layer}: weight scale of channel {channel} is not a finite positive number"
            ),
            NetworkError::ScaleOutOfRange { layer, channel } => write!(
                f,
                "layer {layer}: weight scale of channel {channel} gives a requantisation multiplier outside [2^-31, 2^31)"
            ),
            NetworkError::BadTableStep { layer } => write!(
                f,
                "layer {layer}: activation table step is not a finite positive number"
            ),
            NetworkError::TableLength { layer, got } => write!(
                f,
                "layer {layer}: activation table has {got} entries, expected {ACTIVATION_TABLE_LEN}"
            ),
            NetworkError::ActivationPlacement { layer } => write!(
                f,
                "layer {layer}: hidden layers must use an activation table and the last layer must be linear"
            ),
            NetworkError::BadNormalisation { index } => {
                write!(f, "observation normalisation entry {index} is not finite")
            }
        }
    }
}

impl core::error::Error for NetworkError {}

/// Why [`Network::infer`] refused to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InferError {
    /// The observation's length is not the network's input width.
    ObservationLength {
        /// Network input width.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// The output buffer is shorter than the network's output width.
    OutputLength {
        /// Network output width.
        expected: usize,
        /// Length given.
        got: usize,
    },
}

impl fmt::Display for InferError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            InferError::ObservationLength { expected, got } => {
                write!(
                    f,
                    "observation has {got} entries, the network takes {expected}"
                )
            }
            InferError::OutputLength { expected, got } => {
                write!(
                    f,
                    "output buffer has {got} entries, the network writes {expected}"
                )
            }
        }
    }
}

impl core::error::Error for InferError {}

/// A layer as given to [`Network::new`], before its multipliers are derived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerParams<'a, 's> {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `outputs x inputs` int8 weights as bytes, row-major.
    pub weights: &'a [u8],
    /// Per-output-channel weight scales (`outputs` entries).
    pub scales: &'s [f32],
    /// Per-output biases (`outputs` entries).
    pub biases: &'s [i32],
    /// The activation.
    pub activation: Activation<'a>,
}

/// A checked int8 MLP with its input normalisation, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Network<'a> {
    norm: ObsNorm,
    layers: heapless::Vec<Layer<'a>, MAX_LAYERS>,
}

impl<'a> Network<'a> {
    /// Checks the shapes, scales and tables, and derives the fixed-point multipliers.
    /// `scales` and `biases` of each layer must hold at least `outputs` entries (extra entries
    /// are ignored; fewer are a [`NetworkError::WeightCount`]-style shape error on the layer).
    pub fn new(norm: ObsNorm, layers: &[LayerParams<'a, '_>]) -> Result<Self, NetworkError> {
        if layers.is_empty() || layers.len() > MAX_LAYERS {
            return Err(NetworkError::LayerCount {
                count: layers.len(),
            });
        }
        if norm.len == 0 || norm.len > MAX_OBSERVATION {
            return Err(NetworkError::Width {
                layer: 0,
                width: norm.len,
                max: MAX_OBSERVATION,
            });
        }
        for i in 0..norm.len {
            if !(norm.mean[i].is_finite() && norm.gain[i].is_finite()) {
                return Err(NetworkError::BadNormalisation { index: i });
            }
        }
        let mut out = heapless::Vec::new();
        let mut fed = norm.len;
        let last = layers.len() - 1;
        for (l, p) in layers.iter().enumerate() {
            for width in [p.inputs, p.outputs] {
                if width == 0 || width > MAX_WIDTH {
                    return Err(NetworkError::Width {
                        layer: l,
                        width,
                        max: MAX_WIDTH,
                    });
                }
            }
            if p.inputs != fed {
                return Err(NetworkError::Chain {
                    layer: l,
                    inputs: p.inputs,
                    fed,
                });
            }
            if p.weights.len() != p.inputs * p.outputs {
                return Err(NetworkError::WeightCount {
                    layer: l,
                    expected: p.inputs * p.outputs,
                    got: p.weights.len(),
                });
            }
            if p.scales.len() < p.outputs || p.biases.len() < p.outputs {
                return Err(NetworkError::WeightCount {
                    layer: l,
                    expected: p.outputs,
                    got: p.scales.len().min(p.biases.len()),
                });
            }
            let is_table = matches!(p.activation, Activation::Table { .. });
            if is_table == (l == last) {
                return Err(NetworkError::ActivationPlacement { layer: l });
            }
            let input_unit = if l == 0 { 1.0 } else { TABLE_OUTPUT_UNIT };
            let mut layer = Layer {
                inputs: p.inputs,
                outputs: p.outputs,
                weights: p.weights,
                scales: [0.0; MAX_WIDTH],
                biases: [0; MAX_WIDTH],
                activation: p.activation,
                requant: [Requant::default(); MAX_WIDTH],
                dequant: [0.0; MAX_WIDTH],
            };
            if let Activation::Table { step, table } = p.activation {
                if !(step.is_finite() && step > 0.0) {
                    return Err(NetworkError::BadTableStep { layer: l });
                }
                if table.len() != ACTIVATION_TABLE_LEN {
                    return Err(NetworkError::TableLength {
                        layer: l,
                        got: table.len(),
                    });
                }
            }
            for j in 0..p.outputs {
                let s = p.scales[j];
                if !(s.is_finite() && s > 0.0) {
                    return Err(NetworkError::BadScale {
                        layer: l,
                        channel: j,
                    });
                }
                layer.scales[j] = s;
                layer.biases[j] = p.biases[j];
                let real = input_unit * s as f64;
                match p.activation {
                    Activation::Table { step, .. } => {
                        layer.requant[j] = Requant::from_real(real / step as f64).ok_or(
                            NetworkError::ScaleOutOfRange {
                                layer: l,
                                channel: j,
                            },
                        )?;
                    }
                    Activation::Linear => {
                        let d = real as f32;
                        if !(d.is_finite() && d > 0.0) {
                            return Err(NetworkError::ScaleOutOfRange {
                                layer: l,
                                channel: j,
                            });
                        }
                        layer.dequant[j] = d;
                    }
                }
            }
            fed = p.outputs;
            // Cannot fail: at most MAX_LAYERS layers were checked above.
            let _ = out.push(layer);
        }
        Ok(Network { norm, layers: out })
    }

    /// The input normalisation.
    pub fn norm(&self) -> &ObsNorm {
        &self.norm
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Layer<'a>] {
        &self.layers
    }

    /// Observation entries taken.
    pub fn input_width(&self) -> usize {
        self.norm.len
    }

    /// Action entries produced.
    pub fn output_width(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    /// The 16-bit input of an observation (step 1 of the module's contract).
    pub fn quantise_input(&self, obs: &[f32], q: &mut [i16; MAX_OBSERVATION]) {
        for (i, (x, q)) in obs.iter().zip(q.iter_mut()).take(self.norm.len).enumerate() {
            let v = libm::roundf((x - self.norm.mean[i]) * self.norm.gain[i]);
            // `as` saturates and maps NaN to 0.
            *q = (v as i32).clamp(-INPUT_LIMIT, INPUT_LIMIT) as i16;
        }
    }

    /// Runs the network on `obs` and writes [`Self::output_width`] actions into `out`. No
    /// allocation, no panic; the same input gives the same bits on every platform.
    pub fn infer(&self, obs: &[f32], out: &mut [f32]) -> Result<(), InferError> {
        if obs.len() != self.norm.len {
            return Err(InferError::ObservationLength {
                expected: self.norm.len,
                got: obs.len(),
            });
        }
        if out.len() < self.output_width() {
            return Err(InferError::OutputLength {
                expected: self.output_width(),
                got: out.len(),
            });
        }
        let mut input = [0i16; MAX_OBSERVATION];
        self.quantise_input(obs, &mut input);
        let mut a = [0i8; MAX_WIDTH];
        let mut b = [0i8; MAX_WIDTH];
        let (mut x, mut y) = (&mut a, &mut b);
        for (l, layer) in self.layers.iter().enumerate() {
            for j in 0..layer.outputs {
                let row = &layer.weights[j * layer.inputs..(j + 1) * layer.inputs];
                // At most 32 x 128 x 32767 (layer 0) or 256 x 128 x 128: no i32 overflow.
                let sum = if l == 0 {
                    dot(row, &input[..layer.inputs])
                } else {
                    dot(row, &x[..layer.inputs])
                };
                let acc = sum.wrapping_add(layer.biases[j]);
                match layer.activation {
                    Activation::Table { table, .. } => {
                        let k = layer.requant[j]
                            .apply(acc)
                            .clamp(-ACTIVATION_TABLE_OFFSET, ACTIVATION_TABLE_OFFSET - 1);
                        y[j] = table[(k + ACTIVATION_TABLE_OFFSET) as usize] as i8;
                    }
                    Activation::Linear => out[j] = acc as f32 * layer.dequant[j],
                }
            }
            core::mem::swap(&mut x, &mut y);
        }
        Ok(())
    }
}

/// `sum_i W_i v_i` of an int8 weight row and an integer input.
#[inline]
fn dot<T: Copy + Into<i32>>(row: &[u8], input: &[T]) -> i32 {
    row.iter()
        .zip(input)
        .map(|(&w, &v)| (w as i8 as i32) * v.into())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;
    use crate::testkit::{RawPolicy, Rng};
    use std::vec::Vec;

    /// Weights of the size training produces: `|w| <= c / sqrt(fan_in)` with `c` about 1.5, on
    /// observations normalised by a std of 0.5 to 2 and clipped at 10 std, as `codesign export`
    /// quantises them.
    fn trained_like(task: TaskId, hidden: &[usize], seed: u64) -> RawPolicy {
        let mut rng = Rng(seed);
        let mut p = RawPolicy::random(task, hidden, &mut rng);
        let unit = 10.0 / INPUT_LIMIT as f64;
        for g in &mut p.gain {
            *g = (rng.range(0.5, 2.0) / unit) as f32;
        }
        for (l, layer) in p.layers.iter_mut().enumerate() {
            let n = layer.inputs as f64;
            let input_unit = if l == 0 { unit } else { 1.0 };
            for s in &mut layer.scales {
                *s = (rng.range(0.5, 1.5) / (127.0 * n.sqrt()) * input_unit) as f32;
            }
            for b in &mut layer.biases {
                *b = rng.range(-200.0, 200.0) as i32;
            }
        }
        p
    }

    /// The float network with the same (dequantised) weights, run in f64 on the same int8
    /// input, and the bound on |int8 - float| per output that the quantisation implies:
    ///
    /// - a hidden unit's pre-activation differs by `e_z = sum_i |w_ji| e_in` (errors of its inputs);
    /// - its table index is off by at most half a step (`step/2`) plus the fixed-point
    ///   multiplier's relative error (`|z| 2^-30`), tanh is 1-Lipschitz, the table entry is
    ///   rounded to `1/254`, and beyond the table's last index tanh saturates
    ///   (`1 - tanh(2047 step)`): `e_y = e_z + step/2 + |z| 2^-30 + 1/254 (+ saturation)`;
    /// - an output differs by `sum_i |w_ji| e_in` plus f32 rounding of the final multiply.
    fn reference(net: &Network<'_>, q: &[i16]) -> (Vec<f64>, Vec<f64>) {
        let mut x: Vec<f64> = q.iter().map(|&v| v as f64).collect();
        let mut e_in = 0.0f64;
        let mut bounds = Vec::new();
        for (l, layer) in net.layers().iter().enumerate() {
            let unit = if l == 0 { 1.0 } else { TABLE_OUTPUT_UNIT };
            let mut y = Vec::new();
            let mut e_out = 0.0f64;
            bounds.clear();
            for j in 0..layer.outputs {
                let s = layer.scales[j] as f64;
                let mut z = layer.biases[j] as f64 * unit * s;
                let mut abs_w = 0.0;
                for (i, xi) in x.iter().enumerate().take(layer.inputs) {
                    let w = layer.weights[j * layer.inputs + i] as i8 as f64 * s;
                    // For l > 0 the input unit turns int8 into the real tanh output.
                    z += w * xi * if l == 0 { 1.0 } else { 127.0 * unit };
                    abs_w += w.abs();
                }
                let e_z = abs_w * e_in;
                match layer.activation {
                    Activation::Table { step, .. } => {
                        let step = step as f64;
                        let edge = (ACTIVATION_TABLE_OFFSET as f64 - 1.0) * step;
                        let sat = if z.abs() + e_z + step >= edge {
                            1.0 - edge.tanh()
                        } else {
                            0.0
                        };
                        let e = (e_z + step / 2.0 + z.abs() * 2f64.powi(-30) + 0.5 / 127.0 + sat)
                            .min(2.0);
                        e_out = e_out.max(e);
                        y.push(z.tanh());
                    }
                    Activation::Linear => {
                        bounds.push(e_z + z.abs() * 2f64.powi(-22) + 1e-12);
                        y.push(z);
                    }
                }
            }
            x = y;
            e_in = e_out;
        }
        (x, bounds)
    }

    #[test]
    fn int8_agrees_with_the_float_network_within_the_quantisation_bound() {
        let mut rng = Rng(5);
        let mut worst_ratio = 0.0f64;
        for (k, task) in TaskId::ALL.into_iter().cycle().take(24).enumerate() {
            let hidden: &[usize] = [&[64, 64][..], &[32], &[128, 64, 32]][k % 3];
            let p = trained_like(task, hidden, k as u64);
            let net = p.network();
            let n = net.input_width();
            for _ in 0..200 {
                let obs: Vec<f32> = (0..n).map(|_| rng.range(-3.0, 3.0) as f32).collect();
                let mut q = [0i16; MAX_OBSERVATION];
                net.quantise_input(&obs, &mut q);
                let mut out = [0.0f32; 4];
                net.infer(&obs, &mut out).unwrap();
                let (want, bound) = reference(&net, &q[..n]);
                for j in 0..net.output_width() {
                    let err = (out[j] as f64 - want[j]).abs();
                    assert!(
                        err <= bound[j],
                        "{task} {hidden:?} out {j}: err {err} > bound {}",
                        bound[j]
                    );
                    worst_ratio = worst_ratio.max(err / bound[j]);
                }
            }
        }
        // The bound is tight enough to be a check: the worst output uses a fair part of it
        // (0.40 of it when this was written).
        assert!(
            worst_ratio > 0.1,
            "bound is loose: worst err/bound {worst_ratio}"
        );
    }

    #[test]
    fn same_input_gives_the_same_bits_and_a_pinned_checksum() {
        let p = trained_like(TaskId::PandaUPush, &[64, 64], 11);
        let net = p.network();
        let mut rng = Rng(12);
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        for _ in 0..1000 {
            let obs: Vec<f32> = (0..net.input_width())
                .map(|_| rng.range(-2.0, 2.0) as f32)
                .collect();
            let (mut a, mut b) = ([0.0f32; 4], [0.0f32; 4]);
            net.infer(&obs, &mut a).unwrap();
            net.infer(&obs, &mut b).unwrap();
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.to_bits(), y.to_bits());
                hash = (hash ^ x.to_bits() as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
        // Integer arithmetic and IEEE-754 multiplies: this value is the same on every platform.
        // A change here is a change of the inference semantics (bump the blob version).
        assert_eq!(hash, PINNED_OUTPUT_HASH, "{hash:#x}");
    }

    const PINNED_OUTPUT_HASH: u64 = 0xc6e9_931c_8b7d_7b44;

    #[test]
    fn fixed_point_multipliers_round_half_up_and_reject_extremes() {
        let r = Requant::from_real(0.5).unwrap();
        assert_eq!((r.apply(3), r.apply(-3), r.apply(4)), (2, -1, 2));
        let r = Requant::from_real(1.0 / 3.0).unwrap();
        assert_eq!(r.apply(300), 100);
        assert_eq!(Requant::from_real(0.0), None);
        assert_eq!(Requant::from_real(f64::NAN), None);
        assert_eq!(Requant::from_real(1e-30), None);
        assert_eq!(Requant::from_real(3e9), None);
        assert!(Requant::from_real(1e9).is_some());
    }

    #[test]
    fn wrong_lengths_are_errors_not_panics() {
        let p = trained_like(TaskId::VPush, &[16], 1);
        let net = p.network();
        let mut out = [0.0f32; 4];
        assert_eq!(
            net.infer(&[0.0; 9], &mut out),
            Err(InferError::ObservationLength {
                expected: 10,
                got: 9
            })
        );
        assert_eq!(
            net.infer(&[0.0; 10], &mut out[..2]),
            Err(InferError::OutputLength {
                expected: 3,
                got: 2
            })
        );
        // NaN and huge inputs quantise to 0 and to the int8 limits.
        assert!(net.infer(&[f32::NAN; 10], &mut out).is_ok());
        assert!(net.infer(&[f32::INFINITY; 10], &mut out).is_ok());
        assert!(out.iter().all(|v| v.is_finite()));
    }
}
