//! `codesign bench-gp`: wall time of one MTBO iteration (GP fit with restarts, the
//! recommendation `argmax_d mean_h mu`, and the UCB acquisition over every shape) at given
//! numbers of observations, on a synthetic smooth objective of the given size (by default the
//! authors' setting: a 5-D design, 2 tasks).

use std::io::Write;
use std::time::Instant;

use shared::rng::Rng;

use crate::bo::{Iteration, Method, Objective, OptConfig, OptState, Outcome, Query};
use crate::gp::Gp;

/// A smooth synthetic objective of any size; one evaluation costs next to nothing, so a step's
/// time is the optimiser's.
struct Smooth {
    dims: usize,
    shapes: usize,
}

impl Smooth {
    fn value(&self, d: &[f64], h: usize) -> f64 {
        let phase = 0.3 * h as f64;
        d.iter()
            .enumerate()
            .map(|(i, x)| ((3.0 + i as f64) * x + phase).sin())
            .sum::<f64>()
            / self.dims as f64
    }
}

impl Objective for Smooth {
    fn dims(&self) -> usize {
        self.dims
    }
    fn shapes(&self) -> usize {
        self.shapes
    }
    fn valid(&self, _design: &[f64]) -> bool {
        true
    }
    fn fallback_design(&self) -> Vec<f64> {
        vec![0.5; self.dims]
    }
    fn evaluate(&self, design: &[f64], shape: usize, _seed: u64) -> Outcome {
        Outcome {
            score: self.value(design, shape),
            success: 0.0,
            mean_mee: 0.0,
            rollouts: 1,
        }
    }
}

/// Runs the benchmark and prints one line per size: median, min and max over `repeats`.
pub fn run(
    observations: &[usize],
    dims: usize,
    shapes: usize,
    repeats: usize,
    out: &mut impl Write,
) -> Result<(), String> {
    if dims == 0 || shapes == 0 || repeats == 0 || observations.contains(&0) {
        return Err(
            "--dims, --shapes, --repeats and every --observations must be at least 1".into(),
        );
    }
    let objective = Smooth { dims, shapes };
    let config = OptConfig::new(Method::Mtbo, usize::MAX, 1);
    let _ = writeln!(
        out,
        "one MTBO iteration (GP fit + recommendation + UCB over {shapes} shapes), {dims}-D design, medians of {repeats}; {} random restarts every {} iterations, warm starts between:",
        config.gp.restarts, config.gp.restart_every
    );
    for &n in observations {
        let mut rng = Rng::new(n as u64);
        let iterations: Vec<Iteration> = (0..n)
            .map(|i| {
                let design: Vec<f64> = (0..dims).map(|_| rng.unit()).collect();
                let shape = (rng.next_u64() % shapes as u64) as usize;
                let outcome = objective.evaluate(&design, shape, 0);
                Iteration {
                    index: i,
                    queries: vec![Query {
                        design: design.clone(),
                        shape: Some(shape),
                        valid: true,
                        outcome,
                    }],
                    best_design: design,
                    best_value: 0.0,
                    rollouts_total: i as u64 + 1,
                }
            })
            .collect();
        let mut base = OptState::new(config.clone(), dims, shapes).map_err(|e| e.to_string())?;
        base.iterations = iterations;
        let x: Vec<Vec<f64>> = base.queries().map(|q| q.design.clone()).collect();
        let task: Vec<usize> = base.queries().map(|q| q.shape.unwrap_or(0)).collect();
        let y: Vec<f64> = base.queries().map(|q| q.outcome.score).collect();
        // A warm start as the loop has it: the hyperparameters of the fit one observation earlier.
        let warm = Gp::fit(&x[1..], &task[1..], &y[1..], shapes, &config.gp, None, 0)
            .map_err(|e| e.to_string())?;
        base.hyper = Some(warm.hyper().clone());
        // Two schedules of the same iteration: the random restarts running, and warm only.
        let time = |restart_every: usize| -> Result<(f64, f64), String> {
            let mut c = config.clone();
            c.gp.restart_every = restart_every;
            let mut fit_config = c.gp.clone();
            if restart_every != 1 {
                fit_config.restarts = 0;
            }
            let (mut step, mut fit) = (Vec::new(), Vec::new());
            for _ in 0..repeats {
                let start = Instant::now();
                Gp::fit(&x, &task, &y, shapes, &fit_config, Some(warm.hyper()), 1)
                    .map_err(|e| e.to_string())?;
                fit.push(start.elapsed().as_secs_f64() * 1e3);
                let mut state = base.clone();
                state.config = c.clone();
                let start = Instant::now();
                state.step(&objective).map_err(|e| e.to_string())?;
                step.push(start.elapsed().as_secs_f64() * 1e3);
            }
            step.sort_by(f64::total_cmp);
            fit.sort_by(f64::total_cmp);
            Ok((step[repeats / 2], fit[repeats / 2]))
        };
        let (restart, restart_fit) = time(1)?;
        let (warm_step, warm_fit) = time(usize::MAX)?;
        let every = config.gp.restart_every as f64;
        let _ = writeln!(
            out,
            "  {n:>4} observations: {:>8.2} ms mean per iteration; restart iteration {restart:.2} ms (fit {restart_fit:.2}), warm iteration {warm_step:.2} ms (fit {warm_fit:.2})",
            (restart + (every - 1.0) * warm_step) / every
        );
    }
    Ok(())
}
