//! The lattice solver: exact on its lattice, converging as the lattice is refined.
//!
//! Nodes are a square lattice over the problem's (u, v) box times `angles` steps per symmetry
//! period (one layer for a disk); each node links to its 8 (planar) or 26 neighbours, the angle
//! wrapping around. Gravity's angle layers are laid from the tool frame (turning is free, and
//! an exit often needs the object square to the tool's walls and goal lines: angle 0 is a
//! layer); friction's from the start's angle (a turn costs work, and a straight slide out
//! keeps the start's angle). A link is used only when the clearances of its ends certify it
//! (see [`super`]). The start is its own node, linked to the corners of its cell in the angle
//! layer nearest its angle; when those links turn the object (by up to half a step), they are
//! traced (sphere tracing, as Theta*'s shortcuts) where their ends alone do not certify them.
//! Gravity runs a minimax Dijkstra (a path's cost is its highest potential); friction runs
//! Theta*, Dijkstra whose links may shortcut to a node's grandparent along a traced straight
//! line, so that paths are not bent to the lattice's eight directions. A path ends where its
//! last link enters the goal. Clearance is computed lazily, only at nodes the search reaches.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{Energy, Key, Problem, Solution};

/// Lattice resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridConfig {
    /// Cells along the longer side of the (u, v) box.
    pub cells: usize,
    /// Angle steps per symmetry period (ignored for a disk).
    pub angles: usize,
}

impl Default for GridConfig {
    /// 240 cells, 16 angles: within 2 % of the analytic cases (`mee::tests`).
    fn default() -> Self {
        GridConfig {
            cells: 240,
            angles: 16,
        }
    }
}

const NONE: u32 = u32::MAX;

struct Lattice<'a> {
    p: &'a Problem,
    n: [usize; 3],
    h: f64,
    lo: [f64; 2],
    /// The angle of layer 0. Gravity: the start's angle less its remainder in the symmetry
    /// period, a pose of angle 0, so the layers' angles lie within a period of the start's.
    /// Friction: the start's angle.
    angle_base: f64,
    angle_step: f64,
    /// The angle layer nearest the start's angle, whose cell corners the start links to.
    start_layer: usize,
    tolerance: f64,
    /// Sphere tracing gives up below this much travel (see [`Problem::segment_free`]).
    min_step: f64,
    clearance: Vec<f32>,
    checks: usize,
}

