//! The reference Minimum Escape Energy: a search for the object's cheapest escape path in its
//! configuration space `(u, v, angle)` (the tool frame's plane; Scoop: the gripper's plane),
//! with collisions checked by parry against the simulator's own tool geometry
//! ([`firmware_sim::scene::geometry::CageGeometry`]). `shared::mee`'s closed forms are
//! validated against it.
//!
//! - Gravity (Catch, Scoop): the escape energy of a path is its highest potential above the
//!   start's, `m g (max height - start height)`; MEE is the least of that over paths to the goal
//!   (a minimax path).
//! - Friction (VPush, Panda-UPush): the energy is the sliding work `mu m g (|d(u, v)| + lever
//!   |d angle|)` summed along the path (the rotation term is the work of turning the footprint
//!   about its centre under uniform pressure; translating and turning at once is charged as
//!   both, an upper bound); MEE is the least over paths.
//!
//! The goal is the object wholly outside the tool's region (the polygon `shared::mee` uses to
//! say "inside"), or near a given point. A configuration is free when the object's distance to
//! the tool, plus a contact tolerance, is positive; a straight move between two configurations
//! is certified collision-free when their clearances add up to at least the largest distance
//! any point of the object travels on it. Both solvers are deterministic given their inputs (and
//! seed).

mod grid;
mod problems;
mod sampling;
#[cfg(test)]
mod tests;
pub mod validate;

pub use grid::{GridConfig, solve_grid};
pub use problems::{UCAGE_ANALYTIC, from_state, u_cage_benchmark};
pub use sampling::{SamplingConfig, solve_sampling};

use firmware_sim::scene::geometry::CageGeometry;
use parry3d::math::Pose;
use parry3d::query;
use parry3d::shape::{Compound, SharedShape};
use shared::planar::Placed;
use shared::task::ShapeKind;

/// What an escape costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Energy {
    /// Gravity: `weight` (m g, N) times the rise along the unit `up` of the (u, v) plane.
    Gravity {
        /// m g.
        weight: f64,
        /// Up in the (u, v) plane, unit.
        up: [f64; 2],
    },
    /// Friction: `force` (mu m g, N) times the distance slid, plus `lever` times the angle turned.
    Friction {
        /// mu m g.
        force: f64,
        /// Mean distance of the footprint from its centre, m (work per radian / force).
        lever: f64,
    },
}

/// Where an escape ends.
#[derive(Clone, Debug, PartialEq)]
pub enum Goal {
    /// The object wholly outside this polygon (the tool's region) in the (u, v) plane.
    Outside(Vec<[f64; 2]>),
    /// The object's centre within `radius` of `at`.
    Near {
        /// The goal point.
        at: [f64; 2],
        /// Its radius.
        radius: f64,
    },
}

/// One escape problem.
pub struct Problem {
    cage: CageGeometry,
    tool: SharedShape,
    kind: ShapeKind,
    /// The object's start `[u, v, angle]`.
    pub start: [f64; 3],
    /// The energy.
    pub energy: Energy,
    /// The goal.
    pub goal: Goal,
    /// The (u, v) box searched: `[[u_lo, u_hi], [v_lo, v_hi]]`.
    pub bounds: [[f64; 2]; 2],
    /// The object's symmetry period in angle (None: it looks the same at every angle, a disk).
    pub period: Option<f64>,
    /// The farthest point of the object from its centre, m: how far a point moves per radian.
    pub reach: f64,
    /// Contact tolerance: an overlap this deep still counts as free (resting contact).
    pub tolerance: f64,
}

/// A solver's answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The MEE, J (0: not caged). `None`: no escape was found (inside the search box, the
    /// object is caged completely, or the budget ran out before a first path).
    pub energy: Option<f64>,
    /// The escape path found, start first, as `[u, v, angle]`.
    pub path: Vec<[f64; 3]>,
    /// Configurations whose clearance was computed.
    pub checks: usize,
    /// The contact tolerance used (raised to the start's own overlap when that was deeper).
    pub tolerance: f64,
}

