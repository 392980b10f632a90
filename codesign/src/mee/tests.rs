use super::*;
use shared::task::geometry::{V_FINGER_LENGTH, V_FINGER_THICKNESS};
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

fn rel_error(got: Option<f64>, want: f64) -> f64 {
    (got.expect("an escape was found") - want).abs() / want
}

#[test]
fn a_disk_in_a_u_bowl_needs_the_rim_height() {
    let p = u_cage_benchmark();
    let grid = solve_grid(&p, &GridConfig::default());
    let e = rel_error(grid.energy, UCAGE_ANALYTIC);
    assert!(e < 0.02, "grid {grid:?}");
    // The path it found climbs over a wall: its energy is what the solver says.
    assert!((path_energy(&p, &grid.path) - grid.energy.unwrap()).abs() < 1e-9);
    assert!(grid.path.iter().any(|q| q[1] > 2.0));
    let sampled = solve_sampling(&p, &SamplingConfig::default());
    let e = rel_error(sampled.energy, UCAGE_ANALYTIC);
    assert!(e < 0.05, "sampling {:?} {e}", sampled.energy);
    // Both are upper bounds up to the contact tolerance (0.002 here): a found path is a path.
    assert!(grid.energy.unwrap() > UCAGE_ANALYTIC - 0.003);
    assert!(sampled.energy.unwrap() > UCAGE_ANALYTIC - 0.003);
}

#[test]
fn the_grid_converges_as_it_is_refined() {
    let p = u_cage_benchmark();
    let errors: Vec<f64> = [60, 120, 480]
        .iter()
        .map(|&cells| {
            let s = solve_grid(&p, &GridConfig { cells, angles: 1 });
            rel_error(s.energy, UCAGE_ANALYTIC)
        })
        .collect();
    assert!(errors[2] < errors[0] && errors[2] < 0.01, "{errors:?}");
}

#[test]
fn the_planner_is_deterministic_and_improves_with_its_budget() {
    let p = u_cage_benchmark();
    let run = |samples| {
        solve_sampling(
            &p,
            &SamplingConfig {
                samples,
                batch: 200,
                seed: 7,
            },
        )
    };
    let (a, b) = (run(1000), run(1000));
    assert_eq!(a, b);
    let more = run(4000);
    assert!(more.energy.unwrap() <= a.energy.unwrap());
}

/// A VPush state: tool at the origin facing +x, object at `x` on its axis.
fn vpush_state(x: f64) -> RobotState {
    let mut s = RobotState::ZERO;
    s.object_pose[0] = x;
    s
}

#[test]
fn a_disk_deep_in_a_v_slides_out_of_the_mouth() {
    let theta = std::f64::consts::FRAC_PI_2;
    let m = Morphology::new(TaskId::VPush, &[theta]).unwrap();
    let spec = TaskId::VPush.spec();
    let disk = &spec.shapes[0];
    let r = disk.kind.bounding_radius();
    // Touching both walls: the centre's distance to each wall's line is r plus half a plate.
    let touching = (r + V_FINGER_THICKNESS / 2.0) / (theta / 2.0).sin();
    let x = touching + 0.02;
    let p = from_state(&m, ShapeId(0), &vpush_state(x)).unwrap();
    let want = shared::mee::sliding_weight(TaskId::VPush, disk)
        * (V_FINGER_LENGTH * (theta / 2.0).cos() + r - x);
    let grid = solve_grid(&p, &GridConfig::default());
    assert!(
        rel_error(grid.energy, want) < 0.02,
        "{:?} vs {want}",
        grid.energy
    );
    let sampled = solve_sampling(&p, &SamplingConfig::default());
    assert!(
        rel_error(sampled.energy, want) < 0.05,
        "{:?} vs {want}",
        sampled.energy
    );
    // The fast formula is the same straight slide.
    let fast = shared::mee::min_escape_energy(&m, ShapeId(0), &vpush_state(x));
    assert!((fast - want).abs() / want < 1e-9, "{fast} vs {want}");
}

