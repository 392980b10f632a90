//! Object shape sets `H`: what each task's object can be, with mass and friction.

use libm::{cos, sin};

/// Index of a shape in its task's [`super::TaskSpec::shapes`]; also the observation's shape entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ShapeId(pub u8);

/// The geometry of an object in its own frame (planar tasks: the footprint in x, y; Scoop: the
/// cube).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeKind {
    /// A disk (planar) or a cylinder standing on the table (Panda-UPush), radius m.
    Disk {
        /// Radius.
        radius: f64,
    },
    /// A convex polygon (footprint), vertices counter-clockwise, m.
    Polygon {
        /// The vertices.
        vertices: &'static [[f64; 2]],
    },
    /// A cube, half side m (Scoop).
    Cube {
        /// Half side.
        half: f64,
    },
}

impl ShapeKind {
    /// Support distance: how far the shape reaches from its centre along the unit direction
    /// `(cos dir, sin dir)`, in the object's frame rotated by `yaw`. For a cube this is the
    /// reach in its (x, z) face plane with `yaw` the rotation in that plane.
    pub fn support(&self, yaw: f64, dir: f64) -> f64 {
        match *self {
            ShapeKind::Disk { radius } => radius,
            ShapeKind::Cube { half } => {
                let a = dir - yaw;
                half * (libm::fabs(cos(a)) + libm::fabs(sin(a)))
            }
            ShapeKind::Polygon { vertices } => {
                let a = dir - yaw;
                let (c, s) = (cos(a), sin(a));
                vertices
                    .iter()
                    .map(|v| v[0] * c + v[1] * s)
                    .fold(f64::NEG_INFINITY, f64::max)
            }
        }
    }

    /// Points of the outline turned by `yaw`, relative to the centre, m: a polygon's corners,
    /// a cube's four corners in its plane, a disk's rearmost point toward -x.
    pub fn outline_points(&self, yaw: f64) -> impl Iterator<Item = [f64; 2]> + '_ {
        const SIGNS: [[f64; 2]; 4] = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]];
        let (c, s) = (cos(yaw), sin(yaw));
        let turn = move |v: [f64; 2]| [c * v[0] - s * v[1], s * v[0] + c * v[1]];
        let n = match self {
            ShapeKind::Disk { .. } => 1,
            ShapeKind::Cube { .. } => 4,
            ShapeKind::Polygon { vertices } => vertices.len(),
        };
        (0..n).map(move |i| match *self {
            ShapeKind::Disk { radius } => [-radius, 0.0],
            ShapeKind::Cube { half } => turn([SIGNS[i][0] * half, SIGNS[i][1] * half]),
            ShapeKind::Polygon { vertices } => turn(vertices[i]),
        })
    }

    /// The least of [`Self::support`] over all rotations: how close the shape's centre can come
    /// to a line it rests on (the shape turned onto its flattest side), m. For a convex polygon
    /// around its centre, the nearest of its edges' lines.
    pub fn min_support(&self) -> f64 {
        match *self {
            ShapeKind::Disk { radius } => radius,
            ShapeKind::Cube { half } => half,
            ShapeKind::Polygon { vertices } => {
                let n = vertices.len();
                (0..n)
                    .map(|i| {
                        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                        let len = libm::sqrt(ex * ex + ey * ey).max(1e-12);
                        libm::fabs(a[0] * ey - a[1] * ex) / len
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Mean distance of the footprint's points from its centre, m: the lever of the friction
    /// torque that turning it about its centre meets under uniform pressure (a planar shape's
    /// turning work is `mu m g` times this times the angle). `2 r / 3` for a disk; for a convex
    /// polygon around its centre, exactly, summed over the triangles from the centre to each edge
    /// (in polar coordinates about the centre each is `h^3/3` times the integral of `sec^3`, `h`
    /// the edge line's distance); a cube as its square face.
    pub fn mean_radius(&self) -> f64 {
        let face;
        let vertices: &[[f64; 2]] = match *self {
            ShapeKind::Disk { radius } => return 2.0 * radius / 3.0,
            ShapeKind::Cube { half } => {
                face = square(half);
                &face
            }
            ShapeKind::Polygon { vertices } => vertices,
        };
        let n = vertices.len();
        let (mut moment, mut area) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = libm::sqrt(ex * ex + ey * ey);
            area += 0.5 * (a[0] * b[1] - a[1] * b[0]);
            if len <= 0.0 {
                continue;
            }
            let (ex, ey) = (ex / len, ey / len);
            let h = libm::fabs(a[0] * ey - a[1] * ex);
            if h <= 0.0 {
                continue;
            }
            // t along the edge from the foot of the centre's perpendicular, rho the distance.
            let primitive = |p: [f64; 2]| {
                let t = p[0] * ex + p[1] * ey;
                let rho = libm::sqrt(p[0] * p[0] + p[1] * p[1]);
                h * rho * t / 6.0 + h * h * h / 6.0 * libm::asinh(t / h)
            };
            moment += primitive(b) - primitive(a);
        }
        if area > 0.0 { moment / area } else { 0.0 }
    }

    /// The radius of the smallest centred circle holding the shape, m.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            ShapeKind::Disk { radius } => radius,
            ShapeKind::Cube { half } => half * core::f64::consts::SQRT_2,
            ShapeKind::Polygon { vertices } => vertices
                .iter()
                .map(|v| libm::sqrt(v[0] * v[0] + v[1] * v[1]))
                .fold(0.0, f64::max),
        }
    }
}

/// One object shape of a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeSpec {
    /// Name on the command line and in reports.
    pub name: &'static str,
    /// Geometry.
    pub kind: ShapeKind,
    /// Mass, kg (Catch: world units, density 0.01 times area *(ref)*).
    pub mass: f64,
    /// Coulomb friction coefficient of the object's surface.
    pub friction: f64,
    /// Height of the prism above the table (Panda-UPush, VPush), m; 0 for planar-only tasks.
    pub height: f64,
}

