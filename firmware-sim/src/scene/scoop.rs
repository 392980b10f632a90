//! Scoop: a scoop gripper lifts a small cube off a table (3-D, gravity). The gripper's frame is
//! at the middle between the fingers' lower ends; the fingers are plates above it, the tips arcs
//! below it (`shared::task::geometry::ScoopTip`), flexing about the fingers' lower ends. The
//! parts are kinematic, moved by the gripper's joints; closing and inward flex stall once they
//! squeeze the cube with [`GRIP_FORCE_LIMIT`], and give way past it, as a soft finger's small
//! force does. The gripper starts above the cube *(ref)*: to lift it, it must come down with its
//! fingers open and its tips turned out (pressing on the cube's top, the soft tips yield and go
//! no lower), then close them around and under it.

use rapier3d::prelude::*;
use shared::task::ShapeKind;
use shared::task::geometry::{
    SCOOP_FINGER_LENGTH, SCOOP_PLATE_THICKNESS, SCOOP_PLATE_WIDTH, ScoopTip,
};
use shared::wire::RobotState;

use super::{Bodies, SceneConfig};
use crate::arm::gripper::Gripper;
use shared::rng::Rng;

use super::disturbance::Applied;

/// Start opening: wider than the largest cube (0.04 m) with room for the tips' inward bend, m.
pub const START_OPENING: f64 = 0.09;
/// The tips' lowest point stays this far above the table, m.
const TABLE_CLEARANCE: f64 = 0.001;
/// The start height's gap between the tips' lowest point and the cube's top, m: the gripper
/// starts above the cube *(ref)*; 2 cm is 0.07 s of the fastest descent (ours).
pub const START_GAP: f64 = 0.02;
/// Sigma of the cube's start offset across the fingers, m.
const START_OFFSET_SIGMA: f64 = 0.003;
/// The squeeze at which the gripper's closing and flex motors stall and past which the fingers
/// give way, N. Our bound (neither the paper nor the authors' code gives a figure: their
/// fingers are set by position; the paper's gripper is soft, `docs/tasks.md`): a soft
/// fingertip's force is a few newtons. With the tips' friction on the cube (0.4) 2.5 N holds
/// 2 x 0.4 x 2.5 = 2 N by friction, twice the 0.1 kg cube's weight: a pinch can still lift the
/// cube, and the paper's larger disturbances (up to 2.4 N per axis) can pull it out. (At the
/// 10 N of earlier versions, with no give, a pinch held about 16 N and no disturbance of the
/// paper's range dislodged it.) Below the cube's weight over twice the tips' friction (1.2 N)
/// a pinch could not lift the cube at all.
pub const GRIP_FORCE_LIMIT: f64 = 2.5;
/// Natural frequency (Hz) and damping ratio of the contacts between the gripper and the cube,
/// stiffer than rapier's defaults (30 Hz, 10): with those, fingers closing on the smallest cube
/// at the force limit pass 1.4 mm into it; with these 0.06 mm (test
/// `the_scoop_fingers_stall_at_the_grip_force_limit_instead_of_passing_into_the_cube`, which
/// prints the figures with `--nocapture`).
const CONTACT_FREQUENCY: f32 = 300.0;
/// How fast the fingers open (and the tips' ends turn out) per newton past the force limit, m/s
/// per N: a force
/// controller's gain, small enough that a contact as stiff as these (about 1e5 N/m) settles
/// without ringing at a 1 ms step (1e5 x 1e-3 x 1e-3 = 0.1 per step).
const YIELD: f64 = 1e-3;
const CONTACT_DAMPING: f32 = 1.0;

#[derive(Debug)]
pub struct Scoop {
    /// Right finger, left finger, right tip, left tip.
    parts: [RigidBodyHandle; 4],
    /// Their colliders, in the same order.
    pub(crate) part_colliders: [ColliderHandle; 4],
    /// The squeeze at which closing stalls, N ([`GRIP_FORCE_LIMIT`]).
    pub(crate) grip_force_limit: f64,
    /// The right finger and the right tip's compound stand for the tool.
    pub bodies: Bodies,
    tip: ScoopTip,
    pub gripper: Gripper,
}

/// The right tip's segments at zero flex, in the tip's frame (origin at the finger's lower end).
fn tip_segments(tip: &ScoopTip) -> Vec<(Pose, SharedShape)> {
    let pts = tip.polyline(0.0, 0.0);
    pts.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dz) = (b[0] - a[0], b[1] - a[1]);
            let len = libm::hypot(dx, dz);
            let centre = Vector::new(
                ((a[0] + b[0]) / 2.0) as f32,
                0.0,
                ((a[1] + b[1]) / 2.0) as f32,
            );
            // Turn the cuboid's x onto the segment: about y by atan2(-dz, dx).
            let angle = libm::atan2(-dz, dx) as f32;
            (
                Pose::new(centre, Vector::new(0.0, angle, 0.0)),
                SharedShape::cuboid(
                    (len / 2.0) as f32,
                    (SCOOP_PLATE_WIDTH / 2.0) as f32,
                    (SCOOP_PLATE_THICKNESS / 2.0) as f32,
                ),
            )
        })
        .collect()
}

