//! A synthetic family of correlated tasks for testing and benchmarking the optimisers without
//! rollouts: shifted and scaled Branin functions, negated so that larger is better.

use super::{Objective, Outcome};

/// The Branin function on `x1 in [-5, 10], x2 in [0, 15]` (minimum 0.397887).
pub fn branin(x1: f64, x2: f64) -> f64 {
    let (a, b, c) = (
        1.0,
        5.1 / (4.0 * std::f64::consts::PI.powi(2)),
        5.0 / std::f64::consts::PI,
    );
    let (r, s, t) = (6.0, 10.0, 1.0 / (8.0 * std::f64::consts::PI));
    a * (x2 - b * x1 * x1 + c * x1 - r).powi(2) + s * (1.0 - t) * x1.cos() + s
}

/// `tasks` correlated tasks on the unit square: task `h` is `-branin` of the point shifted by
/// `(0.4 h, -0.3 h)` in Branin's coordinates, scaled by `1 + 0.25 h`, divided by 100, plus
/// `0.1 h`. Every evaluation counts as one rollout.
#[derive(Clone, Copy, Debug)]
pub struct ShiftedBranin {
    /// Number of tasks.
    pub tasks: usize,
}

impl ShiftedBranin {
    /// Task `h` at `u` in the unit square.
    pub fn task_value(&self, u: &[f64], h: usize) -> f64 {
        let hf = h as f64;
        let x1 = -5.0 + 15.0 * u[0] + 0.4 * hf;
        let x2 = 15.0 * u[1] - 0.3 * hf;
        -(1.0 + 0.25 * hf) * branin(x1, x2) / 100.0 + 0.1 * hf
    }

    /// The mean over tasks at `u`: what the optimisers maximise.
    pub fn mean_value(&self, u: &[f64]) -> f64 {
        (0..self.tasks).map(|h| self.task_value(u, h)).sum::<f64>() / self.tasks as f64
    }

    /// The maximum and minimum of [`ShiftedBranin::mean_value`] on a 401 x 401 grid, refined by
    /// compass search from the best grid point.
    pub fn extremes(&self) -> (f64, f64) {
        let n = 400;
        let (mut best, mut worst, mut arg) = (f64::NEG_INFINITY, f64::INFINITY, [0.0, 0.0]);
        for i in 0..=n {
            for j in 0..=n {
                let u = [i as f64 / n as f64, j as f64 / n as f64];
                let v = self.mean_value(&u);
                if v > best {
                    best = v;
                    arg = u;
                }
                worst = worst.min(v);
            }
        }
        let mut step = 1.0 / n as f64;
        while step > 1e-9 {
            let mut moved = false;
            for d in 0..2 {
                for s in [step, -step] {
                    let mut t = arg;
                    t[d] = (t[d] + s).clamp(0.0, 1.0);
                    let v = self.mean_value(&t);
                    if v > best {
                        best = v;
                        arg = t;
                        moved = true;
                    }
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        (best, worst)
    }
}

impl Objective for ShiftedBranin {
    fn dims(&self) -> usize {
        2
    }
    fn shapes(&self) -> usize {
        self.tasks
    }
    fn valid(&self, _design: &[f64]) -> bool {
        true
    }
    fn fallback_design(&self) -> Vec<f64> {
        vec![0.5; 2]
    }
    fn evaluate(&self, design: &[f64], shape: usize, _seed: u64) -> Outcome {
        let score = self.task_value(design, shape);
        Outcome {
            score,
            success: 0.0,
            mean_mee: 0.0,
            rollouts: 1,
        }
    }
}