impl Lattice<'_> {
    fn count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Node `id`'s configuration; the start is the extra id `count()`.
    fn config(&self, id: usize) -> [f64; 3] {
        if id == self.count() {
            return self.p.start;
        }
        let (i, j, k) = (
            id % self.n[0],
            (id / self.n[0]) % self.n[1],
            id / (self.n[0] * self.n[1]),
        );
        [
            self.lo[0] + i as f64 * self.h,
            self.lo[1] + j as f64 * self.h,
            self.angle_base + k as f64 * self.angle_step,
        ]
    }

    fn clearance(&mut self, id: usize) -> f64 {
        let c = self.clearance[id];
        if !c.is_nan() {
            return c as f64;
        }
        self.checks += 1;
        let c = self.p.clearance(self.config(id), self.tolerance);
        self.clearance[id] = c as f32;
        c
    }

    /// The neighbours of `id` (the start's: its cell's corners in the layer nearest its angle).
    fn neighbours(&self, id: usize, out: &mut Vec<usize>) {
        out.clear();
        let [nu, nv, na] = self.n;
        if id == self.count() {
            let fi = ((self.p.start[0] - self.lo[0]) / self.h).floor() as i64;
            let fj = ((self.p.start[1] - self.lo[1]) / self.h).floor() as i64;
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (i, j) = (fi + di, fj + dj);
                if (0..nu as i64).contains(&i) && (0..nv as i64).contains(&j) {
                    out.push(i as usize + nu * (j as usize + nv * self.start_layer));
                }
            }
            return;
        }
        let (i, j, k) = (id % nu, (id / nu) % nv, id / (nu * nv));
        let dks: &[i64] = if na == 1 { &[0] } else { &[-1, 0, 1] };
        for &dk in dks {
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    if di == 0 && dj == 0 && dk == 0 {
                        continue;
                    }
                    let (ni, nj) = (i as i64 + di, j as i64 + dj);
                    if !(0..nu as i64).contains(&ni) || !(0..nv as i64).contains(&nj) {
                        continue;
                    }
                    let nk = (k as i64 + dk).rem_euclid(na as i64) as usize;
                    out.push(ni as usize + nu * (nj as usize + nv * nk));
                }
            }
        }
    }

    /// Whether `a` and `b` are lattice neighbours (so their link was certified when it was used).
    fn is_neighbour(&self, a: usize, b: usize) -> bool {
        let count = self.count();
        if a == count || b == count {
            // The start's links are to its cell's corners.
            let mut next = Vec::with_capacity(4);
            self.neighbours(count, &mut next);
            return next.contains(&(a.min(b)));
        }
        let [nu, nv, na] = self.n;
        let at = |id: usize| (id % nu, (id / nu) % nv, id / (nu * nv));
        let ((ai, aj, ak), (bi, bj, bk)) = (at(a), at(b));
        let dk = (ak as i64 - bk as i64).rem_euclid(na as i64);
        ai.abs_diff(bi) <= 1 && aj.abs_diff(bj) <= 1 && (dk <= 1 || dk == na as i64 - 1)
    }

    /// Whether the link `a` - `b` is certified free: by its ends' clearances, or, for the
    /// start's links (which may also turn the object onto a layer), by tracing it.
    fn link(&mut self, a: usize, b: usize) -> bool {
        let (ca, cb) = (self.clearance(a), self.clearance(b));
        if ca <= 0.0 || cb <= 0.0 {
            return false;
        }
        let (qa, qb) = (self.config(a), self.config(b));
        if ca + cb >= self.p.travel(qa, qb) {
            return true;
        }
        let start = self.count();
        if a != start && b != start {
            return false;
        }
        let mut checks = 0;
        let free = self
            .p
            .segment_free(qa, qb, self.tolerance, self.min_step, &mut checks);
        self.checks += checks;
        free
    }
}

