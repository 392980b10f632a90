//! A dense tanh MLP over batches, with its backward pass written out.
//!
//! Weights of a layer are stored row-major `outputs x inputs`, which nalgebra reads (column-major)
//! as `W^T`, the `inputs x outputs` matrix a batch multiplies by: `Z = A W^T + 1 b^T`.

use nalgebra::{DMatrix, DMatrixView};
use serde::{Deserialize, Serialize};

use shared::rng::Rng;

use super::tanh::{tanh, tanh_in_place};

/// One dense layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    /// Inputs.
    pub inputs: usize,
    /// Outputs.
    pub outputs: usize,
    /// `outputs x inputs`, row-major.
    pub w: Vec<f64>,
    /// `outputs`.
    pub b: Vec<f64>,
}

impl Dense {
    /// `W^T` as an `inputs x outputs` matrix view.
    pub fn wt(&self) -> DMatrixView<'_, f64> {
        DMatrixView::from_slice(&self.w, self.inputs, self.outputs)
    }
}

/// A multilayer perceptron: tanh on every hidden layer, linear output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    /// Input first.
    pub layers: Vec<Dense>,
}

/// The activations of a forward pass, kept for the backward pass: `acts[0]` is the input,
/// `acts[l]` the output of layer `l - 1` (after tanh for hidden layers).
#[derive(Clone, Debug)]
pub struct Cache {
    /// Batch x width matrices.
    pub acts: Vec<DMatrix<f64>>,
}

/// An orthogonal `rows x cols` matrix scaled by `gain` (Saxe et al.; CleanRL's `layer_init`):
/// the Q of a QR factorisation of a Gaussian matrix, signs fixed by R's diagonal.
fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Rng) -> Vec<f64> {
    let (n, m) = (rows.max(cols), rows.min(cols));
    let g = DMatrix::from_fn(n, m, |_, _| rng.standard_normal());
    let qr = g.qr();
    let (q, r) = (qr.q(), qr.r());
    let mut q = q.columns(0, m).into_owned();
    for j in 0..m {
        if r[(j, j)] < 0.0 {
            q.column_mut(j).neg_mut();
        }
    }
    // q is n x m with orthonormal columns; lay it out as rows x cols, row-major.
    let mut w = vec![0.0; rows * cols];
    for i in 0..rows {
        for j in 0..cols {
            w[i * cols + j] = gain * if rows >= cols { q[(i, j)] } else { q[(j, i)] };
        }
    }
    w
}

impl Mlp {
    /// An MLP of the given widths, orthogonally initialised: gain `sqrt(2)` on hidden layers and
    /// `output_gain` on the last, biases 0 (CleanRL's `ppo_continuous_action.py`).
    pub fn new(widths: &[usize], output_gain: f64, rng: &mut Rng) -> Mlp {
        let n = widths.len() - 1;
        let layers = (0..n)
            .map(|l| {
                let gain = if l + 1 == n { output_gain } else { 2f64.sqrt() };
                Dense {
                    inputs: widths[l],
                    outputs: widths[l + 1],
                    w: orthogonal(widths[l + 1], widths[l], gain, rng),
                    b: vec![0.0; widths[l + 1]],
                }
            })
            .collect();
        Mlp { layers }
    }

    /// Input width.
    pub fn inputs(&self) -> usize {
        self.layers[0].inputs
    }

