//! Exact Gaussian-process regression over pairs `(d, h)` of a design in the unit cube and a task
//! (object shape) index, with the ICM kernel of [`kernel`]: the surrogate of MTBO (many tasks)
//! and of BO (one task).
//!
//! Outputs are standardised per task: each task's own mean, and its own spread once it has
//! [`MIN_TASK_OBSERVATIONS`] observations (before, the pooled spread, as one from two or three
//! points misleads the fit more than it helps); a task without observations takes the pooled mean; hyperparameters maximise the log marginal likelihood, with its analytic gradient,
//! by box-constrained L-BFGS ([`optim`]) from a fixed start, an optional warm start and seeded
//! random restarts. The Cholesky factorisation is faer's, retried with growing jitter when it
//! fails.

pub mod kernel;
pub mod optim;
#[cfg(test)]
mod tests;

use faer::Mat;
use faer::linalg::solvers::{DenseSolveCore, Solve};
use shared::rng::Rng;

use crate::stats::mean_std;
use rayon::prelude::*;

pub use kernel::Hyper;
use kernel::{SQRT5, matern52};

/// How a GP is fitted.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpConfig {
    /// Rank of `W` in `B = W W^T + diag(kappa)`.
    pub rank: usize,
    /// Random restarts of the likelihood maximisation, besides the fixed (and warm) start.
    pub restarts: usize,
    /// In a search, the fits between restarts start from the previous fit and the fixed start
    /// only; every this many iterations (and at the first fit) the random restarts run too.
    pub restart_every: usize,
    /// L-BFGS iterations per start.
    pub max_iterations: usize,
}

impl Default for GpConfig {
    fn default() -> Self {
        GpConfig {
            rank: 1,
            restarts: 4,
            restart_every: 10,
            max_iterations: 60,
        }
    }
}

/// Why a GP could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GpError {
    /// No observations.
    #[error("no observations to fit")]
    Empty,
    /// Inputs, task indices and outputs disagree in length or dimension, or a task index is out
    /// of range.
    #[error("observation {index}: {what}")]
    Malformed {
        /// Which observation.
        index: usize,
        /// What is wrong with it.
        what: String,
    },
    /// The kernel matrix is not positive definite even with the largest jitter.
    #[error("the kernel matrix could not be factorised even with jitter {jitter:e}")]
    NotPositiveDefinite {
        /// The largest jitter tried.
        jitter: f64,
    },
}

/// Bounds of the packed hyperparameters (see [`Hyper::pack`]), for standardised outputs and
/// inputs in the unit cube: length scales 0.01 to 2 (longer ones make a Matern kernel nearly
/// linear across the cube, and a search that believes that keeps querying a corner), `W` within
/// +-3, kappa 1e-6 to 4, noise variance 1e-4 to 2.
fn bounds(dims: usize, tasks: usize, rank: usize) -> (Vec<f64>, Vec<f64>) {
    let lo = Hyper {
        log_lengths: vec![0.01f64.ln(); dims],
        w: vec![-3.0; tasks * rank],
        log_kappa: vec![1e-6f64.ln(); tasks],
        log_noise: 1e-4f64.ln(),
    };
    let hi = Hyper {
        log_lengths: vec![2f64.ln(); dims],
        w: vec![3.0; tasks * rank],
        log_kappa: vec![4f64.ln(); tasks],
        log_noise: 2f64.ln(),
    };
    (lo.pack(), hi.pack())
}

/// A random starting point of the likelihood maximisation.
fn random_start(dims: usize, tasks: usize, rank: usize, rng: &mut Rng) -> Hyper {
    Hyper {
        log_lengths: (0..dims)
            .map(|_| rng.uniform(0.05f64.ln(), 2f64.ln()))
            .collect(),
        w: (0..tasks * rank).map(|_| rng.uniform(-1.5, 1.5)).collect(),
        log_kappa: (0..tasks)
            .map(|_| rng.uniform(1e-3f64.ln(), 0f64))
            .collect(),
        log_noise: rng.uniform(1e-4f64.ln(), 0.3f64.ln()),
    }
}

/// Observations a task needs before its outputs are standardised by its own mean and spread.
pub const MIN_TASK_OBSERVATIONS: usize = 5;