/// Why a problem cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum MeeError {
    /// The scene could not be built.
    #[error(transparent)]
    Scene(#[from] firmware_sim::SceneError),
    /// A value is not finite or out of range.
    #[error("{0}")]
    Invalid(String),
}

impl Problem {
    /// A problem over `cage`, searching the box around the tool (and start and goal) with a
    /// margin of two object reaches; `kind`, the object's shape, gives its reach, its symmetry
    /// and the outline the goal test reads.
    pub fn new(
        cage: CageGeometry,
        start: [f64; 3],
        energy: Energy,
        goal: Goal,
        kind: ShapeKind,
    ) -> Result<Problem, MeeError> {
        if start.iter().any(|v| !v.is_finite()) {
            return Err(MeeError::Invalid(format!(
                "the object's start {start:?} is not finite"
            )));
        }
        let tool = SharedShape::new(Compound::new(cage.tool.clone()));
        let reach = kind.bounding_radius();
        let aabb = tool.compute_aabb(&Pose::IDENTITY);
        let (lo, hi) = (aabb.mins, aabb.maxs);
        // The planes are axis-aligned: the box's corners give the (u, v) extent.
        let (a, b) = (plane_coords(&cage, lo), plane_coords(&cage, hi));
        let mut bounds = [
            [a[0].min(b[0]), a[0].max(b[0])],
            [a[1].min(b[1]), a[1].max(b[1])],
        ];
        let mut include = |p: [f64; 2]| {
            for k in 0..2 {
                bounds[k][0] = bounds[k][0].min(p[k]);
                bounds[k][1] = bounds[k][1].max(p[k]);
            }
        };
        include([start[0], start[1]]);
        if let Goal::Near { at, .. } = &goal {
            include(*at);
        }
        for b in &mut bounds {
            b[0] -= 2.0 * reach;
            b[1] += 2.0 * reach;
        }
        if let Goal::Outside(poly) = &goal
            && poly.len() < 3
        {
            return Err(MeeError::Invalid(
                "the goal region needs at least 3 vertices".into(),
            ));
        }
        Ok(Problem {
            cage,
            tool,
            kind,
            start,
            energy,
            goal,
            bounds,
            period: symmetry_period(kind),
            reach,
            tolerance: shared::mee::CONTACT_TOLERANCE * reach,
        })
    }

    /// The tool's cuboid parts as closed outlines in the (u, v) plane (for pictures).
    pub fn tool_outlines(&self) -> Vec<Vec<[f64; 2]>> {
        let mut out = vec![];
        for (pose, shape) in &self.cage.tool {
            let Some(c) = shape.as_cuboid() else {
                continue;
            };
            let h = c.half_extents;
            let mut pts: Vec<[f64; 2]> = (0..8)
                .map(|k| {
                    let corner = parry3d::math::Vector::new(
                        if k & 1 == 0 { -h.x } else { h.x },
                        if k & 2 == 0 { -h.y } else { h.y },
                        if k & 4 == 0 { -h.z } else { h.z },
                    );
                    plane_coords(&self.cage, *pose * corner)
                })
                .collect();
            out.push(convex_hull(&mut pts));
        }
        out
    }

    /// Signed distance between the object at `q` and the tool (negative: overlap depth).
    pub fn signed_distance(&self, q: [f64; 3]) -> f64 {
        let (pose, shape) = self.cage.object_at(q);
        let d = query::distance(&Pose::IDENTITY, &*self.tool, &pose, &**shape)
            .map(|d| d.distance as f64)
            .unwrap_or(0.0);
        if d > 0.0 {
            return d;
        }
        query::contact(&Pose::IDENTITY, &*self.tool, &pose, &**shape, 0.0)
            .ok()
            .flatten()
            .map_or(0.0, |c| (c.dist as f64).min(0.0))
    }

