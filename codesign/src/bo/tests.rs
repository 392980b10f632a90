use rayon::prelude::*;

use super::synthetic::ShiftedBranin;
use super::*;

/// Evaluations until the recommendation's true value is within 1 % of the objective's range
/// below the optimum (`None` if never within `iterations`).
fn evaluations_to_one_percent(method: Method, iterations: usize, seed: u64) -> Option<u64> {
    let objective = ShiftedBranin { tasks: 4 };
    let (best, worst) = objective.extremes();
    let tolerance = 0.01 * (best - worst);
    let mut state = OptState::new(OptConfig::new(method, iterations, seed), 2, 4).unwrap();
    while !state.finished() {
        let it = state.step(&objective).unwrap();
        if best - objective.mean_value(&it.best_design) <= tolerance {
            return Some(it.rollouts_total);
        }
    }
    None
}

#[test]
fn mtbo_needs_fewer_evaluations_than_bo_and_ga_on_correlated_tasks() {
    // Budgets in evaluations: MTBO 100 (one per iteration), BO 200 (four), GA 640 (sixteen); a
    // run that never gets within 1 % counts as its whole budget.
    let budgets = [(Method::Mtbo, 100), (Method::Bo, 50), (Method::Ga, 40)];
    let means: Vec<(Method, f64, usize)> = budgets
        .iter()
        .map(|&(method, iterations)| {
            let runs: Vec<Option<u64>> = (0..10u64)
                .into_par_iter()
                .map(|seed| evaluations_to_one_percent(method, iterations, seed))
                .collect();
            let per_iteration = if method == Method::Ga {
                16
            } else if method == Method::Mtbo {
                1
            } else {
                4
            };
            let cap = (iterations * per_iteration) as u64;
            let failed = runs.iter().filter(|r| r.is_none()).count();
            let mean = runs.iter().map(|r| r.unwrap_or(cap) as f64).sum::<f64>() / 10.0;
            (method, mean, failed)
        })
        .collect();
    let (mtbo, bo, ga) = (means[0].1, means[1].1, means[2].1);
    eprintln!("mean evaluations to 1 % (method, mean, runs that never got there): {means:?}");
    assert!(
        mtbo < bo && mtbo < ga,
        "mean evaluations to 1 % (method, mean, runs that never got there): {means:?}"
    );
    assert_eq!(means[0].2, 0, "every MTBO run gets within 1 %: {means:?}");
}

#[test]
fn a_resumed_search_equals_one_that_never_stopped() {
    let objective = ShiftedBranin { tasks: 3 };
    for method in Method::ALL {
        let mut straight = OptState::new(OptConfig::new(method, 6, 9), 2, 3).unwrap();
        while !straight.finished() {
            straight.step(&objective).unwrap();
        }
        let mut first = OptState::new(OptConfig::new(method, 6, 9), 2, 3).unwrap();
        for _ in 0..3 {
            first.step(&objective).unwrap();
        }
        let saved = serde_json::to_string(&first).unwrap();
        let mut resumed: OptState = serde_json::from_str(&saved).unwrap();
        while !resumed.finished() {
            resumed.step(&objective).unwrap();
        }
        assert_eq!(
            serde_json::to_string(&resumed).unwrap(),
            serde_json::to_string(&straight).unwrap(),
            "{method}"
        );
    }
}

/// Branin tasks where designs with `u0 > 0.6` break the validity rule.
struct Constrained(ShiftedBranin);

impl Objective for Constrained {
    fn dims(&self) -> usize {
        2
    }
    fn shapes(&self) -> usize {
        self.0.tasks
    }
    fn valid(&self, design: &[f64]) -> bool {
        design[0] <= 0.6
    }
    fn fallback_design(&self) -> Vec<f64> {
        self.0.fallback_design()
    }
    fn evaluate(&self, design: &[f64], shape: usize, seed: u64) -> Outcome {
        self.0.evaluate(design, shape, seed)
    }
}

