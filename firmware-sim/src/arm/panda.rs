//! The Franka Panda: forward kinematics from the modified (Craig) DH table of
//! [`shared::task::franka`], the geometric Jacobian, and a Cartesian velocity interface that
//! turns a commanded twist into joint velocities by damped least squares, under Franka's
//! Cartesian and joint limits.

use nalgebra::{Matrix3, Matrix6, Matrix6x1, Rotation3, SMatrix, Translation3, Vector3, Vector6};
use shared::task::franka::{
    DDDQ_MAX, DDQ_MAX, DH, DQ_MAX, JOINTS, Q_MAX, Q_MIN, READY_POSE, ROTATION_LIMITS,
    TRANSLATION_LIMITS,
};
use shared::wire::state_flags;

/// A homogeneous transform.
pub type Transform = nalgebra::Isometry3<f64>;
/// The 6 x 7 geometric Jacobian: rows vx, vy, vz, wx, wy, wz.
pub type Jacobian = SMatrix<f64, 6, JOINTS>;

/// The transform of one modified-DH row: `RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`.
fn dh_transform(a: f64, d: f64, alpha: f64, theta: f64) -> Transform {
    let rx = Transform::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), alpha).into(),
    );
    let tx = Transform::translation(a, 0.0, 0.0);
    let rz = Transform::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), theta).into(),
    );
    let tz = Transform::translation(0.0, 0.0, d);
    rx * tx * rz * tz
}

/// The frames of joints 1 to 7 and the flange (index 7), in the base frame.
pub fn frames(q: &[f64; JOINTS]) -> [Transform; JOINTS + 1] {
    let mut out = [Transform::identity(); JOINTS + 1];
    let mut t = Transform::identity();
    for (i, row) in DH.iter().enumerate() {
        let theta = if i < JOINTS { q[i] } else { 0.0 };
        t *= dh_transform(row.a, row.d, row.alpha, theta);
        out[i] = t;
    }
    out
}

/// The flange pose in the base frame.
pub fn forward(q: &[f64; JOINTS]) -> Transform {
    frames(q)[JOINTS]
}

