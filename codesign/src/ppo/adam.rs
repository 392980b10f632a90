//! Adam (Kingma and Ba) with CleanRL's epsilon of 1e-5, and global gradient-norm clipping.

use serde::{Deserialize, Serialize};

/// Adam's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// First moments.
    pub m: Vec<f64>,
    /// Second moments.
    pub v: Vec<f64>,
    /// Steps taken.
    pub t: u64,
}

/// Adam's constants: beta1 0.9, beta2 0.999, eps 1e-5 (CleanRL's, not PyTorch's 1e-8).
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-5;

impl Adam {
    /// State for `n` parameters.
    pub fn new(n: usize) -> Self {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One step with learning rate `lr`.
    pub fn step(&mut self, params: &mut [f64], grad: &[f64], lr: f64) {
        self.t += 1;
        let (c1, c2) = (
            1.0 - BETA1.powi(self.t as i32),
            1.0 - BETA2.powi(self.t as i32),
        );
        let (ms, vs) = (&mut self.m, &mut self.v);
        super::wide::widest(|| {
            for ((p, g), (m, v)) in params
                .iter_mut()
                .zip(grad)
                .zip(ms.iter_mut().zip(vs.iter_mut()))
            {
                *m = BETA1 * *m + (1.0 - BETA1) * g;
                *v = BETA2 * *v + (1.0 - BETA2) * g * g;
                *p -= lr * (*m / c1) / ((*v / c2).sqrt() + EPS);
            }
        });
    }
}

/// Scales `grad` down so that its Euclidean norm is at most `max_norm`; returns the norm before.
pub fn clip_grad_norm(grad: &mut [f64], max_norm: f64) -> f64 {
    let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
    if norm > max_norm {
        let s = max_norm / (norm + 1e-6);
        super::wide::widest(|| grad.iter_mut().for_each(|g| *g *= s));
    }
    norm
}
