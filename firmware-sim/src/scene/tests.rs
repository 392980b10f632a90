//! Scene behaviour: determinism, geometry against the formulas of docs/tasks.md, physics sanity.

use super::*;
use shared::task::geometry::{Basket, VTool};
use shared::wire::state_flags;

fn random_morphology(task: TaskId, rng: &mut Rng) -> Morphology {
    loop {
        let v: Vec<f64> = task
            .spec()
            .morphology
            .iter()
            .map(|p| rng.uniform(p.lower, p.upper))
            .collect();
        if let Ok(m) = Morphology::new(task, &v) {
            return m;
        }
    }
}

fn bits(s: &RobotState) -> Vec<u64> {
    s.tool_pose
        .iter()
        .chain(&s.tool_twist)
        .chain(&s.object_pose)
        .chain(&s.object_twist)
        .chain(&s.goal)
        .chain(&s.joints)
        .map(|v| v.to_bits())
        .collect()
}

/// Drives a scene with a fixed, varied command sequence and returns the final state.
fn run(config: SceneConfig, steps: u32) -> RobotState {
    let mut scene = Scene::new(config).unwrap();
    for k in 0..steps {
        let t = k as f64 * 0.01;
        let a = [
            libm::sin(t),
            libm::cos(1.3 * t),
            libm::sin(0.7 * t),
            libm::cos(0.3 * t),
        ];
        let cmd: Vec<f64> = scene
            .config
            .task()
            .spec()
            .actions
            .iter()
            .zip(a)
            .map(|(s, a)| s.scale * a)
            .collect();
        scene.set_command(&cmd);
        scene.step();
    }
    scene.state()
}

#[test]
fn same_config_and_commands_give_bit_identical_states() {
    for task in TaskId::ALL {
        for fidelity in [Fidelity::Kinematic, Fidelity::Arm] {
            for seed in 0..3 {
                let mut rng = Rng::new(seed);
                let mut config = SceneConfig::new(
                    random_morphology(task, &mut rng),
                    ShapeId(seed as u8 % 2),
                    seed,
                );
                config.fidelity = fidelity;
                let a = run(config.clone(), 600);
                let b = run(config.clone(), 600);
                assert_eq!(bits(&a), bits(&b), "{task} {fidelity} seed {seed}");
                let other = run(
                    SceneConfig {
                        seed: seed + 100,
                        ..config
                    },
                    600,
                );
                assert_ne!(
                    bits(&a),
                    bits(&other),
                    "{task} {fidelity}: the seed must matter"
                );
            }
        }
    }
}

#[test]
fn scoops_two_fidelities_are_one_world() {
    // Scoop's training physics steps at the arm's 1 ms and its gripper follows commands under
    // the same joint limits in both: the same config and commands give the same bits.
    let mut rng = Rng::new(11);
    for seed in 0..3 {
        let config = SceneConfig::new(random_morphology(TaskId::Scoop, &mut rng), ShapeId(0), seed);
        let arm = SceneConfig {
            fidelity: Fidelity::Arm,
            ..config.clone()
        };
        assert_eq!(bits(&run(config, 600)), bits(&run(arm, 600)), "seed {seed}");
    }
}

/// The segment a centred cuboid of the compound covers along its local x, in the tool frame.
fn segments(scene: &Scene) -> Vec<[[f64; 2]; 2]> {
    let tool_collider = each_task!(&scene.task, t => t.bodies).tool_collider;
    let compound = scene.world.colliders[tool_collider]
        .shape()
        .as_compound()
        .expect("tools are compounds");
    compound
        .shapes()
        .iter()
        .map(|(pose, shape)| {
            let hx = shape.as_cuboid().unwrap().half_extents.x;
            let ends = [-hx, hx].map(|x| pose.transform_point(Vector::new(x, 0.0, 0.0)));
            ends.map(|p| [p.x as f64, p.y as f64])
        })
        .collect()
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4
}

