//! The upper level: searching the tool morphology `d` for the trained universal policy.
//!
//! The objective of a design `d` on object shape `h` is `f(d, h)`, measured by rollouts (see
//! [`Objective`]); a design's worth is `mean_h f(d, h)`. Four methods, all in the unit cube of the
//! morphology bounds:
//!
//! - **MTBO**: one GP over pairs `(d, h)` with the ICM kernel ([`crate::gp`]); each iteration
//!   evaluates the one pair of largest UCB `mu + lambda sigma`; the recommended design is
//!   `argmax_d mean_h mu(d, h)`.
//! - **BO**: one GP over `d` of `mean_h f(d, h)`; each query evaluates every shape. The paper
//!   minimises `-f` with LCB `mu_{-f} - lambda sigma`, which is UCB on `f`: the same rule here,
//!   with the authors' exploration weight, lambda = 200 (their `optimizer/bo.py`), at which the
//!   search is all but pure exploration. The recommendation is `argmax_d mu(d)`.
//! - **GA**: a population of [`OptConfig::population`] designs, each evaluated on every shape;
//!   the next generation keeps the best individual and fills up with children of two
//!   roulette-selected (fitness-proportional) parents by single-point crossover, each gene then
//!   redrawn uniformly with probability [`OptConfig::mutation_rate`]. One iteration is one
//!   generation. The recommendation is the best design evaluated so far.
//! - **Random** search: one uniform design per iteration, every shape; recommendation as GA.
//!
//! MTBO and BO never query a design within [`REPEAT_DISTANCE`] of one they observed (on the
//! same shape).
//!
//! Designs outside a task's validity rule are recorded with score 0 and no rollouts; they are
//! never recommended.
//!
//! **Convergence** (the paper's `N_roll`): a run has converged at the first iteration `k` from
//! which every later recommendation lies within [`CONVERGED_DISTANCE`] of the final one (RMS
//! distance per coordinate of the unit cube); `N_roll` is the rollouts used through iteration
//! `k`. See [`OptState::rollouts_to_convergence`].
//!
//! Every iteration depends only on the saved state and the seed, so a run saved after any
//! iteration and resumed is bit-identical to one that never stopped.

pub mod rollouts;
pub mod search;
pub mod synthetic;
#[cfg(test)]
mod tests;

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use shared::rng::Rng;

use crate::gp::{Gp, GpConfig, GpError, Hyper};
pub use search::SearchConfig;
use search::{maximise, random_point};
use shared::rng::derive_seed;

/// RMS distance per unit-cube coordinate below which MTBO and BO do not query a design again
/// (on the same shape, for MTBO).
pub const REPEAT_DISTANCE: f64 = 0.01;

/// BO's exploration weight, the authors' (`optimizer/bo.py`: GPyOpt's LCB with
/// `exploration_weight=200`).
pub const BO_LAMBDA: f64 = 200.0;

/// RMS distance per unit-cube coordinate within which recommendations count as converged.
pub const CONVERGED_DISTANCE: f64 = 0.05;

/// What one evaluation of a design on a shape measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The objective `f(d, h)`.
    pub score: f64,
    /// Success rate of the episodes.
    pub success: f64,
    /// Mean MEE along the episodes, J.
    pub mean_mee: f64,
    /// Episodes (rollouts) used.
    pub rollouts: u64,
}

/// What the optimisers search.
pub trait Objective: Sync {
    /// Design dimensions.
    fn dims(&self) -> usize;
    /// Object shapes (the tasks of MTBO).
    fn shapes(&self) -> usize;
    /// Whether the design (unit cube) satisfies the task's validity rule.
    fn valid(&self, design: &[f64]) -> bool;
    /// A valid design (unit cube), recommended while no valid design has been observed.
    fn fallback_design(&self) -> Vec<f64>;
    /// Evaluates a valid design (unit cube) on a shape; `seed` fixes every random draw.
    fn evaluate(&self, design: &[f64], shape: usize, seed: u64) -> Outcome;
}