#[test]
fn invalid_designs_score_zero_without_rollouts_and_are_never_recommended() {
    let objective = Constrained(ShiftedBranin { tasks: 2 });
    for method in Method::ALL {
        let mut state = OptState::new(OptConfig::new(method, 15, 3), 2, 2).unwrap();
        while !state.finished() {
            let it = state.step(&objective).unwrap();
            assert!(
                it.best_design[0] <= 0.6,
                "{method}: recommended {:?}",
                it.best_design
            );
        }
        for q in state.queries() {
            assert_eq!(q.valid, q.design[0] <= 0.6);
            if !q.valid {
                assert_eq!((q.outcome.score, q.outcome.rollouts), (0.0, 0), "{method}");
            }
        }
        let rollouts: u64 = state.queries().map(|q| q.outcome.rollouts).sum();
        assert_eq!(rollouts, state.rollouts());
    }
}

#[test]
fn ga_keeps_its_best_and_its_population_size() {
    let objective = ShiftedBranin { tasks: 2 };
    let mut state = OptState::new(OptConfig::new(Method::Ga, 8, 1), 2, 2).unwrap();
    let mut best = f64::NEG_INFINITY;
    while !state.finished() {
        let it = state.step(&objective).unwrap().clone();
        assert_eq!(it.queries.len(), 4);
        assert!(it.best_value >= best);
        best = it.best_value;
        let top = it
            .queries
            .iter()
            .map(|q| q.outcome.score)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(state.pending.iter().any(|(d, _)| {
            it.queries
                .iter()
                .any(|q| q.outcome.score == top && &q.design == d)
        }));
    }
}

#[test]
fn convergence_is_the_first_iteration_after_which_the_recommendation_stays() {
    let mut state = OptState::new(OptConfig::new(Method::Random, 1, 0), 1, 1).unwrap();
    let it = |index: usize, x: f64, total: u64| Iteration {
        index,
        queries: Vec::new(),
        best_design: vec![x],
        best_value: 0.0,
        rollouts_total: total,
    };
    state.iterations = vec![
        it(0, 0.1, 10),
        it(1, 0.9, 20),
        it(2, 0.52, 30),
        it(3, 0.5, 40),
    ];
    assert_eq!(state.rollouts_to_convergence(), Some(30));
    state.iterations = vec![it(0, 0.5, 10), it(1, 0.5, 20)];
    assert_eq!(state.rollouts_to_convergence(), Some(10));
}

#[test]
fn malformed_configurations_are_refused() {
    let mut c = OptConfig::new(Method::Ga, 5, 0);
    c.population = 1;
    let e = OptState::new(c, 2, 2).unwrap_err();
    assert!(
        matches!(
            e,
            SearchError::Config {
                field: "population",
                ..
            }
        ),
        "{e}"
    );
    let c = OptConfig::new(Method::Mtbo, 0, 0);
    let e = OptState::new(c, 2, 2).unwrap_err();
    assert!(
        matches!(
            e,
            SearchError::Config {
                field: "iterations",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.to_string(), "iterations must be at least 1");
    assert_eq!("MTBO".parse::<Method>(), Ok(Method::Mtbo));
    assert!("bayes".parse::<Method>().is_err());
}

#[test]
fn searches_do_not_depend_on_the_number_of_threads() {
    let objective = ShiftedBranin { tasks: 3 };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut config = OptConfig::new(Method::Mtbo, 12, 2);
            config.gp.restart_every = 4;
            let mut state = OptState::new(config, 2, 3).unwrap();
            while !state.finished() {
                state.step(&objective).unwrap();
            }
            serde_json::to_string(&state).unwrap()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn each_method_weighs_the_caging_score_as_the_authors_do() {
    use super::rollouts::caging_weight;
    use shared::task::TaskId;
    assert_eq!(caging_weight(TaskId::PandaUPush, Method::Mtbo, true), 0.15);
    for method in [Method::Bo, Method::Ga] {
        assert_eq!(caging_weight(TaskId::PandaUPush, method, true), 0.3);
        assert_eq!(caging_weight(TaskId::Catch, method, true), 0.1);
        assert_eq!(caging_weight(TaskId::PandaUPush, method, false), 0.0);
    }
    assert_eq!(OptConfig::new(Method::Bo, 1, 0).ucb_lambda, BO_LAMBDA);
    assert_eq!(OptConfig::new(Method::Mtbo, 1, 0).ucb_lambda, 1.0);
}