pub(super) const fn shape(
    name: &'static str,
    kind: ShapeKind,
    mass: f64,
    friction: f64,
    height: f64,
) -> ShapeSpec {
    ShapeSpec {
        name,
        kind,
        mass,
        friction,
        height,
    }
}

pub(super) const fn square(half: f64) -> [[f64; 2]; 4] {
    [[half, -half], [half, half], [-half, half], [-half, -half]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;

    fn area(v: &[[f64; 2]]) -> f64 {
        let n = v.len();
        (0..n)
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % n]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum::<f64>()
            / 2.0
    }

    #[test]
    fn polygons_are_convex_and_counter_clockwise() {
        for t in TaskId::ALL {
            for s in t.spec().shapes {
                if let ShapeKind::Polygon { vertices } = s.kind {
                    let n = vertices.len();
                    for i in 0..n {
                        let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
                        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
                        assert!(cross > 0.0, "{} {} not convex CCW at {i}", t, s.name);
                    }
                }
            }
        }
    }

    #[test]
    fn upush_prism_masses_match_the_reference_density() {
        // The reference square fixes the density; every other prism must weigh what the
        // reference says within 5 %.
        let density = 0.104 / (0.08 * 0.08 * 0.064);
        for s in TaskId::PandaUPush.spec().shapes {
            let a = match s.kind {
                ShapeKind::Disk { radius } => core::f64::consts::PI * radius * radius,
                ShapeKind::Polygon { vertices } => area(vertices),
                ShapeKind::Cube { .. } => unreachable!(),
            };
            let m = a * s.height * density;
            assert!(
                (m - s.mass).abs() / s.mass < 0.05,
                "{}: {m} vs {}",
                s.name,
                s.mass
            );
        }
    }

    #[test]
    fn mean_radius_is_the_mean_distance_over_the_footprint() {
        // Against a midpoint sum over a fine lattice (its cells, 1/1000 of the shape's span, cut the
        // outline, which bounds its own error), for every shape of every task.
        for t in TaskId::ALL {
            for s in t.spec().shapes {
                let r = s.kind.bounding_radius();
                let footprint = crate::planar::Placed::new(s.kind, [0.0, 0.0], 0.0);
                let n = 1000;
                let (mut sum, mut count) = (0.0, 0usize);
                for i in 0..n {
                    for j in 0..n {
                        let p = [
                            -r + 2.0 * r * (i as f64 + 0.5) / n as f64,
                            -r + 2.0 * r * (j as f64 + 0.5) / n as f64,
                        ];
                        if footprint.holds(p) {
                            sum += p[0].hypot(p[1]);
                            count += 1;
                        }
                    }
                }
                let lattice = sum / count as f64;
                let exact = s.kind.mean_radius();
                assert!(
                    (exact - lattice).abs() < 3e-3 * lattice,
                    "{t} {}: {exact} vs {lattice}",
                    s.name
                );
            }
        }
        // A square of half side 1: (sqrt 2 + asinh 1) / 3.
        let square = ShapeKind::Cube { half: 1.0 };
        let known = (2f64.sqrt() + 1f64.asinh()) / 3.0;
        assert!((square.mean_radius() - known).abs() < 1e-12);
    }

    #[test]
    fn support_of_a_square_grows_to_its_half_diagonal() {
        let sq = TaskId::VPush.spec().shapes[1].kind;
        assert!((sq.support(0.0, 0.0) - 0.15).abs() < 1e-12);
        assert!((sq.support(core::f64::consts::FRAC_PI_4, 0.0) - 0.15 * 2f64.sqrt()).abs() < 1e-12);
        let cube = ShapeKind::Cube { half: 0.01 };
        assert!((cube.support(0.0, -core::f64::consts::FRAC_PI_2) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn min_support_is_the_least_support_over_every_rotation() {
        for task in TaskId::ALL {
            for shape in task.spec().shapes {
                let k = shape.kind;
                let step = core::f64::consts::TAU / 3600.0;
                let sampled = (0..3600)
                    .map(|i| k.support(i as f64 * step, 0.0))
                    .fold(f64::INFINITY, f64::min);
                // The least is reached exactly at an edge's normal, where the support has a kink
                // of slope at most the bounding radius: a sample lands within half a step of it.
                let bound = k.bounding_radius() * step / 2.0;
                assert!(
                    k.min_support() <= sampled + 1e-12 && sampled - k.min_support() <= bound,
                    "{task} {}: {} vs sampled {sampled}",
                    shape.name,
                    k.min_support()
                );
            }
        }
    }
}