/// Why a search could not be made or advanced.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// A setting of the search is out of its range.
    #[error("{field} {reason}")]
    Config {
        /// The setting, e.g. `population`.
        field: &'static str,
        /// What it must be.
        reason: String,
    },
    /// An objective with no dimension or no shape.
    #[error("an objective of {dims} dimensions and {shapes} shapes")]
    EmptyObjective {
        /// Its dimensions.
        dims: usize,
        /// Its shapes.
        shapes: usize,
    },
    /// The objective is not the one the search was made for.
    #[error(
        "the search is over {dims} dimensions and {shapes} shapes, the objective has {got_dims} and {got_shapes}"
    )]
    Objective {
        /// The search's dimensions.
        dims: usize,
        /// The search's shapes.
        shapes: usize,
        /// The objective's dimensions.
        got_dims: usize,
        /// The objective's shapes.
        got_shapes: usize,
    },
    /// A shard outside `0 <= I < N`.
    #[error("shard {i}/{n}: need 0 <= I < N")]
    Shard {
        /// I.
        i: usize,
        /// N.
        n: usize,
    },
    /// The evaluated queries handed back are not the ones the search asked for.
    #[error("iteration {index}: the queries given are not the {expected} the search asked for")]
    Queries {
        /// The iteration.
        index: usize,
        /// How many it asked for.
        expected: usize,
    },
    /// The Gaussian process could not be fitted.
    #[error("GP fit at iteration {index}: {source}")]
    Fit {
        /// The iteration.
        index: usize,
        /// Why.
        source: GpError,
    },
}

fn config(field: &'static str, reason: impl Into<String>) -> SearchError {
    SearchError::Config {
        field,
        reason: reason.into(),
    }
}

/// The search methods. On the command line: mtbo, bo, ga, random (any case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Multi-task BO over (design, shape).
    Mtbo,
    /// BO over the design, every shape per query.
    Bo,
    /// The genetic algorithm.
    Ga,
    /// Uniform random search.
    Random,
}

impl Method {
    /// Every method, in the order of the paper's table (random last).
    pub const ALL: [Method; 4] = [Method::Mtbo, Method::Bo, Method::Ga, Method::Random];