#[test]
fn tool_plates_follow_the_formulas_for_sampled_morphologies() {
    let mut rng = Rng::new(42);
    for _ in 0..20 {
        let m = random_morphology(TaskId::Catch, &mut rng);
        let b = Basket::from_values(m.values());
        let segs = segments(&Scene::new(SceneConfig::new(m, ShapeId(0), 1)).unwrap());
        let half_t = 0.25;
        assert!(close(segs[0][0], [0.0, -half_t]) && close(segs[0][1], [b.d0, -half_t]));
        assert!(
            close(segs[1][0], [b.d0, 0.0]) && close(segs[1][1], b.right_tip()),
            "{segs:?}"
        );
        assert!(
            close(segs[2][0], [0.0, 0.0]) && close(segs[2][1], b.left_tip()),
            "{segs:?}"
        );

        let m = random_morphology(TaskId::VPush, &mut rng);
        let v = VTool::from_values(m.values());
        let segs = segments(&Scene::new(SceneConfig::new(m, ShapeId(0), 1)).unwrap());
        let tips = v.tips();
        for (seg, tip) in segs.iter().zip(tips) {
            assert!(
                close(seg[0], [0.0, 0.0]) && close(seg[1], tip),
                "{seg:?} vs {tip:?}"
            );
        }
    }
}

#[test]
fn a_falling_catch_object_follows_the_ballistic_formula_until_contact() {
    let m = Morphology::midpoint(TaskId::Catch);
    let mut scene = Scene::new(SceneConfig::new(m, ShapeId(0), 5).sigma(0.0)).unwrap();
    let s0 = scene.state();
    let (x0, y0, vx) = (s0.object_pose[0], s0.object_pose[1], s0.object_twist[0]);
    let dt = scene.dt();
    let g = shared::task::GRAVITY;
    for n in 1..=150u32 {
        scene.step();
        let s = scene.state();
        let t = n as f64 * dt;
        // Symplectic Euler (rapier's integrator, with its substeps) lags the continuous
        // parabola by at most g dt t / 2.
        let y_continuous = y0 - g * t * t / 2.0;
        let lag = y_continuous - s.object_pose[1];
        assert!(
            (-1e-3..=g * dt * t / 2.0 + 1e-3).contains(&lag),
            "step {n}: lag {lag}"
        );
        assert!(
            (s.object_pose[0] - (x0 + vx * t)).abs() < 1e-3,
            "step {n}: x {} vs {}",
            s.object_pose[0],
            x0 + vx * t
        );
    }
}

#[test]
fn a_square_dropped_on_the_table_comes_to_rest_at_its_half_side_above_it() {
    let m = Morphology::midpoint(TaskId::Catch);
    let mut scene = Scene::new(SceneConfig::new(m, ShapeId(1), 2).sigma(0.0)).unwrap();
    scene.step_n(600);
    let s = scene.state();
    let speed = s.object_twist[0].hypot(s.object_twist[1]);
    assert!(
        (s.object_pose[1] - (4.5 + 3.0)).abs() < 0.05,
        "y {}",
        s.object_pose[1]
    );
    // z is put back to 0 before every step, so what one step's solver noise adds is all there is.
    assert!(
        s.object_pose[2].abs() < 1e-6,
        "left the plane: z {}",
        s.object_pose[2]
    );
    assert!(speed < 0.05, "still moving at {speed}");
}