    /// The counter-clockwise turn in the (u, v) plane of the object's outline at configuration
    /// angle `angle` ([`CageGeometry::planar_turn`]).
    pub fn planar_turn(&self, angle: f64) -> f64 {
        self.cage.planar_turn(angle)
    }

    /// Clearance at `q` with contact tolerance `tolerance`: free when positive.
    fn clearance(&self, q: [f64; 3], tolerance: f64) -> f64 {
        self.signed_distance(q) + tolerance
    }

    /// The contact tolerance for this start: the default, or the start's overlap plus `slack`
    /// when the object starts deeper in the tool (the simulator's resting contacts, a squeezed
    /// grasp): the object must be able to move `slack` from its start to be searched at all.
    fn tolerance_for_start(&self, slack: f64) -> f64 {
        let d = self.signed_distance(self.start);
        self.tolerance.max(-d + slack)
    }

    /// Potential energy at `q` relative to the origin (gravity; 0 for friction).
    fn potential(&self, q: [f64; 3]) -> f64 {
        match self.energy {
            Energy::Gravity { weight, up } => weight * (up[0] * q[0] + up[1] * q[1]),
            Energy::Friction { .. } => 0.0,
        }
    }

    /// The work of a straight move from `a` to `b` (friction; 0 for gravity).
    fn work(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        match self.energy {
            Energy::Friction { force, lever } => {
                force * (dist2(a, b) + lever * self.turn(a[2], b[2]).abs())
            }
            Energy::Gravity { .. } => 0.0,
        }
    }

    /// The shortest signed turn from angle `a` to a pose of `b`'s (0 for a rotation-invariant
    /// object): the object looks the same every symmetry period, so `b` less any whole number
    /// of periods is the same pose, as the lattice's angle layers wrap.
    fn turn(&self, a: f64, b: f64) -> f64 {
        match self.period {
            None => 0.0,
            Some(period) => {
                let d = (b - a).rem_euclid(period);
                if d > 0.5 * period { d - period } else { d }
            }
        }
    }

    /// The farthest any point of the object travels on the straight move `a` -> `b`.
    fn travel(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        dist2(a, b) + self.reach * self.turn(a[2], b[2]).abs()
    }

    /// A lower bound of the work still needed from `q` to the goal (friction; 0 for gravity):
    /// the centre must at least leave the goal polygon, or reach the goal disk.
    fn work_bound_to_goal(&self, q: [f64; 3]) -> f64 {
        let Energy::Friction { force, .. } = self.energy else {
            return 0.0;
        };
        let p = [q[0], q[1]];
        let d = match &self.goal {
            Goal::Near { at, radius } => ((p[0] - at[0]).hypot(p[1] - at[1]) - radius).max(0.0),
            Goal::Outside(poly) if shared::planar::point_in_polygon(p, poly) => (0..poly.len())
                .map(|i| {
                    shared::planar::distance_to_segment(p, poly[i], poly[(i + 1) % poly.len()])
                })
                .fold(f64::INFINITY, f64::min),
            Goal::Outside(_) => 0.0,
        };
        force * d
    }

    /// Whether the object at `q` is in the goal.
    fn in_goal(&self, q: [f64; 3]) -> bool {
        match &self.goal {
            Goal::Near { at, radius } => (q[0] - at[0]).hypot(q[1] - at[1]) <= *radius,
            Goal::Outside(poly) => {
                let object = Placed::new(self.kind, [q[0], q[1]], self.planar_turn(q[2]));
                shared::planar::wholly_outside(poly, &object)
            }
        }
    }

    /// The configuration a share `t` of the way along the straight move `a` -> `b` (turning the
    /// shortest way to `b`'s pose, as [`Problem::turn`]).
    fn along(&self, a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
        [
            a[0] + t * (b[0] - a[0]),
            a[1] + t * (b[1] - a[1]),
            a[2] + t * self.turn(a[2], b[2]),
        ]
    }