    /// The UCB `lambda` a new search of this method explores with: 1 for MTBO (and the methods
    /// without an acquisition), the authors' [`BO_LAMBDA`] for BO.
    pub fn ucb_lambda(self) -> f64 {
        match self {
            Method::Bo => BO_LAMBDA,
            Method::Mtbo | Method::Ga | Method::Random => 1.0,
        }
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Mtbo => "mtbo",
            Method::Bo => "bo",
            Method::Ga => "ga",
            Method::Random => "random",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that is not one of [`Method::ALL`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown method '{0}' (mtbo, bo, ga, random)")]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Method, UnknownMethod> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s.to_ascii_lowercase())
            .ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

/// How a search runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptConfig {
    /// The method.
    pub method: Method,
    /// Iterations (GA: generations).
    pub iterations: usize,
    /// Seed of everything random in the search and its rollouts.
    pub seed: u64,
    /// Random queries before the first GP fit (MTBO, BO).
    pub initial: usize,
    /// UCB's `lambda` (MTBO, BO).
    pub ucb_lambda: f64,
    /// GP fitting.
    pub gp: GpConfig,
    /// Acquisition and recommendation search.
    pub search: SearchConfig,
    /// GA population.
    pub population: usize,
    /// GA per-gene mutation probability.
    pub mutation_rate: f64,
}

impl OptConfig {
    /// The paper's settings for `method`, the authors' where it is silent (docs/tasks.md): one
    /// initial random point, UCB lambda 1 for MTBO and 200 for BO, ICM rank 1; GA population
    /// 4, mutation rate 0.1.
    pub fn new(method: Method, iterations: usize, seed: u64) -> OptConfig {
        OptConfig {
            method,
            iterations,
            seed,
            initial: 1,
            ucb_lambda: method.ucb_lambda(),
            gp: GpConfig::default(),
            search: SearchConfig::default(),
            population: 4,
            mutation_rate: 0.1,
        }
    }

    /// Checks the values that would make a search meaningless.
    pub fn check(&self) -> Result<(), SearchError> {
        if self.iterations == 0 {
            return Err(config("iterations", "must be at least 1"));
        }
        if self.initial == 0 {
            return Err(config("initial", "must be at least 1"));
        }
        if !(self.ucb_lambda.is_finite() && self.ucb_lambda >= 0.0) {
            return Err(config(
                "ucb_lambda",
                format!("{} must be finite and >= 0", self.ucb_lambda),
            ));
        }
        if self.population < 2 {
            return Err(config(
                "population",
                format!("{} must be at least 2", self.population),
            ));
        }
        if !(0.0..=1.0).contains(&self.mutation_rate) {
            return Err(config(
                "mutation_rate",
                format!("{} must be in [0, 1]", self.mutation_rate),
            ));
        }
        if self.gp.rank == 0 || self.gp.max_iterations == 0 || self.gp.restart_every == 0 {
            return Err(config(
                "gp.rank, gp.max_iterations and gp.restart_every",
                "must be at least 1",
            ));
        }
        if self.search.candidates == 0 {
            return Err(config("search.candidates", "must be at least 1"));
        }
        Ok(())
    }
}

/// A query to run: a design (unit cube) and a shape, or `None` for every shape.
pub type Pending = (Vec<f64>, Option<usize>);

/// A recommendation: the design (unit cube) and its value.
type Recommendation = (Vec<f64>, f64);

/// One evaluated query.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Query {
    /// The design, unit cube.
    pub design: Vec<f64>,
    /// The shape, or `None` for every shape (the outcome is then the mean over shapes).
    pub shape: Option<usize>,
    /// Whether the design is valid (an invalid one scores 0 without rollouts).
    pub valid: bool,
    /// What it measured.
    pub outcome: Outcome,
}

/// One iteration: its queries and the recommendation after it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// 0-based.
    pub index: usize,
    /// The queries of this iteration (one for MTBO, BO and random; the population for GA).
    pub queries: Vec<Query>,
    /// The recommended design after this iteration, unit cube.
    pub best_design: Vec<f64>,
    /// Its value: the surrogate's `mean_h mu` (MTBO, BO) or the observed mean score (GA, random).
    pub best_value: f64,
    /// Rollouts used so far, this iteration included.
    pub rollouts_total: u64,
}

/// A search's whole state: what it was asked, what it did, and what comes next.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptState {
    /// The configuration.
    pub config: OptConfig,
    /// Design dimensions and shapes of the objective it runs on.
    pub dims: usize,
    /// Shapes.
    pub shapes: usize,
    /// The iterations done.
    pub iterations: Vec<Iteration>,
    /// The queries of the next iteration (design, shape).
    pub pending: Vec<Pending>,
    /// The last GP hyperparameters (warm start of the next fit).
    pub hyper: Option<Hyper>,
}

impl OptState {
    /// A new search on an objective of `dims` dimensions and `shapes` shapes.
    pub fn new(config: OptConfig, dims: usize, shapes: usize) -> Result<OptState, SearchError> {
        config.check()?;
        if dims == 0 || shapes == 0 {
            return Err(SearchError::EmptyObjective { dims, shapes });
        }
        let mut rng = Rng::new(derive_seed(config.seed, 0, 0));
        let pending = initial_queries(&config, dims, shapes, &mut rng);
        Ok(OptState {
            config,
            dims,
            shapes,
            iterations: Vec::new(),
            pending,
            hyper: None,
        })
    }

    /// Whether every iteration is done.
    pub fn finished(&self) -> bool {
        self.iterations.len() >= self.config.iterations
    }

    /// Every query so far, in order.
    pub fn queries(&self) -> impl Iterator<Item = &Query> {
        self.iterations.iter().flat_map(|i| i.queries.iter())
    }

    /// Rollouts used so far.
    pub fn rollouts(&self) -> u64 {
        self.iterations.last().map_or(0, |i| i.rollouts_total)
    }

