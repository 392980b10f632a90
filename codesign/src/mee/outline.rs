//! The goal test's geometry: whether the object's outline, in the `(u, v)` plane, is clear of
//! the goal region's boundary, exactly and in `f64`.
//!
//! The test used to ask parry3d for the distance between the region's boundary (a polyline) and
//! the object's 3-D shape. parry3d 0.31 answers that, for a segment against a box, with GJK in
//! `f32`, which reports 0 for separations below a few millimetres at metre scale: a Scoop cube
//! 0.9 mm above the cup's opening line was "touching" it (`BENCHMARKS.md`, "The reference's goal
//! test, exact"). Every object cross-section in the plane is its
//! [`ShapeKind`] outline (the prisms and cubes cut through their centres, a cylinder or ball as
//! its disk), so the test needs no 3-D query.

use shared::mee::distance_to_segment;
use shared::task::ShapeKind;

/// Whether no point of the object (shape `kind`, centre `centre`, turned counter-clockwise by
/// `turn`) lies on or across an edge of the closed polygon `poly`. With the centre outside the
/// polygon, that is the object wholly outside it.
pub(super) fn clear_of(poly: &[[f64; 2]], kind: ShapeKind, centre: [f64; 2], turn: f64) -> bool {
    let mut edges = (0..poly.len()).map(|i| (poly[i], poly[(i + 1) % poly.len()]));
    if let ShapeKind::Disk { radius } = kind {
        return edges.all(|(a, b)| distance_to_segment(centre, a, b) > radius);
    }
    let outline: Vec<[f64; 2]> = kind
        .outline_points(turn)
        .map(|p| [centre[0] + p[0], centre[1] + p[1]])
        .collect();
    edges.all(|(a, b)| !touches(&outline, a, b))
}

/// Whether the segment `a`-`b` meets the convex polygon `outline` (counter-clockwise): an end
/// inside it or on its boundary, or a crossing of one of its edges.
fn touches(outline: &[[f64; 2]], a: [f64; 2], b: [f64; 2]) -> bool {
    let n = outline.len();
    let inside = |p: [f64; 2]| (0..n).all(|i| cross(outline[i], outline[(i + 1) % n], p) >= 0.0);
    inside(a) || inside(b) || (0..n).any(|i| segments_meet(a, b, outline[i], outline[(i + 1) % n]))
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
        let k = if (b[0] - a[0]).abs() >= (b[1] - a[1]).abs() {
            0
        } else {
            1
        };
        let (lo, hi) = (a[k].min(b[k]), a[k].max(b[k]));
        return p[k].max(q[k]) >= lo && p[k].min(q[k]) <= hi;
    }
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    #[test]
    fn a_cube_a_hair_above_an_edge_is_clear_and_on_it_is_not() {
        let cube = ShapeKind::Cube { half: 0.011 };
        // The cup's top edge at v = 1, the cube's half side 0.011 above it and a millimetre more.
        for (lift, clear) in [(0.001, true), (0.0, false), (-0.001, false)] {
            let centre = [0.0, 1.0 + 0.011 + lift];
            assert_eq!(clear_of(&SQUARE, cube, centre, 0.0), clear, "lift {lift}");
        }
        // Turned an eighth, its corner reaches 0.011 sqrt 2 down.
        let centre = [0.0, 1.0 + 0.012];
        assert!(!clear_of(
            &SQUARE,
            cube,
            centre,
            core::f64::consts::FRAC_PI_4
        ));
        assert!(clear_of(
            &SQUARE,
            cube,
            [0.0, 1.0 + 0.0156],
            core::f64::consts::FRAC_PI_4
        ));
    }

    #[test]
    fn an_object_around_the_whole_region_is_not_clear_of_it() {
        let big = ShapeKind::Cube { half: 5.0 };
        assert!(!clear_of(&SQUARE, big, [0.5, 0.0], 0.3));
        let disk = ShapeKind::Disk { radius: 5.0 };
        assert!(!clear_of(&SQUARE, disk, [0.5, 0.0], 0.0));
    }

    #[test]
    fn a_disk_is_clear_beyond_its_radius() {
        let disk = ShapeKind::Disk { radius: 0.5 };
        assert!(clear_of(&SQUARE, disk, [1.51, 0.0], 0.0));
        assert!(!clear_of(&SQUARE, disk, [1.49, 0.0], 0.0));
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
}