#[test]
fn a_vpush_object_rests_on_the_plane_and_the_tool_pushes_it() {
    let m = Morphology::midpoint(TaskId::VPush);
    let mut scene = Scene::new(SceneConfig::new(m, ShapeId(0), 3).sigma(0.0)).unwrap();
    scene.step_n(240);
    let s = scene.state();
    assert!(
        (s.object_pose[2] - 0.05).abs() < 2e-3,
        "z {}",
        s.object_pose[2]
    );
    let start = [s.object_pose[0], s.object_pose[1]];
    let mut touched = false;
    for _ in 0..(4 * 240) {
        let s = scene.state();
        touched |= s.flags & state_flags::CONTACT != 0;
        let (dx, dy) = (
            s.object_pose[0] - s.tool_pose[0],
            s.object_pose[1] - s.tool_pose[1],
        );
        let d = dx.hypot(dy);
        scene.set_command(&[0.5 * dx / d, 0.5 * dy / d, 0.0]);
        scene.step();
    }
    let s = scene.state();
    let moved = (s.object_pose[0] - start[0]).hypot(s.object_pose[1] - start[1]);
    assert!(touched, "the tool never touched the object");
    assert!(moved > 0.3, "object moved only {moved} m");
}

#[test]
fn disturbance_moves_a_resting_object_and_zero_sigma_does_not() {
    let m = Morphology::midpoint(TaskId::VPush);
    let drift = |sigma: f64| {
        let mut scene =
            Scene::new(SceneConfig::new(m.clone(), ShapeId(1), 4).sigma(sigma)).unwrap();
        let a = scene.state();
        scene.step_n(480);
        let b = scene.state();
        (b.object_pose[0] - a.object_pose[0]).hypot(b.object_pose[1] - a.object_pose[1])
    };
    assert!(drift(0.0) < 1e-4);
    // 5 N of noise against 0.25 N of friction on a 0.05 kg object.
    assert!(drift(5.0) > 0.01);
}

#[test]
fn both_fidelities_meet_the_same_disturbance_impulses_at_the_same_instants() {
    // The training world steps at the task's physics step, the HIL world every 1 ms; the
    // object's disturbance is a property of simulated time, so for the same seed both have
    // applied the same impulse whenever both have simulated the same time.
    for task in TaskId::ALL {
        let m = Morphology::midpoint(task);
        let interval = task.spec().disturbance.interval;
        let mut scenes = [Fidelity::Kinematic, Fidelity::Arm].map(|f| {
            let mut c = SceneConfig::new(m.clone(), ShapeId(0), 11);
            c.fidelity = f;
            Scene::new(c).unwrap()
        });
        let mut compared = 0;
        // Checkpoints on whole multiples of 50 ms (of both step lengths for every task).
        for checkpoint in 1..=10u32 {
            let t = checkpoint as f64 * 0.05;
            for s in &mut scenes {
                let target = (t / s.dt()).round() as u64;
                while s.steps < target {
                    s.step();
                }
            }
            let [a, b] = [&scenes[0], &scenes[1]].map(|s| s.disturbance_impulse());
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
                    "{task} at {t} s ({interval} s draws): {a:?} vs {b:?}"
                );
            }
            assert!(a[0] != 0.0, "{task}: no disturbance by {t} s");
            compared += 1;
        }
        assert_eq!(compared, 10);
    }
}

#[test]
fn the_basket_stops_at_the_world_bounds() {
    let m = Morphology::midpoint(TaskId::Catch);
    let mut scene = Scene::new(SceneConfig::new(m, ShapeId(0), 1)).unwrap();
    scene.set_command(&[20.0]);
    let mut clipped = false;
    for _ in 0..120 {
        scene.step();
        let s = scene.state();
        clipped |= s.flags & state_flags::JOINT_LIMIT_CLIPPED != 0;
        assert!(s.joints[0] <= 40.0 + 1e-6);
    }
    assert!(clipped);
}

#[test]
fn bad_configs_are_errors() {
    let m = Morphology::midpoint(TaskId::VPush);
    assert!(matches!(
        Scene::new(SceneConfig::new(m.clone(), ShapeId(2), 0)),
        Err(SceneError::UnknownShape { shape: 2, .. })
    ));
    assert!(matches!(
        Scene::new(SceneConfig::new(m.clone(), ShapeId(0), 0).sigma(f64::NAN)),
        Err(SceneError::BadSigma(_))
    ));
    let scoop = Morphology::midpoint(TaskId::Scoop);
    assert!(matches!(
        Scene::new(SceneConfig::new(scoop, ShapeId(11), 0)),
        Err(SceneError::UnknownShape { count: 11, .. })
    ));
}