/// Per-task standardisation `(y - mean) / std`.
#[derive(Clone, Debug, PartialEq)]
struct Standardise {
    mean: Vec<f64>,
    std: Vec<f64>,
}

impl Standardise {
    fn new(task: &[usize], y: &[f64], tasks: usize) -> Standardise {
        let (pooled_mean, pooled_std) = mean_std(y);
        let pooled_std = if pooled_std > 1e-12 { pooled_std } else { 1.0 };
        let mut mean = vec![pooled_mean; tasks];
        let mut std = vec![pooled_std; tasks];
        for t in 0..tasks {
            let ys: Vec<f64> = task
                .iter()
                .zip(y)
                .filter(|(h, _)| **h == t)
                .map(|(_, v)| *v)
                .collect();
            if ys.is_empty() {
                continue;
            }
            let (m, s) = mean_std(&ys);
            mean[t] = m;
            if ys.len() >= MIN_TASK_OBSERVATIONS && s > 1e-12 {
                std[t] = s;
            }
        }
        Standardise { mean, std }
    }
}

/// The kernel matrix pieces of one hyperparameter setting.
struct Factorised {
    /// Cholesky factor of `K + jitter I`.
    llt: faer::linalg::solvers::Llt<f64>,
    /// `K^{-1} y`.
    alpha: Vec<f64>,
    /// The log marginal likelihood.
    lml: f64,
    /// The jitter that made the factorisation succeed.
    jitter: f64,
}

/// The squared input differences of every pair, `(x_i,d - x_j,d)^2` at `[(i n + j) dims + d]`:
/// what the likelihood needs of the inputs, computed once per fit.
struct Pairs {
    n: usize,
    dims: usize,
    sq: Vec<f64>,
}

impl Pairs {
    fn new(x: &[Vec<f64>]) -> Pairs {
        let n = x.len();
        let dims = x.first().map_or(0, Vec::len);
        let mut sq = vec![0.0; n * n * dims];
        for i in 0..n {
            for j in 0..n {
                for d in 0..dims {
                    sq[(i * n + j) * dims + d] = (x[i][d] - x[j][d]).powi(2);
                }
            }
        }
        Pairs { n, dims, sq }
    }

    /// The base kernel `k_ij` and `c_ij = (5/3)(1 + sqrt5 r) e^{-sqrt5 r}`, for which
    /// `dk_ij / d ln l_d = c_ij (x_i,d - x_j,d)^2 / l_d^2`; both n x n row-major.
    fn kernel(&self, inv_l2: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let mut k = vec![0.0; n * n];
        let mut c = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let p = &self.sq[(i * n + j) * self.dims..(i * n + j + 1) * self.dims];
                let r2: f64 = p.iter().zip(inv_l2).map(|(a, b)| a * b).sum();
                let r = r2.sqrt();
                let e = (-SQRT5 * r).exp();
                let kv = (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * e;
                let cv = 5.0 / 3.0 * (1.0 + SQRT5 * r) * e;
                k[i * n + j] = kv;
                k[j * n + i] = kv;
                c[i * n + j] = cv;
                c[j * n + i] = cv;
            }
        }
        (k, c)
    }
}

/// The base kernel matrix `k(x_i, x_j)`, n x n row-major.
fn base_kernel(x: &[Vec<f64>], lengths: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut k = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let v = matern52(&x[i], &x[j], lengths);
            k[i * n + j] = v;
            k[j * n + i] = v;
        }
    }
    k
}

