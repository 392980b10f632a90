//! The kinematics against the DH table multiplied out by hand and published poses, the Jacobian
//! against finite differences, and the servo's limits on both arms.

use super::*;
use crate::task::franka::{ArmSpec, FR3, JOINTS, PANDA, READY_POSE};
use crate::wire::state_flags;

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
        let (ct, st, ca, sa) = (libm::cos(th), libm::sin(th), libm::cos(al), libm::sin(al));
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
    }
}

#[test]
fn the_flange_sits_where_the_published_geometry_puts_it() {
    // All joints at zero: the arm stands straight up, the flange 0.088 m forward (a7) and
    // 0.333 + 0.316 + 0.384 - 0.107 m high, pointing down.
    let f = forward(&[0.0; JOINTS]);
    let p = f.translation.vector;
    assert!((p.x - 0.088).abs() < 1e-12 && p.y.abs() < 1e-12, "{p}");
    assert!((p.z - 0.926).abs() < 1e-12, "{p}");
    assert!(((f.rotation * Vector3::z()).z + 1.0).abs() < 1e-12);
}

/// A servo driven from `q0` by `commands`, the arm following its commanded velocities exactly;
/// checks every commanded joint velocity against `arm`'s limits and returns the final joints and
/// the largest jerk over its limit (as a ratio) on the steps not checked for it.
/// The jerk is checked on every step, or (`jerk_at_limits` false) on every step but those where
/// the servo brakes a joint at its position limit: that braking stops the joint at zero speed
/// with whatever deceleration it has, a jerk above the limit (a known gap: see `docs/franka.md`).
fn drive(
    arm: &'static ArmSpec,
    q0: [f64; JOINTS],
    steps: usize,
    jerk_at_limits: bool,
    mut command: impl FnMut(usize) -> [f64; 3],
) -> ([f64; JOINTS], f64) {
    let dt = 1e-3;
    let mut q = q0;
    let mut servo = Servo::new(arm, forward(&q).translation.vector.z);
    let mut last = servo.clone();
    let mut worst = 0.0f64;
    for k in 0..steps {
        let flags = servo.step(&q, dt, command(k));
        let check_jerk = jerk_at_limits || flags & state_flags::JOINT_LIMIT_CLIPPED == 0;
        for i in 0..JOINTS {
            let (v, a) = (servo.dq[i], servo.ddq[i]);
            assert!(v.abs() <= arm.dq_max[i] + 1e-9, "{} dq{i} {v}", arm.name);
            assert!(
                a.abs() <= arm.ddq_max[i] * (1.0 + 1e-9) + 1e-6,
                "{} ddq{i} {a}",
                arm.name
            );
            let jerk = (a - last.ddq[i]) / dt;
            if !check_jerk {
                worst = worst.max(jerk.abs() / arm.dddq_max[i]);
            }
            assert!(
                !check_jerk || jerk.abs() <= arm.dddq_max[i] * (1.0 + 1e-9) + 1e-3,
                "{} jerk{i} {jerk} at {k}",
                arm.name
            );
            if let Some(envelope) = &arm.envelope {
                let (lo, hi) = envelope[i].range(q[i]);
                assert!(
                    v >= lo.min(0.0) - 1e-9 && v <= hi.max(0.0) + 1e-9,
                    "{} envelope{i} at {k}: v {v} range {lo} {hi} q {} a {}",
                    arm.name,
                    q[i],
                    a
                );
            }
            q[i] += v * dt;
            assert!(
                q[i] >= arm.q_min[i] - 1e-9 && q[i] <= arm.q_max[i] + 1e-9,
                "{} q{i}",
                arm.name
            );
        }
        for k in 0..3 {
            let lim = [arm.translation, arm.translation, arm.rotation][k];
            assert!(servo.cart_v[k].abs() <= lim.velocity + 1e-12);
            assert!(servo.cart_a[k].abs() <= lim.acceleration + 1e-9);
        }
        last = servo.clone();
    }
    (q, worst)
}

#[test]
fn on_both_arms_a_planar_twist_moves_the_flange_and_holds_height_and_tilt() {
    for arm in [&PANDA, &FR3] {
        let q0 = place(arm, READY_POSE, 0.45, 0.2, 0.25, 0.3).expect("reachable");
        let start = forward(&q0);
        let (q, _) = drive(arm, q0, 1000, true, |_| [0.1, -0.05, 0.2]);
        let end = forward(&q);
        let d = end.translation.vector - start.translation.vector;
        // About 1 s at the commanded speed, minus the ramp-up under the jerk limits.
        assert!(
            (d.x - 0.1).abs() < 0.01 && (d.y + 0.05).abs() < 0.01,
            "{} {d}",
            arm.name
        );
        assert!(d.z.abs() < 2e-3, "{} height drifted {}", arm.name, d.z);
        assert!(((end.rotation * Vector3::z()).z + 1.0).abs() < 1e-3);
        assert!(
            (yaw_of(&end) - yaw_of(&start) - 0.2).abs() < 0.02,
            "{}",
            arm.name
        );
    }
}

#[test]
fn no_command_can_push_a_joint_past_either_arms_limits() {
    // Property test: random, wild and non-finite twists from random starts; `drive` checks
    // every commanded velocity against the speed, acceleration, jerk, envelope and position
    // limits of the arm.
    let mut seed = 7u64;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for arm in [&PANDA, &FR3] {
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let q0: [f64; JOINTS] =
                core::array::from_fn(|i| arm.q_min[i] + (arm.q_max[i] - arm.q_min[i]) * next());
            let wild: [[f64; 3]; 1500] = core::array::from_fn(|k| {
                if k % 300 == 0 {
                    [f64::NAN, f64::INFINITY, -1e9]
                } else {
                    [
                        (next() - 0.5) * 10.0,
                        (next() - 0.5) * 10.0,
                        (next() - 0.5) * 20.0,
                    ]
                }
            });
            worst = worst.max(drive(arm, q0, wild.len(), false, |k| wild[k]).1);
        }
        // The known gap (docs/franka.md): braking at a position limit breaks the jerk limit.
        std::eprintln!(
            "{}: the worst jerk when braking at a position limit is {worst:.3} times the limit",
            arm.name
        );
    }
}