#[test]
fn u_tool_plates_follow_the_formulas_for_sampled_morphologies() {
    use shared::task::geometry::UTool;
    let mut rng = Rng::new(8);
    for _ in 0..20 {
        let m = random_morphology(TaskId::PandaUPush, &mut rng);
        let u = UTool::from_values(m.values());
        let [apex, knee, tip] = u.upper_polyline();
        let mirror = |p: [f64; 2]| [p[0], -p[1]];
        let mut want = std::vec![
            [apex, knee],
            [knee, tip],
            [mirror(apex), mirror(knee)],
            [mirror(knee), mirror(tip)]
        ];
        if u.l2 < 1e-4 {
            want.retain(|s| s[0] != knee && s[0] != mirror(knee));
        }
        let segs = segments(&Scene::new(SceneConfig::new(m, ShapeId(0), 1)).unwrap());
        assert_eq!(segs.len(), want.len());
        for (seg, w) in segs.iter().zip(&want) {
            assert!(
                close(seg[0], w[0]) && close(seg[1], w[1]),
                "{seg:?} vs {w:?}"
            );
        }
    }
}

#[test]
fn scoop_tip_segments_follow_the_arc() {
    use shared::task::geometry::ScoopTip;
    let mut rng = Rng::new(9);
    for _ in 0..10 {
        let m = random_morphology(TaskId::Scoop, &mut rng);
        let tip = ScoopTip::from_values(m.values());
        let scene = Scene::new(SceneConfig::new(m, ShapeId(0), 1)).unwrap();
        let tip_collider = each_task!(&scene.task, t => t.bodies).tool_collider;
        let compound = scene.world.colliders[tip_collider]
            .shape()
            .as_compound()
            .unwrap();
        let pts = tip.polyline(0.0, 0.0);
        for (k, (pose, shape)) in compound.shapes().iter().enumerate() {
            let hx = shape.as_cuboid().unwrap().half_extents.x;
            let ends = [-hx, hx].map(|x| pose.transform_point(Vector::new(x, 0.0, 0.0)));
            for (e, p) in ends.iter().zip([pts[k], pts[k + 1]]) {
                assert!(
                    (e.x as f64 - p[0]).abs() < 1e-5 && (e.z as f64 - p[1]).abs() < 1e-5,
                    "segment {k}"
                );
            }
        }
    }
}

#[test]
fn upush_objects_rest_on_the_table_and_the_tool_pushes_them_at_both_fidelities() {
    for fidelity in [Fidelity::Kinematic, Fidelity::Arm] {
        for shape in 0..5u8 {
            let mut config =
                SceneConfig::new(Morphology::midpoint(TaskId::PandaUPush), ShapeId(shape), 11)
                    .sigma(0.0);
            config.fidelity = fidelity;
            let mut scene = Scene::new(config).unwrap();
            scene.step_n(200);
            let s = scene.state();
            assert!(
                (s.object_pose[2] - 0.032).abs() < 2e-3,
                "{fidelity:?} shape {shape}: z {}",
                s.object_pose[2]
            );
            let start = [s.object_pose[0], s.object_pose[1]];
            let tool_z = s.tool_pose[2];
            let mut touched = false;
            for _ in 0..3000 {
                let s = scene.state();
                touched |= s.flags & state_flags::CONTACT != 0;
                let (dx, dy) = (
                    s.object_pose[0] - s.tool_pose[0],
                    s.object_pose[1] - s.tool_pose[1],
                );
                let d = dx.hypot(dy);
                scene.set_command(&[0.15 * dx / d, 0.15 * dy / d, 0.0]);
                scene.step();
            }
            let s = scene.state();
            let moved = (s.object_pose[0] - start[0]).hypot(s.object_pose[1] - start[1]);
            assert!(
                touched && moved > 0.05,
                "{fidelity:?} shape {shape}: moved {moved}"
            );
            assert!(
                (s.tool_pose[2] - tool_z).abs() < 5e-3,
                "{fidelity:?}: tool height drifted"
            );
        }
    }
}