#[test]
fn an_unconfined_object_needs_nothing() {
    // Behind the V's apex, and above a Catch basket.
    let m = Morphology::new(TaskId::VPush, &[1.5]).unwrap();
    let p = from_state(&m, ShapeId(1), &vpush_state(-1.0)).unwrap();
    assert_eq!(solve_grid(&p, &GridConfig::default()).energy, Some(0.0));
    assert_eq!(
        solve_sampling(&p, &SamplingConfig::default()).energy,
        Some(0.0)
    );
    let m = Morphology::midpoint(TaskId::Catch);
    let mut s = RobotState::ZERO;
    s.object_pose[1] = 40.0;
    let p = from_state(&m, ShapeId(0), &s).unwrap();
    assert_eq!(solve_grid(&p, &GridConfig::default()).energy, Some(0.0));
}

#[test]
fn a_disk_at_the_bottom_of_a_basket_needs_the_lower_rim() {
    // Walls straight up, 6 (right) and 8 (left) long: the rim is 6 above the bottom plate.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let m = Morphology::new(TaskId::Catch, &[10.0, 6.0, 8.0, half_pi, half_pi]).unwrap();
    let mut s = RobotState::ZERO;
    s.object_pose[0] = 5.0;
    s.object_pose[1] = 3.0 + 0.3;
    let p = from_state(&m, ShapeId(0), &s).unwrap();
    let want = shared::mee::min_escape_energy(&m, ShapeId(0), &s);
    let got = solve_grid(&p, &GridConfig::default());
    assert!(rel_error(got.energy, want) < 0.02, "{got:?} vs {want}");
}

/// A Scoop scene: the gripper at height `height` pitched `pitch`, its fingers at `[opening,
/// flex]`, the cube's centre at `rel` in the gripper frame (the inverse of
/// `shared::task::observation::scoop_relative`) and pitched `tilt` relative to the gripper.
fn scoop_state(height: f64, pitch: f64, gripper: [f64; 2], rel: [f64; 2], tilt: f64) -> RobotState {
    let (c, s) = (pitch.cos(), pitch.sin());
    let mut st = RobotState::ZERO;
    st.tool_pose[2] = height;
    st.tool_pose[4] = pitch;
    (st.joints[2], st.joints[3]) = (gripper[0], gripper[1]);
    st.object_pose[0] = c * rel[0] + s * rel[1];
    st.object_pose[2] = height - s * rel[0] + c * rel[1];
    st.object_pose[4] = pitch + tilt;
    st
}

/// Scoop's fast MEE against the lattice solver with the cube cradled in hooked tips, the
/// gripper pitched from -1.2 to 1.2 rad: within 6.5 mJ everywhere (the cradles hold 18 to 31 mJ
/// level), where the formula that took each tip's highest point as the rim was up to 37 mJ off
/// (it counted a cube caged that a steep pitch spills). `-- --nocapture` prints every case.
#[test]
fn scoop_fast_mee_follows_the_reference_at_any_wrist_pitch() {
    use shared::task::geometry::ScoopTip;
    let mut worst: f64 = 0.0;
    for (len, curv) in [(0.045, 30.0), (0.05, 40.0), (0.06, 50.0)] {
        let m = Morphology::new(TaskId::Scoop, &[len, curv]).unwrap();
        let (opening, flex, half) = (0.05, 0.0, 0.015);
        let pts = ScoopTip::from_values(&[len, curv]).polyline(opening, flex);
        let lowest = pts.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        for pitch in [-1.2, -0.8, -0.4, 0.0, 0.4, 0.8, 1.2] {
            for dx in [0.0, 0.005] {
                // The cube just above the tips' lowest point, turned with the gripper.
                let rel = [dx, lowest + half + 0.002];
                let st = scoop_state(0.2, pitch, [opening, flex], rel, 0.0);
                let fast = shared::mee::min_escape_energy(&m, ShapeId(5), &st);
                let p = from_state(&m, ShapeId(5), &st).unwrap();
                let grid = solve_grid(&p, &GridConfig::default()).energy.unwrap();
                eprintln!(
                    "tip {len} m at {curv}/m, pitch {pitch:5.2}, dx {dx}: fast {fast:.5} J, grid {grid:.5} J"
                );
                worst = worst.max((fast - grid).abs());
            }
        }
    }
    assert!(
        worst <= 0.0065,
        "fast and reference differ by up to {worst} J"
    );
}

