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

const fn shape(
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

const fn square(half: f64) -> [[f64; 2]; 4] {
    [[half, -half], [half, half], [-half, half], [-half, -half]]
}

static CATCH_SQUARE: [[f64; 2]; 4] = square(3.0);
static VPUSH_SQUARE: [[f64; 2]; 4] = square(0.15);
static UPUSH_SQUARE: [[f64; 2]; 4] = square(0.04);
/// Narrow rectangle 0.12 x 0.06 m: area 7.2e-3 m^2, so at the density of the reference square
/// (0.104 kg / (0.08^2 x 0.064) m^3 = 254 kg/m^3) it weighs 0.117 kg, the reference's ~0.116.
static UPUSH_RECTANGLE: [[f64; 2]; 4] =
    [[0.06, -0.03], [0.06, 0.03], [-0.06, 0.03], [-0.06, -0.03]];
/// Oval: a 12-gon inscribed in the ellipse of semi-axes 0.061 x 0.038 m, area 3ab = 6.95e-3 m^2
/// (0.113 kg at 254 kg/m^3, the reference's ~0.111).
static UPUSH_OVAL: [[f64; 2]; 12] = [
    [0.061, 0.0],
    [0.052828, 0.019],
    [0.0305, 0.032909],
    [0.0, 0.038],
    [-0.0305, 0.032909],
    [-0.052828, 0.019],
    [-0.061, 0.0],
    [-0.052828, -0.019],
    [-0.0305, -0.032909],
    [0.0, -0.038],
    [0.0305, -0.032909],
    [0.052828, -0.019],
];
/// Irregular convex pentagon, area 5.17e-3 m^2 (0.084 kg at 254 kg/m^3, the reference's ~0.084).
static UPUSH_IRREGULAR: [[f64; 2]; 5] = [
    [0.0472, 0.0],
    [0.0189, 0.0425],
    [-0.0378, 0.033],
    [-0.0425, -0.0189],
    [0.0094, -0.0425],
];

/// Catch *(ref)*: density 0.01, friction 1; masses are density times area.
pub(super) static CATCH: [ShapeSpec; 2] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 3.0 },
        0.01 * core::f64::consts::PI * 9.0,
        1.0,
        0.0,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &CATCH_SQUARE,
        },
        0.01 * 36.0,
        1.0,
        0.0,
    ),
];

/// VPush *(ref)*: height 0.1 m, mass 0.05 kg; friction with the plane is the world's 40/77.
pub(super) static VPUSH: [ShapeSpec; 2] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 0.15 },
        0.05,
        40.0 / 77.0,
        0.1,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &VPUSH_SQUARE,
        },
        0.05,
        40.0 / 77.0,
        0.1,
    ),
];

/// Panda-UPush *(ref)*: prisms 0.064 m high on a table of friction 40/77.
pub(super) static PANDA_UPUSH: [ShapeSpec; 5] = [
    shape(
        "circle",
        ShapeKind::Disk { radius: 0.04 },
        0.079,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "square",
        ShapeKind::Polygon {
            vertices: &UPUSH_SQUARE,
        },
        0.104,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "rectangle",
        ShapeKind::Polygon {
            vertices: &UPUSH_RECTANGLE,
        },
        0.116,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "oval",
        ShapeKind::Polygon {
            vertices: &UPUSH_OVAL,
        },
        0.111,
        40.0 / 77.0,
        0.064,
    ),
    shape(
        "irregular",
        ShapeKind::Polygon {
            vertices: &UPUSH_IRREGULAR,
        },
        0.084,
        40.0 / 77.0,
        0.064,
    ),
];

const fn cube(name: &'static str, half: f64) -> ShapeSpec {
    shape(name, ShapeKind::Cube { half }, 0.1, 0.8, 2.0 * half)
}

/// Scoop: cubes of half side 0.010 to 0.020 m in 11 steps (the reference's 11 values of the
/// continuous range), mass 0.1 kg, friction 0.8. Discrete so that MTBO's coregionalisation has a
/// task index per size.
pub(super) static SCOOP: [ShapeSpec; 11] = [
    cube("cube-10mm", 0.010),
    cube("cube-11mm", 0.011),
    cube("cube-12mm", 0.012),
    cube("cube-13mm", 0.013),
    cube("cube-14mm", 0.014),
    cube("cube-15mm", 0.015),
    cube("cube-16mm", 0.016),
    cube("cube-17mm", 0.017),
    cube("cube-18mm", 0.018),
    cube("cube-19mm", 0.019),
    cube("cube-20mm", 0.020),
];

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
    fn support_of_a_square_grows_to_its_half_diagonal() {
        let sq = ShapeKind::Polygon {
            vertices: &VPUSH_SQUARE,
        };
        assert!((sq.support(0.0, 0.0) - 0.15).abs() < 1e-12);
        assert!((sq.support(core::f64::consts::FRAC_PI_4, 0.0) - 0.15 * 2f64.sqrt()).abs() < 1e-12);
        let cube = ShapeKind::Cube { half: 0.01 };
        assert!((cube.support(0.0, -core::f64::consts::FRAC_PI_2) - 0.01).abs() < 1e-12);
    }
}