#[test]
fn the_arm_fidelity_reports_joints_inside_their_limits() {
    let mut config = SceneConfig::new(Morphology::midpoint(TaskId::PandaUPush), ShapeId(0), 2);
    config.fidelity = Fidelity::Arm;
    let mut scene = Scene::new(config).unwrap();
    scene.set_command(&[0.2, 0.2, 1.0]);
    for _ in 0..3000 {
        scene.step();
        let s = scene.state();
        assert!(shared::task::joints::inside_limits(
            TaskId::PandaUPush.spec().joints,
            &s.joints
        ));
    }
}

#[test]
fn a_scripted_scoop_lifts_the_cube() {
    // Hooked tips: 0.05 m bent by 40 per m (2 rad). Lower from the start above the cube to the
    // floor, close and turn the tips in under the cube, then lift: a sanity check that the
    // world can do the task. The cube ends on the tips' cradle, not squeezed.
    let m = Morphology::new(TaskId::Scoop, &[0.05, 40.0]).unwrap();
    let mut scene = Scene::new(SceneConfig::new(m, ShapeId(5), 3).sigma(0.0)).unwrap();
    lower_to_the_table(&mut scene);
    scene.set_command(&[0.0, 0.0, 0.1, 3.0]);
    scene.step_n(500);
    let before = scene.state().object_pose[2];
    scene.set_command(&[0.2, 0.0, 0.0, 0.0]);
    scene.step_n(400);
    let after = scene.state().object_pose[2];
    let Task::Scoop(s) = &scene.task else {
        unreachable!()
    };
    let (squeeze, _) = s.squeeze(&scene.world, scene.dt());
    assert!(
        squeeze < 0.5 * super::scoop::GRIP_FORCE_LIMIT,
        "the cube rides on the tips, not in a pinch: squeeze {squeeze} N"
    );
    // The task's own threshold: a world in which a scripted scoop cannot reach it could not
    // show a learnt one reaching it either.
    let lift = shared::task::scoop::SUCCESS_LIFT;
    assert!(
        after - before >= lift,
        "cube rose only {} m (from {before}), the task needs {lift} m",
        after - before
    );
}

/// Lowers a Scoop gripper from its start above the cube until the tips stop just above the
/// table, opening the fingers and turning the tips out on the way so they pass beside the cube
/// (0.3 s at the fastest descent covers the start's height).
fn lower_to_the_table(scene: &mut Scene) {
    let a = TaskId::Scoop.spec().actions;
    let (down, open, out) = (
        a[0].limits.velocity,
        a[2].limits.velocity,
        a[3].limits.velocity,
    );
    scene.set_command(&[-down, 0.0, -open, -out]);
    scene.step_n(300);
}

/// The deepest overlap between a Scoop gripper's parts and the cube, m (0 when apart).
fn scoop_overlap(scene: &Scene) -> f64 {
    let Task::Scoop(scoop) = &scene.task else {
        panic!("not a Scoop scene")
    };
    let w = &scene.world;
    let cube = &w.colliders[scoop.bodies.object_collider];
    let depth = |pose: &Pose, shape: &dyn rapier3d::parry::shape::Shape| {
        rapier3d::parry::query::contact(pose, shape, cube.position(), cube.shape(), 0.0)
            .unwrap()
            .map_or(0.0, |c| -c.dist as f64)
    };
    scoop
        .part_colliders
        .iter()
        .flat_map(|&h| {
            let part = &w.colliders[h];
            let at = *part.position();
            match part.shape().as_compound() {
                Some(c) => c
                    .shapes()
                    .iter()
                    .map(|(p, s)| depth(&(at * *p), s.as_ref()))
                    .collect(),
                None => std::vec![depth(&at, part.shape())],
            }
        })
        .fold(0.0, f64::max)
}