    /// The recommended design now.
    pub fn best(&self) -> Option<&Iteration> {
        self.iterations.last()
    }

    /// `N_roll` (see the module documentation): rollouts through the iteration from which the
    /// recommendation stays within [`CONVERGED_DISTANCE`] of the final one.
    pub fn rollouts_to_convergence(&self) -> Option<u64> {
        let last = self.iterations.last()?;
        let dims = self.dims as f64;
        let close = |it: &Iteration| {
            let d2: f64 = it
                .best_design
                .iter()
                .zip(&last.best_design)
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            (d2 / dims).sqrt() <= CONVERGED_DISTANCE
        };
        let k = self
            .iterations
            .iter()
            .rposition(|it| !close(it))
            .map_or(0, |i| i + 1);
        Some(self.iterations[k].rollouts_total)
    }

    /// Runs the next iteration on `objective`.
    pub fn step(&mut self, objective: &dyn Objective) -> Result<&Iteration, SearchError> {
        let queries = self.run_pending(objective, (0, 1))?;
        self.advance(objective, queries.into_iter().map(|(_, q)| q).collect())
    }

    fn check_objective(&self, objective: &dyn Objective) -> Result<(), SearchError> {
        if objective.dims() != self.dims || objective.shapes() != self.shapes {
            return Err(SearchError::Objective {
                dims: self.dims,
                shapes: self.shapes,
                got_dims: objective.dims(),
                got_shapes: objective.shapes(),
            });
        }
        Ok(())
    }

    /// Evaluates shard `i` of `n` of the next iteration's queries (those of index `i`, `i + n`,
    /// ...), each with the seed it has in an unsharded [`Self::step`]; returns them with their
    /// indices. The GA's population is what this splits across machines.
    pub fn run_pending(
        &self,
        objective: &dyn Objective,
        (i, n): (usize, usize),
    ) -> Result<Vec<(usize, Query)>, SearchError> {
        self.check_objective(objective)?;
        if n == 0 || i >= n {
            return Err(SearchError::Shard { i, n });
        }
        let index = self.iterations.len();
        Ok(self
            .pending
            .iter()
            .enumerate()
            .skip(i)
            .step_by(n)
            .map(|(q, (design, shape))| {
                let seed = derive_seed(self.config.seed, 1 + index as u64, q as u64);
                (q, run_query(objective, design, *shape, seed))
            })
            .collect())
    }

    /// Completes the next iteration from all its queries evaluated (in order, as
    /// [`Self::run_pending`] gives them): the recommendation and the queries that follow.
    pub fn advance(
        &mut self,
        objective: &dyn Objective,
        queries: Vec<Query>,
    ) -> Result<&Iteration, SearchError> {
        self.check_objective(objective)?;
        let index = self.iterations.len();
        let asked = self.pending.iter().map(|(d, h)| (d, *h));
        if queries.len() != self.pending.len()
            || !queries.iter().map(|q| (&q.design, q.shape)).eq(asked)
        {
            return Err(SearchError::Queries {
                index,
                expected: self.pending.len(),
            });
        }
        let rollouts_total =
            self.rollouts() + queries.iter().map(|q| q.outcome.rollouts).sum::<u64>();
        let mut rng = Rng::new(derive_seed(self.config.seed, 1 + index as u64, u64::MAX));
        let mut iteration = Iteration {
            index,
            queries,
            best_design: Vec::new(),
            best_value: f64::NEG_INFINITY,
            rollouts_total,
        };
        let (best, next) = match self.config.method {
            Method::Mtbo | Method::Bo => self.model_step(&iteration, objective, &mut rng)?,
            Method::Ga => {
                let best = self.best_observed(&iteration, objective);
                (best, self.next_generation(&iteration, &mut rng))
            }
            Method::Random => (
                self.best_observed(&iteration, objective),
                vec![(random_point(self.dims, &mut rng), None)],
            ),
        };
        (iteration.best_design, iteration.best_value) = best;
        self.pending = next;
        self.iterations.push(iteration);
        Ok(self.iterations.last().expect("just pushed"))
    }

