//! Planar geometry in `f64`: points, segments, and an object's outline ([`ShapeKind`]) placed in
//! a plane, exact where a yes or no is decided (signs of cross products, no tolerance).
//!
//! The fast MEE ([`crate::mee`]) tests with it whether an object is inside a tool's region and
//! whether a turning way out stays off the plates; `codesign`'s reference planner decides with
//! [`wholly_outside`] whether an escape has reached its goal, so both sides agree on what "out"
//! means. (The reference's goal test used to ask parry3d, whose `f32` GJK reports 0 for
//! separations below a few millimetres at metre scale.) Every object cross-section in a task's
//! plane is its [`ShapeKind`] outline: a prism or cube cut through its centre, a cylinder or ball
//! as its disk.

use crate::task::ShapeKind;

/// Whether `p` lies inside the simple polygon `poly` (crossing-number test; points on an edge may
/// fall either way).
pub fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (xi, yi) = (poly[i][0], poly[i][1]);
        let (xj, yj) = (poly[j][0], poly[j][1]);
        if (yi > p[1]) != (yj > p[1]) && p[0] < (xj - xi) * (p[1] - yi) / (yj - yi) + xi {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// `a` wrapped into `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    let w = a - TAU * libm::floor((a + PI) / TAU);
    if w <= -PI { w + TAU } else { w }
}

/// Distance from `p` to the segment `a`-`b`.
pub fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    libm::sqrt(squared_distance_to_segment(p, a, b))
}

/// The square of [`distance_to_segment`]. The square root is correctly rounded, so it keeps
/// order: the root of the least square is the least distance, bit for bit, with one root taken.
fn squared_distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (p[0] - a[0] - t * abx, p[1] - a[1] - t * aby);
    dx * dx + dy * dy
}

