//! Minimisation inside a box: projected L-BFGS with a backtracking (Armijo) line search.
//! Deterministic: no randomness, a fixed order of operations.

/// What a minimisation reached.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    /// The point.
    pub x: Vec<f64>,
    /// The objective there.
    pub value: f64,
    /// Iterations taken.
    pub iterations: usize,
}

const MEMORY: usize = 7;

fn project(x: &mut [f64], lower: &[f64], upper: &[f64]) {
    for ((v, lo), hi) in x.iter_mut().zip(lower).zip(upper) {
        *v = v.clamp(*lo, *hi);
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `f` (value and gradient, `None` where it cannot be evaluated) from `x0` inside
/// `[lower, upper]`, for at most `max_iterations` iterations.
///
/// Returns `None` when `f` fails at the (projected) start.
pub fn minimise_in_box(
    mut f: impl FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    max_iterations: usize,
) -> Option<Minimum> {
    let mut x = x0.to_vec();
    project(&mut x, lower, upper);
    let (mut fx, mut g) = f(&x)?;
    let mut memory: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::with_capacity(MEMORY);
    let mut iterations = 0;
    let mut last_active: Vec<bool> = Vec::new();
    while iterations < max_iterations {
        iterations += 1;
        // Two-loop recursion for d = -H g.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(memory.len());
        for (s, y, rho) in memory.iter().rev() {
            let a = rho * dot(s, &q);
            for (qi, yi) in q.iter_mut().zip(y) {
                *qi -= a * yi;
            }
            alphas.push(a);
        }
        if let Some((s, y, _)) = memory.last() {
            let gamma = dot(s, y) / dot(y, y);
            for qi in q.iter_mut() {
                *qi *= gamma;
            }
        }
        for ((s, y, rho), a) in memory.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &q);
            for (qi, si) in q.iter_mut().zip(s) {
                *qi += (a - b) * si;
            }
        }
        // Coordinates held by the box (at a bound, the gradient pushing outward) do not move.
        let active: Vec<bool> = x
            .iter()
            .zip(&g)
            .zip(lower.iter().zip(upper))
            .map(|((xi, gi), (lo, hi))| (*xi <= *lo && *gi > 0.0) || (*xi >= *hi && *gi < 0.0))
            .collect();
        if active != last_active {
            // The free subspace changed: curvature pairs from the old one mislead.
            memory.clear();
            last_active = active.clone();
        }
        let free = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(&active)
                .map(|(vi, a)| if *a { 0.0 } else { -vi })
                .collect()
        };
        let mut d = free(&q);
        if dot(&d, &g) >= 0.0 {
            d = free(&g);
            memory.clear();
        }
        // Backtracking on the projected path; without curvature information the first trial
        // moves at most 1 in any coordinate.
        let mut step = if memory.is_empty() {
            1.0f64.min(1.0 / d.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300))
        } else {
            1.0
        };
        let mut accepted = None;
        for _ in 0..30 {
            let mut trial: Vec<f64> = x.iter().zip(&d).map(|(xi, di)| xi + step * di).collect();
            project(&mut trial, lower, upper);
            let moved: Vec<f64> = trial.iter().zip(&x).map(|(a, b)| a - b).collect();
            let decrease = dot(&g, &moved);
            if decrease >= 0.0 && moved.iter().all(|m| *m == 0.0) {
                break;
            }
            if let Some((ft, gt)) = f(&trial)
                && ft.is_finite()
                && ft <= fx + 1e-4 * decrease.min(0.0)
            {
                accepted = Some((trial, ft, gt, moved));
                break;
            }
            step *= 0.5;
        }
        let Some((trial, ft, gt, s)) = accepted else {
            break;
        };
        // Curvature only along the coordinates that moved (the box held the others).
        let y: Vec<f64> = gt
            .iter()
            .zip(&g)
            .zip(&s)
            .map(|((a, b), si)| if *si == 0.0 { 0.0 } else { a - b })
            .collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() {
            if memory.len() == MEMORY {
                memory.remove(0);
            }
            memory.push((s, y, 1.0 / sy));
        } else {
            // No positive curvature along the step: the quasi-Newton model is stale.
            memory.clear();
        }
        let converged = (fx - ft).abs() <= 1e-10 * (1.0 + fx.abs());
        x = trial;
        fx = ft;
        g = gt;
        // The projected gradient: zero where the box stops the descent.
        let pg = x
            .iter()
            .zip(&g)
            .zip(lower.iter().zip(upper))
            .map(|((xi, gi), (lo, hi))| {
                if (*xi <= *lo && *gi > 0.0) || (*xi >= *hi && *gi < 0.0) {
                    0.0
                } else {
                    *gi
                }
            })
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if converged || pg < 1e-5 {
            break;
        }
    }
    Some(Minimum {
        x,
        value: fx,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_rosenbrock_and_respects_the_box() {
        let rosen = |x: &[f64]| {
            let (a, b) = (x[0], x[1]);
            let v = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let g = vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ];
            Some((v, g))
        };
        let m = minimise_in_box(rosen, &[-1.2, 1.0], &[-2.0, -2.0], &[2.0, 2.0], 500).unwrap();
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{m:?}"
        );
        // With the box cutting off the minimum, the answer is on the boundary.
        let m = minimise_in_box(rosen, &[-1.2, 0.5], &[-2.0, -2.0], &[0.5, 2.0], 500).unwrap();
        assert!(
            (m.x[0] - 0.5).abs() < 1e-9 && (m.x[1] - 0.25).abs() < 1e-3,
            "{m:?}"
        );
    }
}