    /// The best valid design observed so far (including `current`), by mean score.
    fn best_observed(&self, current: &Iteration, objective: &dyn Objective) -> Recommendation {
        self.queries()
            .chain(&current.queries)
            .filter(|q| q.valid)
            .fold(None::<Recommendation>, |best, q| match best {
                Some((_, v)) if v >= q.outcome.score => best,
                _ => Some((q.design.clone(), q.outcome.score)),
            })
            .unwrap_or_else(|| (objective.fallback_design(), 0.0))
    }

    /// MTBO and BO: fit the GP to everything observed, recommend, and choose the next query.
    fn model_step(
        &mut self,
        current: &Iteration,
        objective: &dyn Objective,
        rng: &mut Rng,
    ) -> Result<(Recommendation, Vec<Pending>), SearchError> {
        let all: Vec<&Query> = self.queries().chain(&current.queries).collect();
        let observed = all.len();
        if observed < self.config.initial {
            let best = self.best_observed(current, objective);
            let shapes = self.shapes;
            let q = match self.config.method {
                Method::Mtbo => (
                    random_point(self.dims, rng),
                    Some((rng.next_u64() % shapes as u64) as usize),
                ),
                _ => (random_point(self.dims, rng), None),
            };
            return Ok((best, vec![q]));
        }
        let multi = self.config.method == Method::Mtbo;
        let tasks = if multi { self.shapes } else { 1 };
        let x: Vec<Vec<f64>> = all.iter().map(|q| q.design.clone()).collect();
        let task: Vec<usize> = all.iter().map(|q| q.shape.unwrap_or(0)).collect();
        let y: Vec<f64> = all.iter().map(|q| q.outcome.score).collect();
        let fit_seed = derive_seed(self.config.seed, 1 + current.index as u64, u64::MAX - 1);
        let mut gp_config = self.config.gp.clone();
        if self.hyper.is_some() && !current.index.is_multiple_of(gp_config.restart_every.max(1)) {
            gp_config.restarts = 0;
        }
        let gp = Gp::fit(
            &x,
            &task,
            &y,
            tasks,
            &gp_config,
            self.hyper.as_ref(),
            fit_seed,
        )
        .map_err(|source| SearchError::Fit {
            index: current.index,
            source,
        })?;
        self.hyper = Some(gp.hyper().clone());
        let search = &self.config.search;
        // The recommendation: argmax over valid designs of the mean over shapes of mu.
        let mean_mu = |d: &[f64]| {
            if !objective.valid(d) {
                return f64::NEG_INFINITY;
            }
            gp.mean_over_tasks(d)
        };
        let best = maximise(
            mean_mu,
            self.dims,
            &x,
            search,
            &mut Rng::new(rng.next_u64()),
        );
        // The next query: the pair of largest UCB.
        // The next query: the pair of largest UCB, never (almost) a pair already observed: a
        // repeat adds little, and a model that trusts itself would repeat it forever.
        // One search per shape, in parallel, each from its own generator; the best is chosen in
        // shape order, so the answer does not depend on the number of threads.
        let lambda = self.config.ucb_lambda;
        let base = rng.next_u64();
        let per_shape: Vec<(Vec<f64>, f64)> = (0..tasks)
            .into_par_iter()
            .map(|h| {
                let seen: Vec<&[f64]> = x
                    .iter()
                    .zip(&task)
                    .filter(|(_, t)| **t == h)
                    .map(|(d, _)| d.as_slice())
                    .collect();
                let dims = self.dims as f64;
                let ucb = |d: &[f64]| {
                    let repeat = seen.iter().any(|s| {
                        let d2: f64 = s.iter().zip(d).map(|(a, b)| (a - b).powi(2)).sum();
                        (d2 / dims).sqrt() < REPEAT_DISTANCE
                    });
                    if repeat {
                        return f64::NEG_INFINITY;
                    }
                    let (m, v) = gp.predict_with(d, h, &mut Vec::new());
                    m + lambda * v.sqrt()
                };
                let mut shape_rng = Rng::new(derive_seed(base, 0, h as u64));
                maximise(ucb, self.dims, &x, search, &mut shape_rng)
            })
            .collect();
        let mut next: Option<(Vec<f64>, usize, f64)> = None;
        for (h, (d, v)) in per_shape.into_iter().enumerate() {
            if next.as_ref().is_none_or(|(_, _, b)| v > *b) {
                next = Some((d, h, v));
            }
        }
        let (d, h, _) = next.expect("at least one task");
        Ok((best, vec![(d, multi.then_some(h))]))
    }