    /// Output width.
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.layers.iter().map(|l| l.w.len() + l.b.len()).sum()
    }

    /// Whether the MLP has no parameters (never, for a built one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forward pass over a batch (`batch x inputs`), keeping the activations.
    pub fn forward(&self, x: DMatrix<f64>) -> Cache {
        super::wide::widest(|| self.forward_in(x))
    }

    #[inline(always)]
    fn forward_in(&self, x: DMatrix<f64>) -> Cache {
        let mut acts = Vec::with_capacity(self.layers.len() + 1);
        acts.push(x);
        let last = self.layers.len() - 1;
        for (l, layer) in self.layers.iter().enumerate() {
            let mut z = &acts[l] * layer.wt();
            // Column-major: one output's column is contiguous.
            for (mut col, b) in z.column_iter_mut().zip(&layer.b) {
                col.add_scalar_mut(*b);
            }
            if l < last {
                tanh_in_place(z.as_mut_slice());
            }
            acts.push(z);
        }
        Cache { acts }
    }

    /// The output of a forward pass.
    pub fn output(cache: &Cache) -> &DMatrix<f64> {
        &cache.acts[cache.acts.len() - 1]
    }

    /// One input row through the network (no cache).
    pub fn forward_one(&self, x: &[f64], out: &mut Vec<f64>) {
        let mut pre = self.pre_activations(x);
        *out = pre.pop().expect("an MLP has layers");
    }

    /// Every layer's pre-activation `W a + b` for one input row (the last is the output).
    pub fn pre_activations(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let mut pre: Vec<Vec<f64>> = Vec::with_capacity(self.layers.len());
        let mut a = x.to_vec();
        for layer in &self.layers {
            if let Some(z) = pre.last() {
                a.clear();
                a.extend(z.iter().map(|v| tanh(*v)));
            }
            let z = (0..layer.outputs)
                .map(|j| {
                    let row = &layer.w[j * layer.inputs..(j + 1) * layer.inputs];
                    layer.b[j] + row.iter().zip(&a).map(|(w, x)| w * x).sum::<f64>()
                })
                .collect();
            pre.push(z);
        }
        pre
    }

    /// Backward pass: given `d_out = dL/d(output)` (`batch x outputs`), accumulates
    /// `dL/d(parameters)` into `grad` (laid out as [`Self::params`]).
    pub fn backward(&self, cache: &Cache, d_out: DMatrix<f64>, grad: &mut [f64]) {
        super::wide::widest(|| self.backward_in(cache, d_out, grad));
    }

    #[inline(always)]
    fn backward_in(&self, cache: &Cache, d_out: DMatrix<f64>, grad: &mut [f64]) {
        let last = self.layers.len() - 1;
        let mut offsets = Vec::with_capacity(self.layers.len());
        let mut o = 0;
        for l in &self.layers {
            offsets.push(o);
            o += l.w.len() + l.b.len();
        }
        let mut dz = d_out;
        for l in (0..=last).rev() {
            let layer = &self.layers[l];
            if l < last {
                // d tanh(z) = 1 - tanh(z)^2, with tanh(z) the cached activation.
                dz.zip_apply(&cache.acts[l + 1], |d, a| *d *= 1.0 - a * a);
            }
            let a_prev = &cache.acts[l];
            // dW (outputs x inputs, row-major) = dZ^T A_prev; as column-major inputs x outputs
            // that is A_prev^T dZ.
            let dwt = a_prev.transpose() * &dz;
            let g = &mut grad[offsets[l]..offsets[l] + layer.w.len() + layer.b.len()];
            for (gi, v) in g[..layer.w.len()].iter_mut().zip(dwt.as_slice()) {
                *gi += v;
            }
            for (j, gb) in g[layer.w.len()..].iter_mut().enumerate() {
                *gb += dz.column(j).sum();
            }
            if l > 0 {
                dz = &dz * layer.wt().transpose();
            }
        }
    }

    /// The parameters, flattened: per layer its weights then its biases.
    pub fn params(&self) -> impl Iterator<Item = &f64> {
        self.layers.iter().flat_map(|l| l.w.iter().chain(&l.b))
    }

    /// Overwrites the parameters from a slice laid out as [`Self::params`], [`Self::len`] long.
    pub fn set_params(&mut self, p: &[f64]) {
        let mut rest = p;
        for l in &mut self.layers {
            let (w, tail) = rest.split_at(l.w.len());
            let (b, tail) = tail.split_at(l.b.len());
            l.w.copy_from_slice(w);
            l.b.copy_from_slice(b);
            rest = tail;
        }
        assert!(rest.is_empty(), "parameter count");
    }
}