/// The goal test reads each object's outline from its `ShapeKind`, turned as the cage turns the
/// object's 3-D shape: every corner (a disk: points of its rim) of that outline lies on the
/// posed shape's surface, for every task's shapes, at angles both ways.
#[test]
fn the_goal_tests_outline_is_the_cage_objects_cross_section() {
    for task in TaskId::ALL {
        let m = Morphology::midpoint(task);
        for (i, s) in (0u8..).zip(task.spec().shapes.iter()) {
            let cage = CageGeometry::new(&m, ShapeId(i), [0.05, 0.3]).unwrap();
            let reach = s.kind.bounding_radius();
            for angle in [-2.0, -0.7, 0.0, 0.4, 1.3] {
                let q = [0.3 * reach, -0.2 * reach, angle];
                let turn = cage.planar_turn(angle);
                let points: Vec<[f64; 2]> = match s.kind {
                    ShapeKind::Disk { radius } => (0..8)
                        .map(|k| {
                            let a = k as f64 * std::f64::consts::FRAC_PI_4;
                            [radius * a.cos(), radius * a.sin()]
                        })
                        .collect(),
                    _ => s.kind.outline_points(turn).collect(),
                };
                let (pose, shape) = cage.object_at(q);
                for p in points {
                    let at = cage.point([q[0] + p[0], q[1] + p[1]]);
                    let on = shape.project_point(&pose, at, false).point;
                    let off = f64::from((on - at).length());
                    assert!(
                        off < 1e-5 * reach,
                        "{task:?} shape {i} at {angle} rad: outline point {p:?} is {off} m off the shape"
                    );
                }
            }
        }
    }
}

/// A cube pinched between the fingers with its bottom 0.9-3.5 mm above the opening line, the
/// tips crossed under it (a state of a trained policy's rollout, `codesign mee-validate`), is
/// out of the cup: the lattice must find no cage. (Its goal test took parry3d's distance from the
/// cup's outline, which read 0 for such gaps, and found 2.3 mJ at the lowest height.)
#[test]
fn a_cube_pinched_just_above_the_opening_line_is_out_of_the_cup() {
    let m = Morphology::new(TaskId::Scoop, &[0.03829, 18.63]).unwrap();
    let pitch: f64 = -0.252;
    for v in [0.0119, 0.0125, 0.013, 0.0135, 0.014, 0.0145] {
        let st = scoop_state(0.2, pitch, [0.025, 0.997], [0.0, v], 0.0);
        let p = from_state(&m, ShapeId(1), &st).unwrap();
        assert_eq!(
            solve_grid(&p, &GridConfig::default()).energy,
            Some(0.0),
            "cube centre {v} m above the opening line"
        );
    }
}

/// A turn is the shortest one to any pose the object's symmetry makes the same: a cube's step
/// from the lattice's first angle layer back to its last is one step, not nearly a quarter turn.
#[test]
fn a_turn_is_the_shortest_to_a_symmetric_pose() {
    let cube = ShapeKind::Cube { half: 0.017 };
    let p = Problem::new(
        CageGeometry::new(
            &Morphology::midpoint(TaskId::Scoop),
            ShapeId(7),
            [0.045, 0.0],
        )
        .unwrap(),
        [0.0, 0.02, 0.2],
        Energy::Gravity {
            weight: 1.0,
            up: [0.0, 1.0],
        },
        Goal::Outside(vec![[-0.02, 0.0], [0.02, 0.0], [0.0, -0.02]]),
        cube,
    )
    .unwrap();
    let step = std::f64::consts::FRAC_PI_2 / 16.0;
    let back = p.turn(0.2, 0.2 + 15.0 * step);
    assert!((back + step).abs() < 1e-12, "{back}");
    assert!((p.turn(0.2, 0.2 + step) - step).abs() < 1e-12);
    assert!((p.turn(0.2, 0.2 - 2.0 * step) + 2.0 * step).abs() < 1e-12);
}