    /// Where the straight move `a` -> `b`, from outside the goal (`a`) into it (`b`), crosses
    /// into the goal, by bisection to 2^-24 of the move: a solver's path ends there rather than
    /// at the node past the goal's edge, which would overstate the energy by up to a step.
    fn goal_entry(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        let (mut out, mut inside) = (0.0, 1.0);
        for _ in 0..24 {
            let mid = 0.5 * (out + inside);
            if self.in_goal(self.along(a, b, mid)) {
                inside = mid;
            } else {
                out = mid;
            }
        }
        self.along(a, b, inside)
    }

    /// The cost of a path that reached `a` at `cost` and goes straight on to `b`: its highest
    /// potential (gravity) or its work (friction).
    fn extend(&self, cost: f64, a: [f64; 3], b: [f64; 3]) -> f64 {
        match self.energy {
            Energy::Gravity { .. } => cost.max(self.potential(b)),
            Energy::Friction { .. } => cost + self.work(a, b),
        }
    }

    /// Whether the straight move `a` -> `b` is collision-free, by sphere tracing: from each
    /// point the clearance says how far the object may travel before it can touch the tool.
    /// Counts the clearance queries in `checks`. Conservative: gives up (false) when the
    /// clearance falls below `min_step` of travel.
    fn segment_free(
        &self,
        a: [f64; 3],
        b: [f64; 3],
        tolerance: f64,
        min_step: f64,
        checks: &mut usize,
    ) -> bool {
        let total = self.travel(a, b);
        if total <= 0.0 {
            return true;
        }
        let mut t = 0.0;
        while t < 1.0 {
            *checks += 1;
            let c = self.clearance(self.along(a, b, t), tolerance);
            if c < min_step {
                return false;
            }
            t += c / total;
        }
        *checks += 1;
        self.clearance(b, tolerance) > 0.0
    }
}

/// The (u, v) coordinates of a point of the cage's tool frame, projected onto its plane.
fn plane_coords(cage: &CageGeometry, p: parry3d::math::Vector) -> [f64; 2] {
    let o = cage.point([0.0, 0.0]);
    let ex = cage.point([1.0, 0.0]) - o;
    let ey = cage.point([0.0, 1.0]) - o;
    [(p - o).dot(ex) as f64, (p - o).dot(ey) as f64]
}

/// The convex hull of `pts`, counter-clockwise, closed (first point repeated).
fn convex_hull(pts: &mut [[f64; 2]]) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = vec![];
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    if let Some(&first) = hull.first() {
        hull.push(first);
    }
    hull
}

/// An f64 ordered totally, for the heap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Key(pub f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Euclidean distance in the (u, v) plane.
fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// The angle after which the shape looks the same (None: any angle, a disk).
fn symmetry_period(kind: ShapeKind) -> Option<f64> {
    use std::f64::consts::{FRAC_PI_2, TAU};
    match kind {
        ShapeKind::Disk { .. } => None,
        ShapeKind::Cube { .. } => Some(FRAC_PI_2),
        ShapeKind::Polygon { vertices } => {
            let n = vertices.len();
            let step = TAU / n as f64;
            let (c, s) = (step.cos(), step.sin());
            let regular = vertices.iter().all(|v| {
                let r = [c * v[0] - s * v[1], s * v[0] + c * v[1]];
                vertices
                    .iter()
                    .any(|w| (w[0] - r[0]).abs() + (w[1] - r[1]).abs() < 1e-9)
            });
            Some(if regular { step } else { TAU })
        }
    }
}

/// The escape energy of `path` (start first) under `problem`'s energy: the highest potential
/// above the start's (gravity), or the work summed (friction).
pub fn path_energy(problem: &Problem, path: &[[f64; 3]]) -> f64 {
    let Some(first) = path.first() else {
        return 0.0;
    };
    match problem.energy {
        Energy::Gravity { .. } => {
            let u0 = problem.potential(*first);
            path.iter()
                .map(|q| problem.potential(*q) - u0)
                .fold(0.0, f64::max)
        }
        Energy::Friction { .. } => path.windows(2).map(|w| problem.work(w[0], w[1])).sum(),
    }
}