/// Closes the gripper of `scene` at full speed for 1 s: the deepest overlap with the cube, the
/// steps the gripper spent stalled, the squeeze and the overlap at the end.
fn close_on_the_cube(mut scene: Scene) -> (f64, u32, f64, f64) {
    lower_to_the_table(&mut scene);
    let close = TaskId::Scoop.spec().actions[2].limits.velocity;
    scene.set_command(&[0.0, 0.0, close, 0.0]);
    let (mut deepest, mut stalled) = (0.0f64, 0);
    for _ in 0..1000 {
        scene.step();
        deepest = deepest.max(scoop_overlap(&scene));
        let Task::Scoop(s) = &scene.task else {
            unreachable!()
        };
        stalled += s.gripper.stalled as u32;
    }
    let Task::Scoop(s) = &scene.task else {
        unreachable!()
    };
    let end = scoop_overlap(&scene);
    (deepest, stalled, s.squeeze(&scene.world, scene.dt()).0, end)
}

/// `-- --nocapture` prints the overlaps of the Scoop world as built, with rapier's default
/// contact softness, and without the force limit (the figures of `scene::scoop`'s docs).
#[test]
fn the_scoop_fingers_stall_at_the_grip_force_limit_instead_of_passing_into_the_cube() {
    // The least curved tips round the smallest and the largest cube.
    let m = Morphology::new(TaskId::Scoop, &[0.03, 10.0]).unwrap();
    for shape in [0u8, 10] {
        let build =
            || Scene::new(SceneConfig::new(m.clone(), ShapeId(shape), 3).sigma(0.0)).unwrap();
        let (deepest, stalled, squeeze, end) = close_on_the_cube(build());
        let mut soft = build();
        soft.world.integration_parameters.contact_softness =
            rapier3d::prelude::SpringCoefficients::contact_defaults();
        let (soft_deepest, ..) = close_on_the_cube(soft);
        let mut unlimited = build();
        let Task::Scoop(s) = &mut unlimited.task else {
            unreachable!()
        };
        s.grip_force_limit = f64::INFINITY;
        let (unlimited_deepest, ..) = close_on_the_cube(unlimited);
        eprintln!(
            "shape {shape}: overlap {:.2} mm at most and {:.2} mm at the end as built (squeeze \
             {squeeze:.2} N), {:.2} mm with rapier's default contacts, {:.2} mm without the \
             force limit",
            deepest * 1e3,
            end * 1e3,
            soft_deepest * 1e3,
            unlimited_deepest * 1e3
        );
        assert!(
            stalled > 100,
            "shape {shape}: stalled in {stalled} of 1000 steps"
        );
        assert!(deepest < 1e-3, "shape {shape}: overlap {deepest} m");
        assert!(end < 0.5e-3, "shape {shape}: overlap {end} m at the end");
        // The fingers slow as the squeeze nears the limit and give way past it: it settles there.
        let limit = super::scoop::GRIP_FORCE_LIMIT;
        assert!(
            (squeeze / limit - 1.0).abs() < 0.2,
            "shape {shape}: squeeze {squeeze} N, limit {limit} N"
        );
        // Both measures are needed: either alone lets the fingers ten times deeper into the cube.
        assert!(
            soft_deepest > 10.0 * deepest,
            "shape {shape}: {soft_deepest} m"
        );
        assert!(
            unlimited_deepest > 10.0 * deepest,
            "shape {shape}: {unlimited_deepest} m"
        );
    }
}

