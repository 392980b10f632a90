//! rapier (f32, glam) to wire (f64 arrays) conversions.

use rapier3d::math::{Pose, Rotation};
use rapier3d::prelude::RigidBody;

/// Roll, pitch, yaw (rad) of a rotation, with `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn roll_pitch_yaw(r: &Rotation) -> [f64; 3] {
    let (yaw, pitch, roll) = r.to_euler(rapier3d::glamx::EulerRot::ZYX);
    [roll as f64, pitch as f64, yaw as f64]
}

/// `[x, y, z, roll, pitch, yaw]`.
pub fn pose(p: &Pose) -> [f64; 6] {
    let t = p.translation;
    let [r, pi, y] = roll_pitch_yaw(&p.rotation);
    [t.x as f64, t.y as f64, t.z as f64, r, pi, y]
}

/// `[vx, vy, vz, wx, wy, wz]`.
pub fn twist(b: &RigidBody) -> [f64; 6] {
    let (v, w) = (b.linvel(), b.angvel());
    [
        v.x as f64, v.y as f64, v.z as f64, w.x as f64, w.y as f64, w.z as f64,
    ]
}