/// `(b - a) x (p - a)`: positive when `p` is to the left of the line from `a` to `b`.
fn cross(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Whether the closed segments `a`-`b` and `p`-`q` have a point in common.
fn segments_meet(a: [f64; 2], b: [f64; 2], p: [f64; 2], q: [f64; 2]) -> bool {
    let (d1, d2) = (cross(a, b, p), cross(a, b, q));
    let (d3, d4) = (cross(p, q, a), cross(p, q, b));
    if d1 == 0.0 && d2 == 0.0 {
        // On one line: the segments meet where their extents along it overlap.
        let k = if libm::fabs(b[0] - a[0]) >= libm::fabs(b[1] - a[1]) {
            0
        } else {
            1
        };
        let (lo, hi) = (a[k].min(b[k]), a[k].max(b[k]));
        return p[k].max(q[k]) >= lo && p[k].min(q[k]) <= hi;
    }
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

/// The most corners an [`Outline`] keeps placed; a polygon with more has the rest placed where
/// they are read (the same values, more slowly).
const KEPT_CORNERS: usize = 16;

/// An object's outline placed in the plane: shape `kind`, centre `centre`, turned
/// counter-clockwise by `turn` (a disk is its centre and radius).
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    kind: ShapeKind,
    centre: [f64; 2],
    cos: f64,
    sin: f64,
}

impl Placed {
    /// `kind` at `centre`, turned by `turn`.
    pub fn new(kind: ShapeKind, centre: [f64; 2], turn: f64) -> Self {
        Placed {
            kind,
            centre,
            cos: libm::cos(turn),
            sin: libm::sin(turn),
        }
    }

    /// The centre.
    pub fn centre(&self) -> [f64; 2] {
        self.centre
    }

    /// Corners of the outline (0 for a disk).
    fn corners(&self) -> usize {
        match self.kind {
            ShapeKind::Disk { .. } => 0,
            ShapeKind::Cube { .. } => 4,
            ShapeKind::Polygon { vertices } => vertices.len(),
        }
    }

    /// Corner `i`, counter-clockwise (a cube's square face in the plane).
    fn corner(&self, i: usize) -> [f64; 2] {
        const SIGNS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        let v = match self.kind {
            ShapeKind::Disk { .. } => [0.0, 0.0],
            ShapeKind::Cube { half } => [SIGNS[i][0] * half, SIGNS[i][1] * half],
            ShapeKind::Polygon { vertices } => vertices[i],
        };
        // Turned, then moved (the order of the sums fixes the bits).
        let turned = [
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ];
        [self.centre[0] + turned[0], self.centre[1] + turned[1]]
    }

    /// The corners placed once, for a geometric test that reads each of them several times.
    pub(crate) fn outline(&self) -> Outline {
        let mut kept = [[0.0; 2]; KEPT_CORNERS];
        for (i, k) in kept.iter_mut().enumerate().take(self.corners()) {
            *k = self.corner(i);
        }
        Outline {
            placed: *self,
            kept,
        }
    }

    /// Whether `p` is inside the outline or on its boundary (for the unit tests).
    #[cfg(test)]
    pub(crate) fn holds(&self, p: [f64; 2]) -> bool {
        self.outline().holds(p)
    }

    /// The distance from the outline to the segment `a`-`b`, 0 where they meet.
    pub fn distance_to(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        self.outline().distance_to(a, b)
    }
}

/// A [`Placed`] outline with its corners placed.
pub(crate) struct Outline {
    placed: Placed,
    /// The first [`KEPT_CORNERS`] corners.
    kept: [[f64; 2]; KEPT_CORNERS],
}

impl Outline {
    /// Corner `i`.
    fn corner(&self, i: usize) -> [f64; 2] {
        if i < KEPT_CORNERS {
            self.kept[i]
        } else {
            self.placed.corner(i)
        }
    }

    /// The edges, counter-clockwise.
    fn edges(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        let n = self.placed.corners();
        (0..n).map(move |i| (self.corner(i), self.corner((i + 1) % n)))
    }

    /// Whether `p` is inside the outline or on its boundary.
    fn holds(&self, p: [f64; 2]) -> bool {
        match self.placed.kind {
            ShapeKind::Disk { radius } => {
                let c = self.placed.centre;
                libm::hypot(p[0] - c[0], p[1] - c[1]) <= radius
            }
            _ => self.edges().all(|(a, b)| cross(a, b, p) >= 0.0),
        }
    }

    /// Whether the segment `a`-`b` meets the outline: an end inside it or on its boundary, or a
    /// crossing of one of its edges.
    fn touches(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        match self.placed.kind {
            ShapeKind::Disk { radius } => distance_to_segment(self.placed.centre, a, b) <= radius,
            _ => {
                self.holds(a)
                    || self.holds(b)
                    || self.edges().any(|(p, q)| segments_meet(a, b, p, q))
            }
        }
    }

    /// [`Placed::distance_to`].
    pub(crate) fn distance_to(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        if let ShapeKind::Disk { radius } = self.placed.kind {
            return (distance_to_segment(self.placed.centre, a, b) - radius).max(0.0);
        }
        if self.touches(a, b) {
            return 0.0;
        }
        // Apart: the least distance between an end of the segment and an edge, or a corner and
        // the segment (each corner once, though it ends two edges).
        let squared = self
            .edges()
            .map(|(p, q)| {
                squared_distance_to_segment(a, p, q)
                    .min(squared_distance_to_segment(b, p, q))
                    .min(squared_distance_to_segment(p, a, b))
            })
            .fold(f64::INFINITY, f64::min);
        libm::sqrt(squared)
    }
}

/// Whether no point of the outline `object` lies on or across an edge of the closed polygon
/// `poly`. With the object's centre outside the polygon, that is the object wholly outside it.
/// An edge farther from the object's centre than `reach` (the radius of a circle about the
/// centre that holds the whole outline; infinite for none known) is clear without a test.
fn clear_of(poly: &[[f64; 2]], object: &Placed, reach: f64) -> bool {
    let n = poly.len();
    let mut outline = None;
    (0..n).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        (reach < f64::INFINITY && distance_to_segment(object.centre, a, b) > reach)
            || !outline
                .get_or_insert_with(|| object.outline())
                .touches(a, b)
    })
}

