//! The sampling planner: an anytime, batch-informed roadmap in the spirit of BIT*.
//!
//! Batches of seeded uniform samples over the configuration box are added to a roadmap whose
//! vertices link to their `k = 2 e log n` nearest neighbours (PRM*'s rate). Links are checked
//! lazily, only when the search relaxes them (certified by clearances, else traced). After every
//! batch a minimax (gravity) or shortest-path (friction) Dijkstra from the start gives the best
//! escape so far, and later samples are drawn only where they could still improve it (the
//! informed set: potential below the best escape, or work from the start below it). Deterministic
//! given the seed.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use shared::rng::Rng;

use super::{Energy, Key, Problem, Solution};

/// The planner's budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplingConfig {
    /// Free samples in all.
    pub samples: usize,
    /// Samples per batch (the search runs after each).
    pub batch: usize,
    /// Seed of the samples.
    pub seed: u64,
}

impl Default for SamplingConfig {
    /// 3,000 samples in batches of 300: within 5 % of the analytic cases (`mee::tests`).
    fn default() -> Self {
        SamplingConfig {
            samples: 3000,
            batch: 300,
            seed: 0,
        }
    }
}

struct Roadmap<'a> {
    p: &'a Problem,
    tolerance: f64,
    nodes: Vec<[f64; 3]>,
    clearance: Vec<f64>,
    goal: Vec<bool>,
    links: Vec<Vec<u32>>,
    checked: HashMap<(u32, u32), bool>,
    checks: usize,
}

impl Roadmap<'_> {
    fn add(&mut self, q: [f64; 3], c: f64) {
        let id = self.nodes.len() as u32;
        let n = self.nodes.len() + 1;
        let k = ((2.0 * std::f64::consts::E * (n as f64).ln()).ceil() as usize).max(4);
        let mut near: Vec<(f64, u32)> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, o)| (self.p.travel(*o, q), i as u32))
            .collect();
        if near.len() > k {
            near.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            near.truncate(k);
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut mine = Vec::with_capacity(near.len());
        for (_, other) in near {
            mine.push(other);
            self.links[other as usize].push(id);
        }
        self.goal.push(self.p.in_goal(q));
        self.nodes.push(q);
        self.clearance.push(c);
        self.links.push(mine);
    }

    fn link_free(&mut self, a: u32, b: u32) -> bool {
        let key = (a.min(b), a.max(b));
        if let Some(ok) = self.checked.get(&key) {
            return *ok;
        }
        let (qa, qb) = (self.nodes[a as usize], self.nodes[b as usize]);
        let travel = self.p.travel(qa, qb);
        let ok = self.clearance[a as usize] + self.clearance[b as usize] >= travel || {
            let mut checks = 0;
            let ok = self
                .p
                .segment_free(qa, qb, self.tolerance, 1e-3 * self.p.reach, &mut checks);
            self.checks += checks;
            ok
        };
        self.checked.insert(key, ok);
        ok
    }

    /// The best escape over the roadmap: (energy, path).
    fn search(&mut self) -> Option<(f64, Vec<[f64; 3]>)> {
        let gravity = matches!(self.p.energy, Energy::Gravity { .. });
        let u0 = self.p.potential(self.p.start);
        let n = self.nodes.len();
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let mut closed = vec![false; n];
        let mut heap = BinaryHeap::new();
        cost[0] = if gravity { u0 } else { 0.0 };
        heap.push(Reverse((Key(cost[0]), 0u32)));
        while let Some(Reverse((Key(c), id))) = heap.pop() {
            let i = id as usize;
            if closed[i] || c > cost[i] {
                continue;
            }
            closed[i] = true;
            if self.goal[i] {
                let mut path = vec![];
                let mut at = id;
                while at != u32::MAX {
                    path.push(self.nodes[at as usize]);
                    at = parent[at as usize];
                }
                path.reverse();
                // The last link ends where it enters the goal (the start is not in the goal:
                // the solver returns before the search when it is).
                let before = parent[i] as usize;
                let (a, b) = (self.nodes[before], self.nodes[i]);
                let entry = self.p.goal_entry(a, b);
                let c = self.p.extend(cost[before], a, entry);
                *path
                    .last_mut()
                    .expect("a path to the goal has the start and the goal") = entry;
                return Some((if gravity { (c - u0).max(0.0) } else { c }, path));
            }
            for li in 0..self.links[i].len() {
                let nb = self.links[i][li];
                let j = nb as usize;
                if closed[j] {
                    continue;
                }
                let through = self.p.extend(c, self.nodes[i], self.nodes[j]);
                if through < cost[j] && self.link_free(id, nb) {
                    cost[j] = through;
                    parent[j] = id;
                    heap.push(Reverse((Key(through), nb)));
                }
            }
        }
        None
    }
}

/// Solves `problem` with the sampling planner.
pub fn solve_sampling(problem: &Problem, config: &SamplingConfig) -> Solution {
    let tolerance = problem.tolerance_for_start(problem.tolerance);
    let mut map = Roadmap {
        p: problem,
        tolerance,
        nodes: vec![],
        clearance: vec![],
        goal: vec![],
        links: vec![],
        checked: HashMap::new(),
        checks: 1,
    };
    let c0 = problem.clearance(problem.start, tolerance);
    let done = |map: &Roadmap<'_>, energy, path| Solution {
        energy,
        path,
        checks: map.checks,
        tolerance,
    };
    if problem.in_goal(problem.start) {
        return done(&map, Some(0.0), vec![problem.start]);
    }
    if c0 <= 0.0 {
        return done(&map, None, vec![]);
    }
    map.add(problem.start, c0);
    if let super::Goal::Near { at, .. } = problem.goal {
        let q = [at[0], at[1], problem.start[2]];
        let c = problem.clearance(q, tolerance);
        map.checks += 1;
        if c > 0.0 {
            map.add(q, c);
        }
    }
    let mut rng = Rng::new(config.seed);
    let [bu, bv] = problem.bounds;
    let u0 = problem.potential(problem.start);
    let mut best: Option<(f64, Vec<[f64; 3]>)> = None;
    let batch = config.batch.max(1);
    let mut free = 0usize;
    while free < config.samples {
        let target = (free + batch).min(config.samples);
        let mut attempts = 0usize;
        while free < target && attempts < 50 * batch {
            attempts += 1;
            let q = [
                rng.uniform(bu[0], bu[1]),
                rng.uniform(bv[0], bv[1]),
                match problem.period {
                    None => problem.start[2],
                    Some(p) => problem.start[2] + rng.uniform(0.0, p),
                },
            ];
            if let Some((e, _)) = &best {
                let bound = match problem.energy {
                    Energy::Gravity { .. } => problem.potential(q) - u0,
                    Energy::Friction { .. } => problem.work(problem.start, q),
                };
                if bound >= *e {
                    continue;
                }
            }
            map.checks += 1;
            let c = problem.clearance(q, tolerance);
            if c <= 0.0 {
                continue;
            }
            free += 1;
            map.add(q, c);
        }
        if let Some(found) = map.search()
            && best.as_ref().is_none_or(|(e, _)| found.0 < *e)
        {
            best = Some(found);
        }
        if attempts >= 50 * batch {
            break;
        }
    }
    match best {
        Some((e, path)) => done(&map, Some(e), path),
        None => done(&map, None, vec![]),
    }
}
