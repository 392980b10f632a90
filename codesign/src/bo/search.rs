//! Maximisation of a cheap function over the unit cube (acquisitions, posterior means):
//! seeded random candidates plus given points, then compass search from the best few.
//! Deterministic given the generator's state.

use serde::{Deserialize, Serialize};
use shared::rng::Rng;

/// How hard [`maximise`] looks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchConfig {
    /// Uniform random candidates.
    pub candidates: usize,
    /// Compass searches, from the best candidates.
    pub local_starts: usize,
    /// Function evaluations per compass search.
    pub local_budget: usize,
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            candidates: 256,
            local_starts: 3,
            local_budget: 120,
        }
    }
}

/// A uniform point of the `dims`-cube.
pub fn random_point(dims: usize, rng: &mut Rng) -> Vec<f64> {
    (0..dims).map(|_| rng.unit()).collect()
}

/// Compass search from `x` (value `fx`): try `+-step` along each axis, move to the first
/// improvement, halve the step when none; stops below a step of 1e-3 or after `budget`
/// evaluations.
fn compass(
    f: &impl Fn(&[f64]) -> f64,
    mut x: Vec<f64>,
    mut fx: f64,
    budget: usize,
) -> (Vec<f64>, f64) {
    let mut step = 0.1;
    let mut used = 0;
    while step >= 1e-3 && used < budget {
        let mut improved = false;
        'axes: for d in 0..x.len() {
            for sign in [1.0, -1.0] {
                let mut t = x.clone();
                t[d] = (t[d] + sign * step).clamp(0.0, 1.0);
                if t[d] == x[d] {
                    continue;
                }
                let ft = f(&t);
                used += 1;
                if ft > fx {
                    x = t;
                    fx = ft;
                    improved = true;
                    break 'axes;
                }
                if used >= budget {
                    break 'axes;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    (x, fx)
}

/// The best point found of `f` over `[0, 1]^dims`: `include` (e.g. the observed designs) and
/// `config.candidates` random points, then compass searches from the best `local_starts`.
/// Non-finite values count as minus infinity. Ties go to the earlier point.
pub fn maximise(
    f: impl Fn(&[f64]) -> f64,
    dims: usize,
    include: &[Vec<f64>],
    config: &SearchConfig,
    rng: &mut Rng,
) -> (Vec<f64>, f64) {
    let value = |x: &[f64]| {
        let v = f(x);
        if v.is_finite() { v } else { f64::NEG_INFINITY }
    };
    let mut points: Vec<(Vec<f64>, f64)> = include.iter().map(|x| (x.clone(), value(x))).collect();
    for _ in 0..config.candidates {
        let x = random_point(dims, rng);
        let v = value(&x);
        points.push((x, v));
    }
    // Stable sort, best first: equal values keep their order.
    points.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut best = points
        .first()
        .cloned()
        .unwrap_or_else(|| (vec![0.5; dims], value(&vec![0.5; dims])));
    for (x, v) in points.into_iter().take(config.local_starts) {
        if v == f64::NEG_INFINITY {
            break;
        }
        let (x, v) = compass(&value, x, v, config.local_budget);
        if v > best.1 {
            best = (x, v);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_peak_of_a_smooth_function_and_is_deterministic() {
        let f = |x: &[f64]| -((x[0] - 0.3).powi(2) + 4.0 * (x[1] - 0.8).powi(2));
        let run = || maximise(f, 2, &[], &SearchConfig::default(), &mut Rng::new(4));
        let (x, v) = run();
        assert!(
            (x[0] - 0.3).abs() < 2e-3 && (x[1] - 0.8).abs() < 2e-3,
            "{x:?} {v}"
        );
        assert_eq!(run(), (x, v));
        // A peak on the boundary.
        let (x, _) = maximise(|x| x[0], 1, &[], &SearchConfig::default(), &mut Rng::new(1));
        assert_eq!(x, vec![1.0]);
    }
}