/// Whether the outline `object` is wholly outside the closed polygon `poly`: its centre outside
/// and none of it on or across an edge.
pub fn wholly_outside(poly: &[[f64; 2]], object: &Placed) -> bool {
    wholly_outside_within(poly, object, f64::INFINITY)
}

/// [`wholly_outside`] for an outline held by the circle of radius `reach` about its centre,
/// which spares the edge tests beyond it.
pub(crate) fn wholly_outside_within(poly: &[[f64; 2]], object: &Placed, reach: f64) -> bool {
    !point_in_polygon(object.centre, poly) && clear_of(poly, object, reach)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    /// Whether `kind` at `centre`, turned by `turn`, is clear of [`SQUARE`]'s edges, every edge
    /// tested.
    fn clear(kind: ShapeKind, centre: [f64; 2], turn: f64) -> bool {
        clear_of(&SQUARE, &Placed::new(kind, centre, turn), f64::INFINITY)
    }

    /// A regular polygon of `N` corners, radius 1, counter-clockwise.
    fn regular<const N: usize>() -> [[f64; 2]; N] {
        core::array::from_fn(|i| {
            let a = core::f64::consts::TAU * i as f64 / N as f64;
            [libm::cos(a), libm::sin(a)]
        })
    }

    static PENTAGON: std::sync::LazyLock<[[f64; 2]; 5]> = std::sync::LazyLock::new(regular);

    #[test]
    fn a_cube_a_hair_above_an_edge_is_clear_and_on_it_is_not() {
        let cube = ShapeKind::Cube { half: 0.011 };
        // The cup's top edge at v = 1, the cube's half side 0.011 above it and a millimetre more.
        for (lift, expected) in [(0.001, true), (0.0, false), (-0.001, false)] {
            let centre = [0.0, 1.0 + 0.011 + lift];
            assert_eq!(clear(cube, centre, 0.0), expected, "lift {lift}");
        }
        // Turned an eighth, its corner reaches 0.011 sqrt 2 down.
        let eighth = core::f64::consts::FRAC_PI_4;
        assert!(!clear(cube, [0.0, 1.012], eighth));
        assert!(clear(cube, [0.0, 1.0156], eighth));
    }

    #[test]
    fn an_object_around_the_whole_region_is_not_clear_of_it() {
        let big = ShapeKind::Cube { half: 5.0 };
        assert!(!clear(big, [0.5, 0.0], 0.3));
        let disk = ShapeKind::Disk { radius: 5.0 };
        assert!(!clear(disk, [0.5, 0.0], 0.0));
    }

    #[test]
    fn a_disk_is_clear_beyond_its_radius() {
        let disk = ShapeKind::Disk { radius: 0.5 };
        assert!(clear(disk, [1.51, 0.0], 0.0));
        assert!(!clear(disk, [1.49, 0.0], 0.0));
    }

    #[test]
    fn wholly_outside_needs_the_centre_out_too() {
        let small = ShapeKind::Cube { half: 0.1 };
        assert!(!wholly_outside(
            &SQUARE,
            &Placed::new(small, [0.0, 0.0], 0.0)
        ));
        assert!(wholly_outside(
            &SQUARE,
            &Placed::new(small, [1.2, 0.0], 0.0)
        ));
    }

    #[test]
    fn collinear_segments_meet_only_where_they_overlap() {
        assert!(segments_meet(
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.0],
            [3.0, 0.0]
        ));
        assert!(!segments_meet(
            [0.0, 0.0],
            [1.0, 0.0],
            [1.5, 0.0],
            [3.0, 0.0]
        ));
        assert!(segments_meet(
            [0.0, 0.0],
            [0.0, 2.0],
            [0.0, 2.0],
            [0.0, 3.0]
        ));
    }

    #[test]
    fn an_outline_is_as_far_from_a_segment_as_its_edges_say_bit_for_bit() {
        // Kept corners and, past KEPT_CORNERS, corners worked out where read.
        static MANY: std::sync::LazyLock<[[f64; 2]; 21]> = std::sync::LazyLock::new(regular);
        let kinds = [
            ShapeKind::Cube { half: 0.3 },
            ShapeKind::Polygon {
                vertices: &*PENTAGON,
            },
            ShapeKind::Polygon { vertices: &*MANY },
        ];
        // Each edge against the segment, every end against the other side, each a root.
        let by_edges = |o: &Placed, a: [f64; 2], b: [f64; 2]| {
            let n = o.corners();
            (0..n)
                .map(|i| {
                    let (p, q) = (o.corner(i), o.corner((i + 1) % n));
                    if segments_meet(a, b, p, q) {
                        return 0.0;
                    }
                    distance_to_segment(a, p, q)
                        .min(distance_to_segment(b, p, q))
                        .min(distance_to_segment(p, a, b))
                        .min(distance_to_segment(q, a, b))
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut rng = crate::rng::Rng::new(7);
        let mut apart = 0;
        for kind in kinds {
            for _ in 0..500 {
                let centre = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
                let o = Placed::new(kind, centre, rng.uniform(-4.0, 4.0));
                let a = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
                let b = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
                let d = o.distance_to(a, b);
                let expected = if o.holds(a) || o.holds(b) {
                    0.0
                } else {
                    by_edges(&o, a, b)
                };
                assert_eq!(d.to_bits(), expected.to_bits(), "{kind:?} at {centre:?}");
                apart += usize::from(d > 0.0);
            }
        }
        assert!(
            apart > 300,
            "only {apart} of the segments clear of the outline"
        );
    }

    #[test]
    fn the_edges_beyond_the_reach_change_no_answer() {
        let kinds = [
            ShapeKind::Cube { half: 0.3 },
            ShapeKind::Disk { radius: 0.4 },
            ShapeKind::Polygon {
                vertices: &*PENTAGON,
            },
        ];
        let mut rng = crate::rng::Rng::new(11);
        let (mut outside, mut spared) = (0, 0);
        for kind in kinds {
            let reach = kind.bounding_radius() * (1.0 + 1e-9) + 1e-12;
            for _ in 0..2000 {
                let centre = [rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5)];
                let o = Placed::new(kind, centre, rng.uniform(-4.0, 4.0));
                let whole = wholly_outside(&SQUARE, &o);
                assert_eq!(wholly_outside_within(&SQUARE, &o, reach), whole, "{kind:?}");
                outside += usize::from(whole);
                spared +=
                    usize::from((0..4).any(|i| {
                        distance_to_segment(centre, SQUARE[i], SQUARE[(i + 1) % 4]) > reach
                    }));
            }
        }
        assert!(
            outside > 1000 && spared > 3000,
            "{outside} outside, {spared} with an edge spared"
        );
    }

    #[test]
    fn an_outline_is_as_far_from_a_segment_as_its_nearest_edge() {
        let cube = Placed::new(ShapeKind::Cube { half: 1.0 }, [0.0, 0.0], 0.0);
        assert!((cube.distance_to([3.0, -5.0], [3.0, 5.0]) - 2.0).abs() < 1e-12);
        // A segment wholly inside meets it.
        assert_eq!(cube.distance_to([-0.5, 0.0], [0.5, 0.0]), 0.0);
        // Turned an eighth, its corner is sqrt 2 out.
        let turned = Placed::new(
            ShapeKind::Cube { half: 1.0 },
            [0.0, 0.0],
            0.25 * core::f64::consts::PI,
        );
        let d = turned.distance_to([3.0, -5.0], [3.0, 5.0]);
        assert!((d - (3.0 - 2f64.sqrt())).abs() < 1e-12, "{d}");
        let disk = Placed::new(ShapeKind::Disk { radius: 1.0 }, [0.0, 0.0], 0.0);
        assert!((disk.distance_to([3.0, -5.0], [3.0, 5.0]) - 2.0).abs() < 1e-12);
    }
}