    /// GA: the next generation from everything evaluated in the current one.
    fn next_generation(&self, current: &Iteration, rng: &mut Rng) -> Vec<Pending> {
        let pop = &current.queries;
        let fitness: Vec<f64> = pop.iter().map(|q| q.outcome.score).collect();
        let elite = (0..pop.len()).fold(0, |b, i| if fitness[i] > fitness[b] { i } else { b });
        // Roulette wheel on fitness shifted to be positive (the worst keeps a small share).
        let lo = fitness.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = fitness.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let floor = 1e-3 * (hi - lo).max(1e-9);
        let weights: Vec<f64> = fitness.iter().map(|f| f - lo + floor).collect();
        let total: f64 = weights.iter().sum();
        let select = |rng: &mut Rng| {
            let mut r = rng.unit() * total;
            for (i, w) in weights.iter().enumerate() {
                if r < *w {
                    return i;
                }
                r -= w;
            }
            weights.len() - 1
        };
        let mut next = vec![(pop[elite].design.clone(), None)];
        while next.len() < self.config.population {
            let (a, b) = (select(rng), select(rng));
            let cut = if self.dims > 1 {
                1 + (rng.next_u64() % (self.dims as u64 - 1)) as usize
            } else {
                0
            };
            let mut child: Vec<f64> = pop[a].design[..cut]
                .iter()
                .chain(&pop[b].design[cut..])
                .cloned()
                .collect();
            for g in child.iter_mut() {
                if rng.unit() < self.config.mutation_rate {
                    *g = rng.unit();
                }
            }
            next.push((child, None));
        }
        next
    }
}

/// The queries of the first iteration.
fn initial_queries(config: &OptConfig, dims: usize, shapes: usize, rng: &mut Rng) -> Vec<Pending> {
    match config.method {
        Method::Mtbo => vec![(
            random_point(dims, rng),
            Some((rng.next_u64() % shapes as u64) as usize),
        )],
        Method::Bo | Method::Random => vec![(random_point(dims, rng), None)],
        Method::Ga => (0..config.population)
            .map(|_| (random_point(dims, rng), None))
            .collect(),
    }
}

/// Evaluates one query: one shape, or every shape averaged (each from its own seed).
fn run_query(objective: &dyn Objective, design: &[f64], shape: Option<usize>, seed: u64) -> Query {
    if !objective.valid(design) {
        return Query {
            design: design.to_vec(),
            shape,
            valid: false,
            outcome: Outcome {
                score: 0.0,
                success: 0.0,
                mean_mee: 0.0,
                rollouts: 0,
            },
        };
    }
    let outcome = match shape {
        Some(h) => objective.evaluate(design, h, seed),
        None => {
            let n = objective.shapes();
            let all: Vec<Outcome> = (0..n)
                .map(|h| objective.evaluate(design, h, derive_seed(seed, 0, h as u64)))
                .collect();
            let mean = |f: fn(&Outcome) -> f64| all.iter().map(f).sum::<f64>() / n as f64;
            Outcome {
                score: mean(|o| o.score),
                success: mean(|o| o.success),
                mean_mee: mean(|o| o.mean_mee),
                rollouts: all.iter().map(|o| o.rollouts).sum(),
            }
        }
    };
    Query {
        design: design.to_vec(),
        shape,
        valid: true,
        outcome,
    }
}
