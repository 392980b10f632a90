//! Catch: a basket on a table catches an object falling in the vertical (x, y) plane.
//! Numbers *(ref)* from docs/tasks.md: gravity -y, table 80 wide and 0.5 thick with its top at 4.5,
//! basket frame starting at (25, 5), object from (-30, 50) with vx ~ N(10, 3) + N(0, 3).

use rapier3d::prelude::*;
use shared::task::ShapeKind;
use shared::task::geometry::{BASKET_PLATE_THICKNESS, BASKET_START, Basket};
use shared::wire::{RobotState, state_flags};

use super::{Bodies, SceneConfig};
use shared::rng::Rng;

use super::disturbance::Applied;

/// Depth of every body across the plane (z), world units: only contacts in the plane matter.
const DEPTH_HALF: f32 = 2.0;
/// The table's top surface, y *(ref)*.
pub const TABLE_TOP: f32 = shared::task::success::CATCH_TABLE_TOP;
/// Object start *(ref)*.
pub const OBJECT_START: [f64; 2] = [-30.0, 50.0];
/// Object initial vx: mean and sigma of the authors' "true" draw *(ref)*.
pub const OBJECT_VX: (f64, f64) = (10.0, 3.0);
/// Sigma of the noise the authors add to that draw *(ref)*: `sim/ucatch_sim.py` gives the body
/// `object_velocity`, the true draw plus N(0, 3) (meant as an estimate's error, it is the
/// velocity the object flies with), so the body's vx is N(10, 3) + N(0, 3), a spread of 4.24.
pub const OBJECT_VX_NOISE: f64 = 3.0;

#[derive(Debug)]
pub struct Catch {
    /// The basket is the tool.
    pub bodies: Bodies,
    x_limits: (f64, f64),
}

/// A plate of thickness `BASKET_PLATE_THICKNESS` from `a` to `b` in the basket frame, centred
/// on the segment.
fn plate(a: [f64; 2], b: [f64; 2]) -> (Pose, SharedShape) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = libm::sqrt(dx * dx + dy * dy);
    let centre = Vector::new(
        ((a[0] + b[0]) / 2.0) as f32,
        ((a[1] + b[1]) / 2.0) as f32,
        0.0,
    );
    let angle = libm::atan2(dy, dx) as f32;
    let half_t = (BASKET_PLATE_THICKNESS / 2.0) as f32;
    (
        Pose::new(centre, Vector::new(0.0, 0.0, angle)),
        SharedShape::cuboid((len / 2.0) as f32, half_t, DEPTH_HALF),
    )
}

/// The basket's plates in its frame: the bottom below the origin, the walls centred on their
/// lines.
pub(crate) fn basket_parts(b: &Basket) -> Vec<(Pose, SharedShape)> {
    let half_t = BASKET_PLATE_THICKNESS / 2.0;
    let bottom = plate([0.0, -half_t], [b.d0, -half_t]);
    let right = plate([b.d0, 0.0], b.right_tip());
    let left = plate([0.0, 0.0], b.left_tip());
    vec![bottom, right, left]
}

/// The object's collider shape: a ball for a disk (it rolls in the plane), a prism
/// `2 DEPTH_HALF` deep for a polygon.
pub(crate) fn object_shape(kind: ShapeKind) -> SharedShape {
    match kind {
        ShapeKind::Disk { radius } => SharedShape::ball(radius as f32),
        ShapeKind::Polygon { vertices } => {
            let pts: Vec<Vector> = vertices
                .iter()
                .flat_map(|v| {
                    [-DEPTH_HALF, DEPTH_HALF].map(|z| Vector::new(v[0] as f32, v[1] as f32, z))
                })
                .collect();
            SharedShape::convex_hull(&pts).expect("task polygons are convex and non-degenerate")
        }
        ShapeKind::Cube { half } => SharedShape::cuboid(half as f32, half as f32, half as f32),
    }
}

impl Catch {
    pub fn build(world: &mut PhysicsWorld, config: &SceneConfig, rng: &mut Rng) -> Catch {
        world.gravity = Vector::new(0.0, -shared::task::GRAVITY as f32, 0.0);
        let contact = config.task().spec().contact;
        let b = Basket::from_values(config.morphology.values());
        // Table: 80 wide, 0.5 thick, top at 4.5.
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, TABLE_TOP - 0.25, 0.0)),
            ColliderBuilder::cuboid(40.0, 0.25, DEPTH_HALF).friction(contact.floor as f32),
        );
        let (basket, basket_collider) = world.insert(
            RigidBodyBuilder::kinematic_velocity_based().translation(Vector::new(
                BASKET_START[0] as f32,
                BASKET_START[1] as f32,
                0.0,
            )),
            ColliderBuilder::compound(basket_parts(&b)).friction(contact.tool as f32),
        );
        let spec = config.task().spec();
        let shape = spec.shapes[config.shape.0 as usize];
        let collider = ColliderBuilder::new(object_shape(shape.kind));
        let vx = rng.normal(OBJECT_VX.0, OBJECT_VX.1) + rng.normal(0.0, OBJECT_VX_NOISE);
        let (object, object_collider) = world.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(
                    OBJECT_START[0] as f32,
                    OBJECT_START[1] as f32,
                    0.0,
                ))
                .linvel(Vector::new(vx as f32, 0.0, 0.0))
                // Planar: no tilt out of the plane. z translation is held at 0 by `before_step`
                // rather than locked: in rapier 0.36 locking z translation together with both
                // tilts removes friction from the body's contacts entirely (measured: a sliding
                // box keeps its speed), while either lock alone keeps it.
                .locked_axes(LockedAxes::ROTATION_LOCKED_X | LockedAxes::ROTATION_LOCKED_Y)
                .ccd_enabled(true),
            collider
                .mass(shape.mass as f32)
                .friction(shape.friction as f32),
        );
        let j = &spec.joints[0];
        Catch {
            bodies: Bodies {
                tool: basket,
                tool_collider: basket_collider,
                object,
                object_collider,
            },
            x_limits: (j.lower, j.upper),
        }
    }

    /// Basket velocity from `command[0]`, stopped at the world's bounds; the object's x velocity
    /// kicked by the disturbance's kicks that fall in this step *(ref: `N(0, sigma)` every 1/60
    /// s)*.
    pub fn before_step(
        &mut self,
        world: &mut PhysicsWorld,
        command: &[f64],
        applied: Applied,
    ) -> u32 {
        let mut flags = 0;
        let dt = world.integration_parameters.dt as f64;
        let basket = &mut world.bodies[self.bodies.tool];
        let x = basket.translation().x as f64;
        let mut vx = command[0];
        let next = x + vx * dt;
        if next < self.x_limits.0 || next > self.x_limits.1 {
            vx = 0.0;
            flags |= state_flags::JOINT_LIMIT_CLIPPED;
        }
        basket.set_linvel(Vector::new(vx as f32, 0.0, 0.0), true);
        let object = &mut world.bodies[self.bodies.object];
        if let Applied::Kick(Some(kick)) = applied {
            let v = object.linvel();
            object.set_linvel(Vector::new(v.x + kick as f32, v.y, 0.0), true);
        }
        let p = object.translation();
        if p.z != 0.0 {
            object.set_translation(Vector::new(p.x, p.y, 0.0), true);
        }
        flags
    }

    pub fn fill_state(&self, s: &mut RobotState) {
        s.joints[0] = s.tool_pose[0];
        s.joint_velocities[0] = s.tool_twist[0];
    }
}