fn factorise(kbase: &[f64], task: &[usize], y: &[f64], h: &Hyper) -> Result<Factorised, GpError> {
    let n = y.len();
    let t = h.tasks();
    let b = h.coregionalisation();
    let noise = h.log_noise.exp();
    let kmat = Mat::<f64>::from_fn(n, n, |i, j| {
        b[task[i] * t + task[j]] * kbase[i * n + j] + if i == j { noise } else { 0.0 }
    });
    let mean_diag = (0..n).map(|i| kmat[(i, i)]).sum::<f64>() / n as f64;
    let mut jitter = 0.0;
    let llt = loop {
        let attempt = if jitter == 0.0 {
            kmat.llt(faer::Side::Lower)
        } else {
            let mut m = kmat.clone();
            for i in 0..n {
                m[(i, i)] += jitter;
            }
            m.llt(faer::Side::Lower)
        };
        match attempt {
            Ok(llt) => break llt,
            Err(_) => {
                jitter = if jitter == 0.0 {
                    1e-10 * mean_diag
                } else {
                    jitter * 10.0
                };
                if jitter > 1e-3 * mean_diag {
                    return Err(GpError::NotPositiveDefinite { jitter });
                }
            }
        }
    };
    let rhs = Mat::<f64>::from_fn(n, 1, |i, _| y[i]);
    let sol = llt.solve(&rhs);
    let alpha: Vec<f64> = (0..n).map(|i| sol[(i, 0)]).collect();
    let l = llt.L();
    let log_det: f64 = (0..n).map(|i| l[(i, i)].ln()).sum::<f64>() * 2.0;
    let fit: f64 = y.iter().zip(&alpha).map(|(a, b)| a * b).sum();
    let lml = -0.5 * fit - 0.5 * log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    if !lml.is_finite() {
        return Err(GpError::NotPositiveDefinite { jitter });
    }
    Ok(Factorised {
        llt,
        alpha,
        lml,
        jitter,
    })
}

/// The log marginal likelihood of standardised outputs `y` at inputs `x` (unit cube) and task
/// indices `task` under `h`, and its gradient with respect to [`Hyper::pack`]:
/// `d lml / d theta = 0.5 tr((alpha alpha^T - K^{-1}) dK / d theta)`.
pub fn log_marginal_likelihood(
    x: &[Vec<f64>],
    task: &[usize],
    y: &[f64],
    h: &Hyper,
) -> Result<(f64, Vec<f64>), GpError> {
    lml_with_grad(&Pairs::new(x), task, y, h)
}

fn lml_with_grad(
    pairs: &Pairs,
    task: &[usize],
    y: &[f64],
    h: &Hyper,
) -> Result<(f64, Vec<f64>), GpError> {
    let n = y.len();
    let (t, r, dims) = (h.tasks(), h.rank(), h.dims());
    let inv_l2: Vec<f64> = h.log_lengths.iter().map(|v| (-2.0 * v).exp()).collect();
    let (kbase, c) = pairs.kernel(&inv_l2);
    let f = factorise(&kbase, task, y, h)?;
    let kinv = f.llt.inverse();
    let b = h.coregionalisation();
    let mut grad = vec![0.0; dims + t * r + t + 1];
    // A = alpha alpha^T - K^{-1} (symmetric); M[h, h'] = sum over i in h, j in h' of A_ij k_ij;
    // the length-scale gradient is 0.5 sum_ij A_ij B_ij c_ij (x_i,d - x_j,d)^2 / l_d^2. Pairs
    // below the diagonal count twice; the diagonal adds nothing to the length scales.
    let mut m = vec![0.0; t * t];
    let mut trace = 0.0;
    let mut g_len = vec![0.0; dims];
    for i in 0..n {
        // Column i of the symmetric K^{-1} is its row i, contiguous.
        let kinv_i = kinv.col_as_slice(i);
        let aii = f.alpha[i] * f.alpha[i] - kinv_i[i];
        trace += aii;
        m[task[i] * t + task[i]] += aii * kbase[i * n + i];
        for j in 0..i {
            let aij = f.alpha[i] * f.alpha[j] - kinv_i[j];
            let (ti, tj) = (task[i], task[j]);
            let ak = aij * kbase[i * n + j];
            m[ti * t + tj] += ak;
            m[tj * t + ti] += ak;
            let w = aij * b[ti * t + tj] * c[i * n + j];
            let p = &pairs.sq[(i * n + j) * dims..(i * n + j + 1) * dims];
            for (g, sq) in g_len.iter_mut().zip(p) {
                *g += w * sq;
            }
        }
    }
    for d in 0..dims {
        grad[d] = g_len[d] * inv_l2[d];
    }
    for a_task in 0..t {
        for k in 0..r {
            grad[dims + a_task * r + k] =
                (0..t).map(|hp| m[a_task * t + hp] * h.w[hp * r + k]).sum();
        }
        grad[dims + t * r + a_task] = 0.5 * m[a_task * t + a_task] * h.log_kappa[a_task].exp();
    }
    grad[dims + t * r + t] = 0.5 * h.log_noise.exp() * trace;
    Ok((f.lml, grad))
}

