//! The intrinsic coregionalisation model (ICM): `K((x, h), (x', h')) = B[h, h'] k(x, x')` with
//! `B = W W^T + diag(kappa)` and `k` the Matern-5/2 kernel with one length scale per input
//! dimension (ARD). The likelihood's derivatives are in the parent module.

use serde::{Deserialize, Serialize};

/// The hyperparameters of the ICM GP, in the (log-)space they are fitted in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hyper {
    /// `ln l_d`, one length scale per input dimension (inputs in the unit cube).
    pub log_lengths: Vec<f64>,
    /// `W`, tasks x rank, row-major.
    pub w: Vec<f64>,
    /// `ln kappa_h`, one per task.
    pub log_kappa: Vec<f64>,
    /// `ln sigma_n^2`, the noise variance of the standardised outputs.
    pub log_noise: f64,
}

impl Hyper {
    /// The starting point of every fit: length scales 0.3 of the cube, `W` all `1/sqrt(rank)`
    /// (tasks fully correlated, unit signal variance), `kappa` 0.1, noise variance 0.01.
    pub fn initial(dims: usize, tasks: usize, rank: usize) -> Hyper {
        Hyper {
            log_lengths: vec![0.3f64.ln(); dims],
            w: vec![1.0 / (rank as f64).sqrt(); tasks * rank],
            log_kappa: vec![0.1f64.ln(); tasks],
            log_noise: 0.01f64.ln(),
        }
    }

    /// Input dimensions.
    pub fn dims(&self) -> usize {
        self.log_lengths.len()
    }

    /// Tasks.
    pub fn tasks(&self) -> usize {
        self.log_kappa.len()
    }

    /// Coregionalisation rank.
    pub fn rank(&self) -> usize {
        self.w.len() / self.tasks().max(1)
    }

    /// The parameters as one vector: lengths, `W`, kappa, noise (the order of [`Hyper::unpack`]
    /// and of the likelihood gradient).
    pub fn pack(&self) -> Vec<f64> {
        let mut v = self.log_lengths.clone();
        v.extend_from_slice(&self.w);
        v.extend_from_slice(&self.log_kappa);
        v.push(self.log_noise);
        v
    }

    /// The inverse of [`Hyper::pack`] for the given shape.
    pub fn unpack(v: &[f64], dims: usize, tasks: usize, rank: usize) -> Hyper {
        let (l, rest) = v.split_at(dims);
        let (w, rest) = rest.split_at(tasks * rank);
        let (k, noise) = rest.split_at(tasks);
        Hyper {
            log_lengths: l.to_vec(),
            w: w.to_vec(),
            log_kappa: k.to_vec(),
            log_noise: noise[0],
        }
    }

    /// `B = W W^T + diag(kappa)`, tasks x tasks, row-major.
    pub fn coregionalisation(&self) -> Vec<f64> {
        let (t, r) = (self.tasks(), self.rank());
        let mut b = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..t {
                let mut s = 0.0;
                for k in 0..r {
                    s += self.w[i * r + k] * self.w[j * r + k];
                }
                b[i * t + j] = s;
            }
            b[i * t + i] += self.log_kappa[i].exp();
        }
        b
    }
}

pub(crate) const SQRT5: f64 = 2.236_067_977_499_79;

/// Matern-5/2 with ARD length scales `lengths` at `x`, `y`: `(1 + sqrt5 r + 5 r^2 / 3) e^{-sqrt5 r}`
/// with `r^2 = sum_d ((x_d - y_d) / l_d)^2`; unit variance (the scale lives in `B`).
pub fn matern52(x: &[f64], y: &[f64], lengths: &[f64]) -> f64 {
    let r2: f64 = x
        .iter()
        .zip(y)
        .zip(lengths)
        .map(|((a, b), l)| ((a - b) / l).powi(2))
        .sum();
    let r = r2.sqrt();
    (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * (-SQRT5 * r).exp()
}