/// A cube tilted 0.2 rad between the fingers, touching one of them, over the crossed tips (a
/// state of a trained policy's rollout, `codesign mee-validate`), turns back flat where it is,
/// and flat it is out of the cup: the lattice must find no cage. (With turns wrapped at a full
/// turn it could turn the cube only the other way, widening it against the fingers, and found
/// 2.9 mJ, the rise of the tilted cube's lowest corner.)
#[test]
fn a_tilted_cube_touching_a_finger_turns_back_flat_and_is_free() {
    let m = Morphology::new(TaskId::Scoop, &[0.043797, 21.7709]).unwrap();
    let st = scoop_state(0.3, 0.0283, [0.044995, 0.99493], [-0.0009, 0.01708], 0.1976);
    let p = from_state(&m, ShapeId(7), &st).unwrap();
    assert!(!p.in_goal(p.start), "the tilted cube starts in the cup");
    let flat = [p.start[0], p.start[1], 0.0];
    assert!(p.in_goal(flat) && p.signed_distance(flat) > 0.0);
    assert_eq!(solve_grid(&p, &GridConfig::default()).energy, Some(0.0));
}

/// A cube tilted 0.64 rad in a gripper pitched -0.82 rad (a state of a trained policy's rollout,
/// `codesign mee-validate`) leaves the cup flat against the lower finger. With the angle layers
/// laid from the start's angle no layer was flat at 16 a period, and the lattice found 10.59 mJ,
/// 15 % above the 9.22 mJ it found at 64; laid from the tool frame, it finds 8.79 mJ at both.
#[test]
fn the_lattice_has_the_flat_pose_whatever_the_start_angle() {
    let m = Morphology::new(TaskId::Scoop, &[0.056478, 12.0514]).unwrap();
    let (rel, tilt) = ([0.0049634, -0.0210099], 0.635233);
    let st = scoop_state(0.106203, -0.819876, [0.079265, 0.201395], rel, tilt);
    let p = from_state(&m, ShapeId(9), &st).unwrap();
    let solve = |angles| {
        let config = GridConfig {
            angles,
            ..GridConfig::default()
        };
        solve_grid(&p, &config).energy.expect("an escape")
    };
    let (coarse, fine) = (solve(16), solve(64));
    assert!(
        (coarse - fine).abs() < 0.01 * fine,
        "{coarse} J at 16 angles, {fine} J at 64"
    );
}

/// An escape path ends where it enters the goal, not at the node past the goal's edge (which
/// overstated the energy by up to a step: a Scoop cube's rise over the opening line by up to a
/// cell).
#[test]
fn an_escape_path_ends_on_the_goals_edge() {
    let p = u_cage_benchmark();
    let grid = solve_grid(&p, &GridConfig::default());
    let sampled = solve_sampling(&p, &SamplingConfig::default());
    for s in [grid, sampled] {
        let n = s.path.len();
        let (before, last) = (s.path[n - 2], s.path[n - 1]);
        assert!(p.in_goal(last), "{s:?}");
        assert!(!p.in_goal(p.along(before, last, 1.0 - 1e-6)), "{s:?}");
        assert!((path_energy(&p, &s.path) - s.energy.unwrap()).abs() < 1e-9);
    }
}

#[test]
fn upush_fast_mee_turns_the_rectangle_out_as_the_reference_does() {
    // A state a trained policy reached (state 190 of `codesign mee-validate --task panda-upush
    // --policy <seed-1 run> --states 300 --seed 0`): the large rectangle across a small U's
    // mouth, one corner in. Turning it on is cheaper than sliding it out.
    let m = Morphology::new(
        TaskId::PandaUPush,
        &[
            1.8298105648098222,
            0.08010118849443053,
            -0.16640046865765323,
            0.059014380669635415,
        ],
    )
    .unwrap();
    let mut s = RobotState::ZERO;
    s.object_pose[0] = 0.1282320630416587;
    s.object_pose[1] = 0.013687931318416093;
    s.object_pose[5] = 0.8770796060562134;
    let p = from_state(&m, ShapeId(2), &s).unwrap();
    let reference = solve_grid(
        &p,
        &GridConfig {
            cells: 240,
            angles: 64,
        },
    )
    .energy
    .expect("an escape was found");
    let fast = shared::mee::min_escape_energy(&m, ShapeId(2), &s);
    let u = shared::task::geometry::UTool::from_values(m.values());
    let rect = &TaskId::PandaUPush.spec().shapes[2];
    let straight = shared::mee::sliding_weight(TaskId::PandaUPush, rect)
        * (u.depth() - s.object_pose[0]
            + rect.kind.support(s.object_pose[5], std::f64::consts::PI));
    assert!(
        (fast - reference).abs() <= 0.1 * reference && straight > 1.1 * reference,
        "fast {fast}, straight slide {straight}, reference {reference}"
    );
}