/// Panda-UPush's training tool stops turning where the arm stops, from the start pose and from
/// wherever it has slid to: each plan (a slide, then 20 s of turning one way) run in the training
/// fidelity and in the arm's ends with the tool turned alike (to within 0.02 rad; 1 mrad measured,
/// the servo's braking before its joint limits against the clamp at them) and at the same place
/// (to within 2 mm), and flags the stop. The reach moves with the tool: the slides change it by
/// more than 0.5 rad (1.2-1.6 rad), so a bound fixed at the start pose fails here (it did: a
/// policy trained against one found the arm turning at least 0.7 rad further on the table's far
/// side, and left the workspace there).
#[test]
fn the_training_tool_turns_no_further_than_the_arm() {
    let mut reach = Vec::new();
    for slide in [[0.0, 0.0], [0.0, -0.1], [-0.02, -0.1]] {
        for wz in [-0.5, 0.5] {
            let ends = [Fidelity::Kinematic, Fidelity::Arm].map(|fidelity| {
                let mut config =
                    SceneConfig::new(Morphology::midpoint(TaskId::PandaUPush), ShapeId(0), 3)
                        .sigma(0.0);
                config.fidelity = fidelity;
                let mut scene = Scene::new(config).unwrap();
                let mut yaw = scene.state().tool_pose[5];
                let (mut turned, mut clipped) = (0.0, false);
                while scene.time() < 25.0 {
                    let command = if scene.time() < 5.0 {
                        [slide[0], slide[1], 0.0]
                    } else {
                        [0.0, 0.0, wz]
                    };
                    scene.set_command(&command);
                    scene.step();
                    let s = scene.state();
                    turned += shared::planar::wrap_angle(s.tool_pose[5] - yaw);
                    yaw = s.tool_pose[5];
                    clipped |= s.flags & state_flags::JOINT_LIMIT_CLIPPED != 0;
                }
                assert!(
                    clipped,
                    "{fidelity:?}, slide {slide:?}, wz {wz}: never stopped"
                );
                (turned, scene.state().tool_xy())
            });
            let [(free, free_at), (arm, arm_at)] = ends;
            let apart = (free_at[0] - arm_at[0]).hypot(free_at[1] - arm_at[1]);
            println!(
                "slide {slide:?}, wz {wz}: training tool {free:.3} rad to {free_at:.3?}, arm \
                 {arm:.3} rad to {arm_at:.3?}"
            );
            assert!(
                free.abs() > 1.0 && (free - arm).abs() < 0.02 && apart < 0.002,
                "slide {slide:?}, wz {wz}: the training tool turned {free} rad to {free_at:?}, \
                 the arm {arm} rad to {arm_at:?}"
            );
            reach.push(free);
        }
    }
    for (k, r) in reach.iter().enumerate().skip(2) {
        assert!(
            (r - reach[k % 2]).abs() > 0.5,
            "slide {}: the reach {r} rad is the start pose's {}",
            k / 2,
            reach[k % 2]
        );
    }
}

/// No Panda-UPush episode starts with the object inside the tool: the reset draws the object
/// again where it would (the authors' ranges often put it there, and rapier
/// kept a plate inside the object for whole episodes). The deepest overlap of the first five
/// steps stays under a millimetre (resting contact).
#[test]
fn no_upush_start_has_the_object_inside_the_tool() {
    let mut rng = Rng::new(5);
    for seed in 0..200u64 {
        let m = random_morphology(TaskId::PandaUPush, &mut rng);
        let mut scene = Scene::new(SceneConfig::new(m, ShapeId((seed % 5) as u8), seed)).unwrap();
        for step in 0..5 {
            let w = &scene.world;
            let b = each_task!(&scene.task, t => t.bodies);
            let (tool, object) = (
                &w.colliders[b.tool_collider],
                &w.colliders[b.object_collider],
            );
            let depth = rapier3d::parry::query::contact(
                tool.position(),
                tool.shape(),
                object.position(),
                object.shape(),
                0.0,
            )
            .unwrap()
            .map_or(0.0, |c| -c.dist);
            assert!(
                depth < 1e-3,
                "seed {seed}, step {step}: the object is {depth} m inside the tool"
            );
            scene.step();
        }
    }
}