/// Solves `problem` on the lattice of `config`.
pub fn solve_grid(problem: &Problem, config: &GridConfig) -> Solution {
    let cells = config.cells.max(4);
    let [bu, bv] = problem.bounds;
    let h = (bu[1] - bu[0]).max(bv[1] - bv[0]) / cells as f64;
    let nu = ((bu[1] - bu[0]) / h).ceil() as usize + 1;
    let nv = ((bv[1] - bv[0]) / h).ceil() as usize + 1;
    let gravity = matches!(problem.energy, Energy::Gravity { .. });
    let (na, angle_base, angle_step, start_layer) = match problem.period {
        None => (1, problem.start[2], 0.0, 0),
        Some(period) => {
            let na = config.angles.max(1);
            let step = period / na as f64;
            if gravity {
                // Turning is free: the layers hold the object square to the tool frame.
                let within = problem.start[2].rem_euclid(period);
                let nearest = (within / step).round() as usize % na;
                (na, problem.start[2] - within, step, nearest)
            } else {
                // A turn costs work: the layers hold the start's own angle, which a straight
                // slide out keeps.
                (na, problem.start[2], step, 0)
            }
        }
    };
    // A squeezed start may move two cells: to its cell's corners and one step on.
    let tolerance = problem.tolerance_for_start(2.0 * h + problem.tolerance);
    let mut lat = Lattice {
        p: problem,
        n: [nu, nv, na],
        h,
        lo: [bu[0], bv[0]],
        angle_base,
        angle_step,
        start_layer,
        tolerance,
        min_step: 0.125 * h,
        clearance: vec![f32::NAN; nu * nv * na + 1],
        checks: 0,
    };
    let start = lat.count();
    let done = |lat: &Lattice<'_>, energy: Option<f64>, path: Vec<[f64; 3]>| Solution {
        energy,
        path,
        checks: lat.checks,
        tolerance,
    };
    if problem.in_goal(problem.start) {
        return done(&lat, Some(0.0), vec![problem.start]);
    }
    if lat.clearance(start) <= 0.0 {
        return done(&lat, None, vec![]);
    }
    let u0 = problem.potential(problem.start);
    let mut cost = vec![f64::INFINITY; start + 1];
    let mut parent = vec![NONE; start + 1];
    let mut closed = vec![false; start + 1];
    let mut heap = BinaryHeap::new();
    cost[start] = if gravity { u0 } else { 0.0 };
    heap.push(Reverse((Key(cost[start]), start as u32)));
    let mut next = Vec::with_capacity(26);
    let min_step = lat.min_step;
    // Friction searches are A*: the heap is ordered by cost plus a lower bound of the rest.
    let key = |cost: f64, q: [f64; 3]| {
        if gravity {
            cost
        } else {
            cost + problem.work_bound_to_goal(q)
        }
    };
    while let Some(Reverse((Key(f), id))) = heap.pop() {
        let id = id as usize;
        let q = lat.config(id);
        if closed[id] || f > key(cost[id], q) {
            continue;
        }
        let c = cost[id];
        // Lazy Theta*: a node reached through its grandparent has its straight line checked
        // only now; if it is blocked, the node takes its best closed lattice neighbour instead
        // (it is queued again when that costs more).
        if !gravity && parent[id] != NONE && !lat.is_neighbour(parent[id] as usize, id) {
            let g = parent[id] as usize;
            let mut checks = 0;
            let free = problem.segment_free(lat.config(g), q, tolerance, min_step, &mut checks);
            lat.checks += checks;
            if !free {
                lat.neighbours(id, &mut next);
                let mut best = (NONE, f64::INFINITY);
                for &nb in &next {
                    if closed[nb] && lat.link(nb, id) {
                        let through = problem.extend(cost[nb], lat.config(nb), q);
                        if through < best.1 {
                            best = (nb as u32, through);
                        }
                    }
                }
                parent[id] = best.0;
                cost[id] = best.1;
                if best.0 == NONE {
                    continue;
                }
                if best.1 > c {
                    heap.push(Reverse((Key(key(best.1, q)), id as u32)));
                    continue;
                }
            }
        }
        closed[id] = true;
        let c = cost[id];
        if id != start && problem.in_goal(q) {
            let mut path = vec![];
            let mut at = id;
            while at != NONE as usize {
                path.push(lat.config(at));
                at = parent[at] as usize;
            }
            path.reverse();
            // The last link ends where it enters the goal (its start is not in the goal: it
            // was expanded before).
            let before = parent[id] as usize;
            let entry = problem.goal_entry(lat.config(before), q);
            let c = problem.extend(cost[before], lat.config(before), entry);
            *path
                .last_mut()
                .expect("a path to the goal has the start and the goal") = entry;
            let energy = if gravity { (c - u0).max(0.0) } else { c };
            return done(&lat, Some(energy), path);
        }
        lat.neighbours(id, &mut next);
        for &nb in &next {
            if closed[nb] || !lat.link(id, nb) {
                continue;
            }
            let qn = lat.config(nb);
            let (via, through) = match parent[id] {
                // Friction: straight from the grandparent, checked when `nb` is expanded.
                g if !gravity && g != NONE => {
                    let g = g as usize;
                    (g, problem.extend(cost[g], lat.config(g), qn))
                }
                _ => (id, problem.extend(c, q, qn)),
            };
            if through < cost[nb] {
                cost[nb] = through;
                parent[nb] = via as u32;
                heap.push(Reverse((Key(key(through, qn)), nb as u32)));
            }
        }
    }
    done(&lat, None, vec![])
}