/// The lowest point of the tips below the gripper frame at flex `flex`, m (negative).
fn tip_bottom(tip: &ScoopTip, flex: f64) -> f64 {
    tip.polyline(0.0, flex)
        .iter()
        .map(|p| p[1])
        .fold(f64::INFINITY, f64::min)
}

fn pose_xz(x: f64, z: f64, pitch: f64) -> Pose {
    Pose::new(
        Vector::new(x as f32, 0.0, z as f32),
        Vector::new(0.0, pitch as f32, 0.0),
    )
}

/// The cube's half-side (Scoop's shapes are cubes; anything else stands in by its bounding
/// radius).
pub(crate) fn cube_half(kind: ShapeKind) -> f64 {
    match kind {
        ShapeKind::Cube { half } => half,
        _ => kind.bounding_radius(),
    }
}

/// A finger: a plate from its body's origin (the tip's base) upward, with its pose in the body.
pub(crate) fn finger_part() -> (Pose, SharedShape) {
    (
        Pose::from_translation(Vector::new(0.0, 0.0, (SCOOP_FINGER_LENGTH / 2.0) as f32)),
        SharedShape::cuboid(
            (SCOOP_PLATE_THICKNESS / 2.0) as f32,
            (SCOOP_PLATE_WIDTH / 2.0) as f32,
            (SCOOP_FINGER_LENGTH / 2.0) as f32,
        ),
    )
}

/// The right and the left tip's segments, each in its own body's frame.
pub(crate) type TipParts = Vec<(Pose, SharedShape)>;

/// The right tip's segments and their mirror image in x, the left tip's.
pub(crate) fn tip_parts(tip: &ScoopTip) -> (TipParts, TipParts) {
    let right = tip_segments(tip);
    let left = right
        .iter()
        .map(|(p, s)| {
            // Mirror in x: the centre's x flips, the angle about y flips.
            let (axis, angle) = p.rotation.to_axis_angle();
            let mirrored = Pose::new(
                Vector::new(-p.translation.x, p.translation.y, p.translation.z),
                Vector::new(0.0, -axis.y * angle, 0.0),
            );
            (mirrored, s.clone())
        })
        .collect();
    (right, left)
}

/// The poses of the right finger, left finger, right tip and left tip bodies for the gripper
/// joints `[z, pitch, opening, flex]`, in the world (the gripper's frame is at `(0, 0, z)`
/// pitched by `pitch`).
pub(crate) fn part_poses([z, pitch, opening, flex]: [f64; 4]) -> [Pose; 4] {
    let (c, s) = (libm::cos(pitch), libm::sin(pitch));
    // Ry(pitch) maps the gripper's x to (cos, -sin) in world (x, z).
    let at = |x: f64| (x * c, z - x * s);
    let (rx, rz) = at(opening / 2.0);
    let (lx, lz) = at(-opening / 2.0);
    [
        pose_xz(rx, rz, pitch),
        pose_xz(lx, lz, pitch),
        pose_xz(rx, rz, pitch + flex),
        pose_xz(lx, lz, pitch - flex),
    ]
}