/// The geometric Jacobian of the flange: column `i` is `(z_i x (p - p_i), z_i)` with `z_i`
/// joint `i`'s axis (the z axis of its DH frame) and `p_i` its origin.
pub fn jacobian(q: &[f64; JOINTS]) -> Jacobian {
    let f = frames(q);
    let p = f[JOINTS].translation.vector;
    let mut j = Jacobian::zeros();
    for (i, frame) in f.iter().take(JOINTS).enumerate() {
        let z = frame.rotation * Vector3::z();
        let v = z.cross(&(p - frame.translation.vector));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    j
}

/// Damped least squares: `dq = J^T (J J^T + lambda^2 I)^-1 twist`. Well-behaved near
/// singularities (the damping trades accuracy for bounded joint speeds there).
pub fn damped_least_squares(j: &Jacobian, twist: &Vector6<f64>, lambda: f64) -> [f64; JOINTS] {
    let jjt: Matrix6<f64> = j * j.transpose() + Matrix6::identity() * (lambda * lambda);
    let y: Matrix6x1<f64> = match jjt.cholesky() {
        Some(c) => c.solve(twist),
        None => Matrix6x1::zeros(),
    };
    let dq = j.transpose() * y;
    core::array::from_fn(|i| dq[i])
}

/// Damping of the least-squares solve: small enough to track within 1 % away from
/// singularities, large enough to keep joint speeds bounded near them.
pub const DLS_DAMPING: f64 = 0.02;
/// Gain pulling the flange back to its working height and to pointing straight down, 1/s.
pub const HOLD_GAIN: f64 = 20.0;

/// The simulated arm: joint positions and velocities, integrated at 1 kHz from Cartesian
/// twist commands, with the tool held at a fixed height, pointing down.
#[derive(Clone, Debug, PartialEq)]
pub struct Panda {
    /// Joint positions, rad.
    pub q: [f64; JOINTS],
    /// Joint velocities, rad/s.
    pub dq: [f64; JOINTS],
    ddq: [f64; JOINTS],
    /// The rate-limited Cartesian command (vx, vy, wz) and its acceleration.
    cart_v: [f64; 3],
    cart_a: [f64; 3],
    /// The flange height held, m.
    pub hold_z: f64,
}

impl Panda {
    /// An arm at `q` (clamped into the joint limits), at rest, holding its current height.
    pub fn new(q: [f64; JOINTS]) -> Self {
        let q = core::array::from_fn(|i| q[i].clamp(Q_MIN[i], Q_MAX[i]));
        let hold_z = forward(&q).translation.vector.z;
        Panda {
            q,
            dq: [0.0; JOINTS],
            ddq: [0.0; JOINTS],
            cart_v: [0.0; 3],
            cart_a: [0.0; 3],
            hold_z,
        }
    }

    /// The arm at the ready pose.
    pub fn ready() -> Self {
        Panda::new(READY_POSE)
    }

    /// Moves the arm by inverse kinematics (Newton steps on the DLS solve) until the flange is at
    /// `(x, y, z)` with yaw `yaw`, pointing down; for resets. Returns whether it converged to
    /// 0.1 mm.
    pub fn place(&mut self, x: f64, y: f64, z: f64, yaw: f64) -> bool {
        self.hold_z = z;
        for _ in 0..500 {
            let f = forward(&self.q);
            let e = pose_error(&f, x, y, z, yaw);
            if e.fixed_rows::<3>(0).norm() < 1e-4 && e.fixed_rows::<3>(3).norm() < 1e-4 {
                self.dq = [0.0; JOINTS];
                self.ddq = [0.0; JOINTS];
                return true;
            }
            let dq = damped_least_squares(&jacobian(&self.q), &e, DLS_DAMPING);
            for i in 0..JOINTS {
                self.q[i] = (self.q[i] + 0.5 * dq[i]).clamp(Q_MIN[i], Q_MAX[i]);
            }
        }
        false
    }

    /// The flange pose.
    pub fn flange(&self) -> Transform {
        forward(&self.q)
    }

    /// One control step of `dt` seconds with commanded planar twist `(vx, vy, wz)`: the command is
    /// rate limited under Franka's Cartesian limits, turned into joint velocities (with height
    /// and orientation held), limited under the joint speed, acceleration, jerk and position
    /// limits, and integrated. Returns the [`state_flags`] bits of every clip.
    pub fn step(&mut self, dt: f64, command: [f64; 3]) -> u32 {
        let mut flags = 0;
        let limits = [TRANSLATION_LIMITS, TRANSLATION_LIMITS, ROTATION_LIMITS];
        for k in 0..3 {
            let (v, a) = limits[k].limit(dt, command[k], self.cart_v[k], self.cart_a[k]);
            if command[k].is_finite() && (v - command[k]).abs() > 1e-9 {
                flags |= state_flags::CARTESIAN_LIMIT_CLIPPED;
            }
            self.cart_v[k] = v;
            self.cart_a[k] = a;
        }
        let f = self.flange();
        let p = f.translation.vector;
        let hold = pose_error(&f, p.x, p.y, self.hold_z, yaw_of(&f));
        let twist = Vector6::new(
            self.cart_v[0],
            self.cart_v[1],
            HOLD_GAIN * hold[2],
            HOLD_GAIN * hold[3],
            HOLD_GAIN * hold[4],
            self.cart_v[2],
        );
        let wanted = damped_least_squares(&jacobian(&self.q), &twist, DLS_DAMPING);
        // Joint speed: scale the whole vector down so the motion keeps its direction.
        let scale = (0..JOINTS)
            .map(|i| DQ_MAX[i] / wanted[i].abs().max(1e-300))
            .fold(1.0f64, f64::min);
        if scale < 1.0 {
            flags |= state_flags::JOINT_LIMIT_CLIPPED;
        }
        for i in 0..JOINTS {
            let target = wanted[i] * scale.min(1.0);
            // Jerk, then acceleration, then speed.
            let track = |dq: f64, ddq: f64| {
                let jerk = (((target - dq) / dt - ddq) / dt).clamp(-DDDQ_MAX[i], DDDQ_MAX[i]);
                let acc = (ddq + jerk * dt).clamp(-DDQ_MAX[i], DDQ_MAX[i]);
                (dq + acc * dt).clamp(-DQ_MAX[i], DQ_MAX[i])
            };
            let mut v = track(self.dq[i], self.ddq[i]);
            // Position: if the joint could no longer stop before its limit from where this step
            // would leave it (braking under the jerk and acceleration limits), brake instead.
            let a = (v - self.dq[i]) / dt;
            let next = self.q[i] + v * dt;
            let over_hi = v > 0.0 && stopping_distance(v, a, i) > Q_MAX[i] - next;
            let over_lo = v < 0.0 && stopping_distance(-v, -a, i) > next - Q_MIN[i];
            if over_hi || over_lo {
                flags |= state_flags::JOINT_LIMIT_CLIPPED;
                let sign = if over_hi { 1.0 } else { -1.0 };
                let acc = (self.ddq[i] - sign * DDDQ_MAX[i] * dt).clamp(-DDQ_MAX[i], DDQ_MAX[i]);
                let braked = self.dq[i] + acc * dt;
                // Braking never reverses the joint: it stops at zero.
                v = if sign * braked < 0.0 { 0.0 } else { braked };
            }
            let next = self.q[i] + v * dt;
            if next < Q_MIN[i] || next > Q_MAX[i] {
                // Last resort (not reached when the braking above works): stop at the limit.
                flags |= state_flags::JOINT_LIMIT_CLIPPED;
                v = (next.clamp(Q_MIN[i], Q_MAX[i]) - self.q[i]) / dt;
            }
            self.ddq[i] = (v - self.dq[i]) / dt;
            self.dq[i] = v;
            self.q[i] = (self.q[i] + v * dt).clamp(Q_MIN[i], Q_MAX[i]);
        }
        flags
    }

    /// Stops every joint at once (the communication reflex: Franka brakes).
    pub fn halt(&mut self) {
        self.dq = [0.0; JOINTS];
        self.ddq = [0.0; JOINTS];
        self.cart_v = [0.0; 3];
        self.cart_a = [0.0; 3];
    }

    /// The flange twist `J dq`.
    pub fn twist(&self) -> Vector6<f64> {
        let dq = nalgebra::SVector::<f64, JOINTS>::from_column_slice(&self.dq);
        jacobian(&self.q) * dq
    }
}

/// How far joint `i` travels before it stops, moving at `v > 0` with acceleration `a`, when it
/// brakes at once: jerk `-J` until the acceleration reaches `-A`, then `-A` until it stops
/// (`J`, `A` its jerk and acceleration limits).
fn stopping_distance(v: f64, a: f64, i: usize) -> f64 {
    let (j, amax) = (DDDQ_MAX[i], DDQ_MAX[i]);
    let t1 = ((a + amax) / j).max(0.0);
    // The velocity under the jerk ramp: v + a t - j t^2 / 2; it reaches 0 at t*.
    let t_stop = (a + (a * a + 2.0 * j * v).max(0.0).sqrt()) / j;
    let dist = |t: f64| v * t + a * t * t / 2.0 - j * t * t * t / 6.0;
    if t_stop <= t1 {
        dist(t_stop)
    } else {
        let v1 = v + a * t1 - j * t1 * t1 / 2.0;
        dist(t1) + v1 * v1 / (2.0 * amax)
    }
}

/// Yaw of a flange pointing down: the heading of its x axis in the base's (x, y) plane.
pub fn yaw_of(f: &Transform) -> f64 {
    let x = f.rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// The flange orientation pointing straight down with yaw `yaw`: x axis at heading `yaw`,
/// z axis along -z of the base.
pub fn down_rotation(yaw: f64) -> Matrix3<f64> {
    let (c, s) = (yaw.cos(), yaw.sin());
    Matrix3::new(c, s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0)
}

/// The 6-D error (position, then rotation as axis times angle) from `f` to the pose at
/// `(x, y, z)` pointing down with yaw `yaw`.
pub fn pose_error(f: &Transform, x: f64, y: f64, z: f64, yaw: f64) -> Vector6<f64> {
    let p = f.translation.vector;
    let r_des = Rotation3::from_matrix_unchecked(down_rotation(yaw));
    let r_err = r_des * f.rotation.to_rotation_matrix().inverse();
    let mut w = r_err.scaled_axis();
    if !w.iter().all(|v| v.is_finite()) {
        // Within rounding of the identity the matrix's trace can exceed 3 and its angle (an
        // arccosine) is NaN; the quaternion's angle is robust there (found holding at rest).
        w = nalgebra::UnitQuaternion::from_rotation_matrix(&r_err).scaled_axis();
    }
    Vector6::new(x - p.x, y - p.y, z - p.z, w.x, w.y, w.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Forward kinematics written out independently: the standard homogeneous matrix of a
    /// modified-DH link, multiplied out with plain arrays.
    fn fk_by_hand(q: &[f64; 7]) -> [[f64; 4]; 4] {
        let rows = [
            (0.0, 0.333, 0.0),
            (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
            (0.0, 0.316, std::f64::consts::FRAC_PI_2),
            (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
            (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
            (0.0, 0.0, std::f64::consts::FRAC_PI_2),
            (0.088, 0.0, std::f64::consts::FRAC_PI_2),
            (0.0, 0.107, 0.0),
        ];
        let mut t = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for (i, (a, d, al)) in rows.into_iter().enumerate() {
            let th: f64 = if i < 7 { q[i] } else { 0.0 };
            let (ct, st, ca, sa) = (th.cos(), th.sin(), f64::cos(al), f64::sin(al));
            let m = [
                [ct, -st, 0.0, a],
                [st * ca, ct * ca, -sa, -d * sa],
                [st * sa, ct * sa, ca, d * ca],
                [0.0, 0.0, 0.0, 1.0],
            ];
            let mut r = [[0.0; 4]; 4];
            for (r_row, t_row) in r.iter_mut().zip(&t) {
                for (c, r_rc) in r_row.iter_mut().enumerate() {
                    *r_rc = (0..4).map(|k| t_row[k] * m[k][c]).sum();
                }
            }
            t = r;
        }
        t
    }

    const CONFIGS: [[f64; 7]; 4] = [
        READY_POSE,
        [0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0],
        [0.5, -0.3, 0.2, -2.0, 0.4, 1.9, -0.7],
        [-1.2, 0.8, -0.9, -1.1, 1.5, 2.5, 2.0],
    ];

    #[test]
    fn forward_kinematics_matches_the_dh_table_multiplied_by_hand() {
        for q in CONFIGS {
            let f = forward(&q);
            let m = f.to_homogeneous();
            let h = fk_by_hand(&q);
            for r in 0..3 {
                for c in 0..4 {
                    assert!((m[(r, c)] - h[r][c]).abs() < 1e-12, "{q:?} ({r},{c})");
                }
            }
        }
        // Franka's ready pose puts the flange at about (0.307, 0, 0.590), pointing down.
        let f = forward(&READY_POSE);
        let p = f.translation.vector;
        assert!(
            (p.x - 0.3069).abs() < 1e-3 && p.y.abs() < 1e-9 && (p.z - 0.5903).abs() < 1e-3,
            "{p}"
        );
        let z = f.rotation * Vector3::z();
        assert!((z.z + 1.0).abs() < 1e-9, "{z}");
    }

    #[test]
    fn jacobian_matches_finite_differences_of_forward_kinematics() {
        let h = 1e-6;
        for q in CONFIGS {
            let j = jacobian(&q);
            let f0 = forward(&q);
            for i in 0..JOINTS {
                let mut qp = q;
                qp[i] += h;
                let mut qm = q;
                qm[i] -= h;
                let (fp, fm) = (forward(&qp), forward(&qm));
                let dv = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
                let dr = (fp.rotation * fm.rotation.inverse()).scaled_axis() / (2.0 * h);
                for k in 0..3 {
                    assert!((j[(k, i)] - dv[k]).abs() < 1e-6, "v {q:?} joint {i}");
                    assert!((j[(k + 3, i)] - dr[k]).abs() < 1e-6, "w {q:?} joint {i}");
                }
            }
            let _ = f0;
        }
    }

    #[test]
    fn a_planar_twist_moves_the_flange_and_holds_height_and_tilt() {
        let mut arm = Panda::ready();
        assert!(arm.place(0.45, 0.2, 0.25, 0.3));
        let start = arm.flange();
        for _ in 0..1000 {
            arm.step(1e-3, [0.1, -0.05, 0.2]);
        }
        let end = arm.flange();
        let d = end.translation.vector - start.translation.vector;
        // About 1 s at the commanded speed, minus the ramp-up under the jerk limits.
        assert!((d.x - 0.1).abs() < 0.01 && (d.y + 0.05).abs() < 0.01, "{d}");
        assert!(d.z.abs() < 2e-3, "height drifted {}", d.z);
        assert!(((end.rotation * Vector3::z()).z + 1.0).abs() < 1e-3);
        assert!((yaw_of(&end) - yaw_of(&start) - 0.2).abs() < 0.02);
    }

    #[test]
    fn no_command_can_push_a_joint_past_its_limits() {
        // Property test: random, wild and non-finite twists from random starts.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20 {
            let q0: [f64; 7] = core::array::from_fn(|i| Q_MIN[i] + (Q_MAX[i] - Q_MIN[i]) * next());
            let mut arm = Panda::new(q0);
            let mut last = arm.clone();
            for k in 0..1500 {
                let cmd = if k % 300 == 0 {
                    [f64::NAN, f64::INFINITY, -1e9]
                } else {
                    [
                        (next() - 0.5) * 10.0,
                        (next() - 0.5) * 10.0,
                        (next() - 0.5) * 20.0,
                    ]
                };
                arm.step(1e-3, cmd);
                for i in 0..JOINTS {
                    assert!(
                        arm.q[i] >= Q_MIN[i] && arm.q[i] <= Q_MAX[i],
                        "q{i} {}",
                        arm.q[i]
                    );
                    assert!(arm.dq[i].abs() <= DQ_MAX[i] + 1e-9, "dq{i} {}", arm.dq[i]);
                    let acc = (arm.dq[i] - last.dq[i]) / 1e-3;
                    assert!(
                        acc.abs() <= DDQ_MAX[i] * (1.0 + 1e-9) + 1e-6,
                        "ddq{i} {acc}"
                    );
                }
                for k in 0..3 {
                    let lim = [TRANSLATION_LIMITS, TRANSLATION_LIMITS, ROTATION_LIMITS][k];
                    assert!(arm.cart_v[k].abs() <= lim.velocity + 1e-12);
                    assert!(arm.cart_a[k].abs() <= lim.acceleration + 1e-9);
                }
                last = arm.clone();
            }
        }
    }
}