/// A fitted GP.
#[derive(Clone, Debug)]
pub struct Gp {
    hyper: Hyper,
    x: Vec<Vec<f64>>,
    task: Vec<usize>,
    lengths: Vec<f64>,
    b: Vec<f64>,
    alpha: Vec<f64>,
    /// The Cholesky factor, lower, row-major.
    l: Vec<f64>,
    standardise: Standardise,
    /// `(1/T) sum_h std_h B[h, t]` per task `t`: the weight of an observation of task `t` in
    /// [`Gp::mean_over_tasks`].
    task_mean_weight: Vec<f64>,
    lml: f64,
    jitter: f64,
}

fn check(x: &[Vec<f64>], task: &[usize], y: &[f64], tasks: usize) -> Result<usize, GpError> {
    if y.is_empty() {
        return Err(GpError::Empty);
    }
    let dims = x.first().map_or(0, Vec::len);
    if x.len() != y.len() || task.len() != y.len() {
        return Err(GpError::Malformed {
            index: x.len().min(task.len()).min(y.len()),
            what: format!(
                "{} inputs, {} task indices and {} outputs",
                x.len(),
                task.len(),
                y.len()
            ),
        });
    }
    for (i, ((xi, ti), yi)) in x.iter().zip(task).zip(y).enumerate() {
        let bad = if xi.len() != dims {
            Some(format!("{} input values, expected {dims}", xi.len()))
        } else if xi.iter().any(|v| !v.is_finite()) || !yi.is_finite() {
            Some("a value is not finite".to_string())
        } else if *ti >= tasks {
            Some(format!("task {ti} of {tasks}"))
        } else {
            None
        };
        if let Some(what) = bad {
            return Err(GpError::Malformed { index: i, what });
        }
    }
    Ok(dims)
}

impl Gp {
    /// Fits a GP with `tasks` tasks to `(x, task) -> y` (inputs in the unit cube): L-BFGS on the
    /// log marginal likelihood from `warm` if given, from [`Hyper::initial`], and from
    /// `config.restarts` random starts drawn from `seed`; the best wins.
    pub fn fit(
        x: &[Vec<f64>],
        task: &[usize],
        y: &[f64],
        tasks: usize,
        config: &GpConfig,
        warm: Option<&Hyper>,
        seed: u64,
    ) -> Result<Gp, GpError> {
        let dims = check(x, task, y, tasks)?;
        let rank = config.rank.max(1);
        let standardise = Standardise::new(task, y, tasks);
        let ys: Vec<f64> = task
            .iter()
            .zip(y)
            .map(|(t, v)| (v - standardise.mean[*t]) / standardise.std[*t])
            .collect();
        let (lo, hi) = bounds(dims, tasks, rank);
        let warm = warm.filter(|w| w.dims() == dims && w.tasks() == tasks && w.rank() == rank);
        let mut starts: Vec<Hyper> = warm.into_iter().cloned().collect();
        starts.push(Hyper::initial(dims, tasks, rank));
        let mut rng = Rng::new(seed);
        starts.extend((0..config.restarts).map(|_| random_start(dims, tasks, rank, &mut rng)));
        let pairs = Pairs::new(x);
        // The starts run in parallel; the best is chosen in start order, so the answer does not
        // depend on the number of threads.
        let minima: Vec<Option<optim::Minimum>> = starts
            .par_iter()
            .map(|start| {
                let objective = |v: &[f64]| {
                    let h = Hyper::unpack(v, dims, tasks, rank);
                    lml_with_grad(&pairs, task, &ys, &h)
                        .ok()
                        .map(|(l, g)| (-l, g.iter().map(|v| -v).collect()))
                };
                optim::minimise_in_box(objective, &start.pack(), &lo, &hi, config.max_iterations)
            })
            .collect();
        let mut best: Option<(f64, Hyper)> = None;
        for m in minima.into_iter().flatten() {
            if best.as_ref().is_none_or(|(v, _)| m.value < *v) {
                best = Some((m.value, Hyper::unpack(&m.x, dims, tasks, rank)));
            }
        }
        let hyper = match best {
            Some((_, h)) => h,
            // Every start failed: the fixed start with the largest noise still factorises.
            None => Hyper {
                log_noise: hi[hi.len() - 1],
                ..Hyper::initial(dims, tasks, rank)
            },
        };
        Gp::with_hyper_standardised(x, task, &ys, hyper, standardise)
    }