impl Scoop {
    pub fn build(world: &mut PhysicsWorld, config: &SceneConfig, rng: &mut Rng) -> Scoop {
        world.gravity = Vector::new(0.0, 0.0, -shared::task::GRAVITY as f32);
        let contact = config.task().spec().contact;
        world.integration_parameters.contact_softness =
            SpringCoefficients::new(CONTACT_FREQUENCY, CONTACT_DAMPING);
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)),
            ColliderBuilder::cuboid(0.5, 0.5, 0.05).friction(contact.floor as f32),
        );
        let tip = ScoopTip::from_values(config.morphology.values());
        let spec = config.task().spec();
        let shape = spec.shapes[config.shape.0 as usize];
        let half = cube_half(shape.kind);
        let z0 = -tip_bottom(&tip, 0.0) + 2.0 * half + START_GAP;
        let mut gripper = Gripper::new([z0, 0.0, START_OPENING, 0.0]);
        gripper.z_floor = -tip_bottom(&tip, 0.0) + TABLE_CLEARANCE;

        let (right_tip, left_tip) = tip_parts(&tip);
        let body = || RigidBodyBuilder::kinematic_position_based();
        let finger = || {
            let (pose, shape) = finger_part();
            ColliderBuilder::new(shape)
                .position(pose)
                .friction(contact.tool as f32)
        };
        let (rf, rfc) = world.insert(body(), finger());
        let (lf, lfc) = world.insert(body(), finger());
        let (rt, tool_collider) = world.insert(
            body(),
            ColliderBuilder::compound(right_tip).friction(contact.tool as f32),
        );
        let (lt, ltc) = world.insert(
            body(),
            ColliderBuilder::compound(left_tip).friction(contact.tool as f32),
        );

        let x0 = rng.normal(0.0, START_OFFSET_SIGMA);
        let (object, object_collider) = world.insert(
            // Never asleep: the cube rests on the table while the gripper comes down, and rapier
            // lets position-driven tips pass into a sleeping body without waking it (measured:
            // 12 mm of overlap and no contact impulse).
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x0 as f32, 0.0, half as f32))
                .can_sleep(false),
            ColliderBuilder::cuboid(half as f32, half as f32, half as f32)
                .mass(shape.mass as f32)
                .friction(shape.friction as f32),
        );
        let scoop = Scoop {
            parts: [rf, lf, rt, lt],
            part_colliders: [rfc, lfc, tool_collider, ltc],
            grip_force_limit: GRIP_FORCE_LIMIT,
            bodies: Bodies {
                tool: rf,
                tool_collider,
                object,
                object_collider,
            },
            tip,
            gripper,
        };
        scoop.place_parts(world, true);
        scoop
    }

    /// Poses of the four parts from the gripper's joints: `teleport` at reset, otherwise as the
    /// kinematic targets of the next step (so contacts see their velocities).
    fn place_parts(&self, world: &mut PhysicsWorld, teleport: bool) {
        let poses = part_poses(self.gripper.pos);
        for (h, p) in self.parts.iter().zip(poses) {
            let b = &mut world.bodies[*h];
            if teleport {
                b.set_position(p, true);
            } else {
                b.set_next_kinematic_position(p);
            }
        }
    }

    /// The gripper follows `(v_lift, omega_pitch, v_close, omega_flex)`; closing is positive
    /// `v_close` (the opening shrinks); the cube gets a force `N(0, sigma)` per axis *(ref)*.
    pub fn before_step(
        &mut self,
        world: &mut PhysicsWorld,
        command: &[f64],
        applied: Applied,
    ) -> u32 {
        let dt = world.integration_parameters.dt as f64;
        let (squeeze, press) = self.squeeze(world, dt);
        let limit = self.grip_force_limit;
        self.gripper.stalled = squeeze >= limit;
        self.gripper.pressed = press >= limit;
        // Past the limit the soft fingers give way: the opening widens (and the tips rise) in
        // proportion to the excess force, so the force settles at the limit instead of at
        // whatever the kinematic parts' overlap with the cube makes it.
        let g = &mut self.gripper;
        let excess = (squeeze - limit).max(0.0);
        g.yield_joint(2, YIELD * dt * excess);
        // The tips turn out as well (their inward flex squeezes too), at the same speed at
        // their ends.
        g.yield_joint(3, -YIELD * dt * excess / self.tip.length);
        g.yield_joint(0, YIELD * dt * (press - limit).max(0.0));
        self.gripper.z_floor = -tip_bottom(&self.tip, self.gripper.pos[3]) + TABLE_CLEARANCE;
        // The closer the squeeze (or the press) to the limit, the slower the fingers close (or
        // the gripper comes down): the force approaches the limit instead of overshooting it by
        // a step's worth of the stiff contact.
        let ease = |force: f64| (1.0 - force / limit).clamp(0.0, 1.0);
        let (close, down) = (ease(squeeze), ease(press));
        // Closing is positive `v_close`, the opening shrinking.
        let cmd = [command[0], command[1], -command[2], command[3]];
        let flags = self.gripper.step(dt, cmd, close, down);
        self.place_parts(world, false);
        let object = &mut world.bodies[self.bodies.object];
        object.reset_forces(false);
        if let Applied::Force(f) = applied {
            object.add_force(Vector::new(f[0] as f32, f[1] as f32, f[2] as f32), true);
        }
        flags
    }

    /// The forces of the fingers and tips on the cube in the last step, N: the squeeze across
    /// the gripper (the smaller of the two sides' inward pushes along the gripper's x) and the
    /// press down (all parts' push along world -z).
    pub fn squeeze(&self, world: &PhysicsWorld, dt: f64) -> (f64, f64) {
        let object = self.bodies.object_collider;
        let pitch = self.gripper.pos[1];
        // The gripper's x in the world (see `part_poses`).
        let across = Vector::new(libm::cos(pitch) as f32, 0.0, -libm::sin(pitch) as f32);
        // The impulse on the cube from one part (the pair's impulse acts on its second collider).
        let on_object = |part: ColliderHandle| {
            world.contact_pair(part, object).map_or(Vector::ZERO, |p| {
                let i = p.total_impulse();
                if p.collider2 == object { i } else { -i }
            })
        };
        let [rf, lf, rt, lt] = self.part_colliders;
        let (r, l) = (on_object(rf) + on_object(rt), on_object(lf) + on_object(lt));
        let right = -r.dot(across);
        let left = l.dot(across);
        let press = -(r + l).z;
        (
            (right.min(left).max(0.0) as f64) / dt,
            (press.max(0.0) as f64) / dt,
        )
    }

    /// Stops the gripper at once.
    pub fn halt(&mut self) {
        self.gripper.halt();
    }

    pub fn fill_state(&self, s: &mut RobotState) {
        let g = &self.gripper;
        s.tool_pose = [0.0, 0.0, g.pos[0], 0.0, g.pos[1], 0.0];
        s.tool_twist = [0.0, 0.0, g.vel[0], 0.0, g.vel[1], 0.0];
        s.joints[..4].copy_from_slice(&g.pos);
        s.joint_velocities[..4].copy_from_slice(&g.vel);
    }
}