    /// A GP with given hyperparameters (no fitting).
    pub fn with_hyper(
        x: &[Vec<f64>],
        task: &[usize],
        y: &[f64],
        hyper: Hyper,
    ) -> Result<Gp, GpError> {
        check(x, task, y, hyper.tasks())?;
        let standardise = Standardise::new(task, y, hyper.tasks());
        let ys: Vec<f64> = task
            .iter()
            .zip(y)
            .map(|(t, v)| (v - standardise.mean[*t]) / standardise.std[*t])
            .collect();
        Gp::with_hyper_standardised(x, task, &ys, hyper, standardise)
    }

    fn with_hyper_standardised(
        x: &[Vec<f64>],
        task: &[usize],
        ys: &[f64],
        hyper: Hyper,
        standardise: Standardise,
    ) -> Result<Gp, GpError> {
        let lengths: Vec<f64> = hyper.log_lengths.iter().map(|v| v.exp()).collect();
        let kbase = base_kernel(x, &lengths);
        let f = factorise(&kbase, task, ys, &hyper)?;
        let n = ys.len();
        let lf = f.llt.L();
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                l[i * n + j] = lf[(i, j)];
            }
        }
        let b = hyper.coregionalisation();
        let t = hyper.tasks();
        let task_mean_weight = (0..t)
            .map(|tj| {
                (0..t)
                    .map(|h| standardise.std[h] * b[h * t + tj])
                    .sum::<f64>()
                    / t as f64
            })
            .collect();
        Ok(Gp {
            b,
            task_mean_weight,
            hyper,
            x: x.to_vec(),
            task: task.to_vec(),
            lengths,
            alpha: f.alpha,
            l,
            standardise,
            lml: f.lml,
            jitter: f.jitter,
        })
    }

    /// The fitted hyperparameters.
    pub fn hyper(&self) -> &Hyper {
        &self.hyper
    }

    /// `B`, tasks x tasks, row-major (in standardised units).
    pub fn coregionalisation(&self) -> &[f64] {
        &self.b
    }

    /// The log marginal likelihood of the standardised outputs at the fitted hyperparameters.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// The jitter the factorisation needed (0 when none).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Tasks.
    pub fn tasks(&self) -> usize {
        self.hyper.tasks()
    }

    /// Posterior mean and variance of the latent function at `(x, task)`, in output units;
    /// `scratch` is resized to the number of observations.
    pub fn predict_with(&self, x: &[f64], task: usize, scratch: &mut Vec<f64>) -> (f64, f64) {
        let n = self.alpha.len();
        let t = self.tasks();
        scratch.clear();
        scratch.extend(
            self.x
                .iter()
                .zip(&self.task)
                .map(|(xi, ti)| self.b[task * t + ti] * matern52(x, xi, &self.lengths)),
        );
        let mean: f64 = scratch.iter().zip(&self.alpha).map(|(a, b)| a * b).sum();
        // v = L^{-1} k*, in place.
        for i in 0..n {
            let row = &self.l[i * n..i * n + i];
            let s: f64 = row.iter().zip(scratch.iter()).map(|(a, b)| a * b).sum();
            scratch[i] = (scratch[i] - s) / self.l[i * n + i];
        }
        let vv: f64 = scratch.iter().map(|v| v * v).sum();
        let var = (self.b[task * t + task] - vv).max(0.0);
        let (m, s) = (self.standardise.mean[task], self.standardise.std[task]);
        (mean * s + m, var * s * s)
    }

    /// The posterior mean averaged over every task, `(1/T) sum_h mu(x, h)`, in output units: one
    /// pass over the observations, no variance.
    pub fn mean_over_tasks(&self, x: &[f64]) -> f64 {
        let t = self.tasks();
        let mut s = 0.0;
        for ((xi, ti), a) in self.x.iter().zip(&self.task).zip(&self.alpha) {
            s += self.task_mean_weight[*ti] * matern52(x, xi, &self.lengths) * a;
        }
        s + self.standardise.mean.iter().sum::<f64>() / t as f64
    }

    /// [`Gp::predict_with`] with its own scratch.
    pub fn predict(&self, x: &[f64], task: usize) -> (f64, f64) {
        self.predict_with(x, task, &mut Vec::new())
    }
}
