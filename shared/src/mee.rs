//! The fast Minimum Escape Energy (MEE) of each task: closed forms over the tool geometry of
//! [`crate::task::geometry`], in joules, bounded time, no allocation.
//!
//! `MEE > 0` means the object is caged (it must gain that much energy, against gravity or as
//! friction work, to escape the tool); `MEE = 0` means it is free to leave. These are the
//! approximations of `docs/tasks.md`; `codesign`'s reference planner measures how good they are.
//! Every function returns a finite value `>= 0` for finite inputs.

use libm::fabs;

use crate::planar::{
    Placed, distance_to_segment, point_in_polygon, wholly_outside_within, wrap_angle,
};

use crate::task::geometry::{
    Basket, SCOOP_PLATE_THICKNESS, SCOOP_TIP_SEGMENTS, ScoopTip, U_THICKNESS, UTool, VTool,
};
use crate::task::observation::{scoop_relative, to_frame};
use crate::task::{GRAVITY, Morphology, ShapeId, ShapeKind, ShapeSpec, TaskId};
use crate::wire::RobotState;

use core::f64::consts::{FRAC_PI_2, PI};

/// Resting contact: an object overlapping the tool by no more than this share of its bounding
/// radius still counts as free to move there, in the formulas that check collisions and in
/// `codesign`'s reference planner alike (its default contact tolerance; 1.3 mm for the largest
/// Panda-UPush object).
pub const CONTACT_TOLERANCE: f64 = 0.02;

/// Catch (gravity): while the object's centre or its lowest point is inside the basket's
/// polygon, `m g max(0, min(y_left_tip, y_right_tip) + s - y)`, the energy to lift the centre
/// `y` until the object, turned onto its flattest side (`s` = [`crate::task::ShapeKind::min_support`]), clears
/// the lower rim: turning costs no work against gravity, so the cheapest escape turns on the way;
/// 0 outside. `rel` is the object's centre in the basket frame and `yaw` its rotation (the
/// lowest point, for the inside test, is its support distance straight down). Assumes the basket stays
/// level (it only translates) and the object escapes over a rim, not through a plate. (The
/// lowest point counts because a large object can rest in the basket with its centre above the
/// line between the tips: the reference planner found those caged, `codesign mee-validate`.)
pub fn catch(basket: &Basket, shape: &ShapeSpec, rel: [f64; 2], yaw: f64) -> f64 {
    let poly = basket.polygon();
    let bottom = rel[1] - shape.kind.support(yaw, -FRAC_PI_2);
    let lowest = [rel[0], bottom + 1e-3 * shape.kind.bounding_radius()];
    if !point_in_polygon(rel, &poly) && !point_in_polygon(lowest, &poly) {
        return 0.0;
    }
    let rim = basket.left_tip()[1].min(basket.right_tip()[1]);
    shape.mass * GRAVITY * (rim + shape.kind.min_support() - rel[1]).max(0.0)
}

/// Whether the object (centre `rel`, rotation `rel_yaw` in a tool frame whose mouth faces +x)
/// reaches into `poly`: its centre, or one of its corners (a disk: its rearmost point toward the
/// apex), inside. (Earlier versions took the point straight behind the centre at the rear
/// support distance, which is no point of a turned polygon: a long object turned across the
/// mouth was counted in when it was out, and out when a corner was in.)
fn reaches_into(poly: &[[f64; 2]], shape: &ShapeSpec, rel: [f64; 2], rel_yaw: f64) -> bool {
    let at = |p: [f64; 2]| [rel[0] + p[0], rel[1] + p[1]];
    point_in_polygon(rel, poly)
        || shape
            .kind
            .outline_points(rel_yaw)
            .any(|p| point_in_polygon(at(p), poly))
}

/// VPush (friction): in the tool frame, when the object's centre or its rear point (its reach
/// `r` toward the apex) is inside the V's triangle, `mu m g max(0, L cos(theta/2) - x + r)`, `mu`
/// the object's friction on the plane as the world's contact makes it: the
/// friction work to slide the object's rear out past the mouth; 0 otherwise. `rel` and `rel_yaw`
/// are the object's centre and rotation in the tool frame. Assumes sliding straight out along
/// the tool axis is the cheapest escape (the reference planner checks that). (An object merely
/// near the triangle, beside a finger, is not counted: the reference planner found those free.)
pub fn vpush(v: &VTool, shape: &ShapeSpec, rel: [f64; 2], rel_yaw: f64) -> f64 {
    if !reaches_into(&v.triangle(), shape, rel, rel_yaw) {
        return 0.0;
    }
    let r = shape.kind.support(rel_yaw, PI);
    sliding_weight(TaskId::VPush, shape) * (v.depth() - rel[0] + r).max(0.0)
}

/// `mu m g`: the friction force of the object sliding on the floor of `task`'s world, N.
pub fn sliding_weight(task: TaskId, shape: &ShapeSpec) -> f64 {
    task.spec().floor_friction(shape) * shape.mass * GRAVITY
}

/// Panda-UPush: the least travel of the object's points between two collision checks of a
/// turning way out, m (half the plates' thickness, so no corner passes through one unseen; a way
/// advances further where the object is clear of the plates by more).
const UPUSH_CHECK_TRAVEL: f64 = 0.5 * U_THICKNESS;
/// Panda-UPush: halvings of the step in which a turning way out leaves the U, to find where.
const UPUSH_GOAL_BISECTIONS: usize = 10;
/// Panda-UPush: the most steps along one turning way out (a bound on the time).
const UPUSH_MAX_CHECKS: usize = 32;
/// Panda-UPush: the most edges whose squared yaws are tried (a bound on the time and on the
/// stack; the task's polygons have at most 12, a test checks it).
const UPUSH_MAX_SQUARES: usize = 16;

/// Panda-UPush (friction): when the object's centre or one of its corners is inside the U (the
/// polygon of apex, knees and tips), `mu m g` times the least work of the ways out tried, 0
/// otherwise. `mu` is the object's friction on the table.
///
/// - **The straight slide**, always: `max(0, D - x + r)`, the slide that takes the object's rear
///   (`r` its reach toward the apex at its yaw) out past the mouth, `D = l1 cos(v_angle/2) +
///   l2 cos(a2)` the U's depth.
/// - **Turning ways** (polygons), toward each yaw within a quarter turn that squares one of the
///   object's edges across the axis, facing the apex (the rear reach `r` is least at those yaws
///   and concave between them). A way turns toward that yaw as soon and as fast as the plates let
///   it, slides on where a turn is blocked, and once turned all the way slides straight out. Its
///   work is its slide plus `lever` times its turn (`lever` the footprint's
///   [`ShapeKind::mean_radius`], the friction torque's arm), as the reference planner charges
///   both; for a way that only slides and turns forward, that work does not depend on the order,
///   so only the plates decide it. The way ends where the object is first wholly outside the U.
///   Collisions are checked by conservative advancement: each step is as long as the clearance
///   allows, at least half a plate's thickness of any point's travel, and a step counts only if
///   the outline ends it no deeper in the plates than the start's own overlap plus resting
///   contact ([`CONTACT_TOLERANCE`]). A way is not walked, or stops, once a lower bound of its
///   work (the slide its least rear reach needs) is no better than the best found.
///
/// (The reference's caging reward adds a term for a mouth only slightly wider than the object;
/// it is not escape work, so it is not here: the task's reward keeps it as its own term,
/// `codesign`'s Panda-UPush rules.)
///
/// [`ShapeKind::mean_radius`]: crate::task::ShapeKind::mean_radius
pub fn upush(u: &UTool, shape: &ShapeSpec, rel: [f64; 2], rel_yaw: f64) -> f64 {
    let [apex, knee, tip] = u.upper_polyline();
    let poly = [apex, [knee[0], -knee[1]], [tip[0], -tip[1]], tip, knee];
    if !reaches_into(&poly, shape, rel, rel_yaw) {
        return 0.0;
    }
    let slide = |yaw: f64| (u.depth() - rel[0] + shape.kind.support(yaw, PI)).max(0.0);
    let mut best = slide(rel_yaw);
    let ShapeKind::Polygon { vertices } = shape.kind else {
        // A disk's reach is the same at any yaw: turning only adds work.
        return sliding_weight(TaskId::PandaUPush, shape) * best;
    };
    let lower = |p: [f64; 2]| [p[0], -p[1]];
    let plates = [
        [apex, knee],
        [knee, tip],
        [apex, lower(knee)],
        [lower(knee), lower(tip)],
    ];
    let reach = shape.kind.bounding_radius();
    // A margin on the circle around the object, for the rounding of its turned corners.
    let reach = reach * (1.0 + 1e-9) + 1e-12;
    // The object slid `slid` along the axis and turned by `turn`.
    let at =
        |slid: f64, turn: f64| Placed::new(shape.kind, [rel[0] + slid, rel[1]], rel_yaw + turn);
    // A lower bound on the object's clearance from the plates (their distance less half their
    // thickness): exact for a plate within the circle around the object, that circle's clearance
    // for one beyond it. The outline's corners are placed once, for the first plate within that
    // circle.
    let clearance = |object: &Placed| {
        let mut outline = None;
        plates
            .iter()
            .map(|p| {
                let around =
                    distance_to_segment(object.centre(), p[0], p[1]) - 0.5 * U_THICKNESS - reach;
                if around > 0.0 {
                    around
                } else {
                    let outline = outline.get_or_insert_with(|| object.outline());
                    outline.distance_to(p[0], p[1]) - 0.5 * U_THICKNESS
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    // Wholly outside the U.
    let outside = |object: &Placed| wholly_outside_within(&poly, object, reach);
    let start = clearance(&at(0.0, 0.0));
    // Free as the reference planner counts it: no deeper than the start's own overlap, and
    // resting contact on top.
    let floor = start.min(0.0) - CONTACT_TOLERANCE * shape.kind.bounding_radius();
    let lever = shape.kind.mean_radius();
    // The turns that set an edge square across the axis, facing the apex: the rear reach is
    // least there (between them it is concave, so they hold its minima).
    // Each with the slide it leaves, worked out once (the walks and their bounds read them).
    let n = vertices.len();
    let squares: heapless::Vec<(f64, f64), UPUSH_MAX_SQUARES> = (0..n)
        .map(|i| {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let normal = libm::atan2(a[0] - b[0], b[1] - a[1]);
            let turn = wrap_angle(PI - normal - rel_yaw);
            (turn, slide(rel_yaw + turn))
        })
        .take(UPUSH_MAX_SQUARES)
        .collect();
    // The least work a way turning toward `target` can take. It leaves once its rear is past
    // the mouth, turned by no more than the target. Between two squares on the way the slide
    // still needed is concave in the yaw, so its least is at a square (or the start), unless it
    // reaches none within an interval: then the least is the turn to that interval's start.
    let bound = |target: f64| {
        let on_the_way = squares
            .iter()
            .filter(|(s, _)| *s * target > 0.0 && fabs(*s) <= fabs(target));
        let out_at = on_the_way
            .clone()
            .filter(|(_, left)| *left == 0.0)
            .map(|(s, _)| fabs(*s))
            .fold(f64::INFINITY, f64::min);
        let turn_to_it = on_the_way
            .clone()
            .map(|(s, _)| fabs(*s))
            .filter(|s| *s < out_at)
            .fold(0.0, f64::max);
        on_the_way
            .map(|(s, left)| left + lever * fabs(*s))
            .fold(lever * turn_to_it, f64::min)
    };
    // However it turns, the rear reach is at least the shape's least support.
    let least_slide = |slid: f64| (u.depth() - rel[0] - slid + shape.kind.min_support()).max(0.0);
    for &(target, target_slide) in squares
        .iter()
        .filter(|(t, _)| fabs(*t) <= FRAC_PI_2 && *t != 0.0)
    {
        if bound(target) >= best {
            continue;
        }
        // Turn toward the target as far as the plates let it, the sooner the better (the rear
        // reach falls as it turns, so less slide is left); where a turn is blocked, slide on.
        // The work is the same for any order of the two, so only the collisions choose it.
        let sign = if target < 0.0 { -1.0 } else { 1.0 };
        let (mut slid, mut turned, mut clear) = (0.0, 0.0, start);
        for _ in 0..UPUSH_MAX_CHECKS {
            if slid + lever * turned + least_slide(slid) >= best {
                break;
            }
            let step = (clear - floor).max(UPUSH_CHECK_TRAVEL);
            let left = fabs(target) - turned;
            let turning = (left > 0.0)
                .then(|| {
                    let to = (slid, turned + (step / reach).min(left));
                    let pose = at(to.0, sign * to.1);
                    (to, clearance(&pose), pose)
                })
                .filter(|(_, c, _)| *c >= floor);
            let Some((to, next_clear, pose)) = turning.or_else(|| {
                let to = (slid + step, turned);
                let pose = at(to.0, sign * to.1);
                Some((to, clearance(&pose), pose)).filter(|(_, c, _)| *c >= floor)
            }) else {
                break;
            };
            if outside(&pose) {
                // Where on this step the object is first wholly outside.
                let along = |k: f64| (slid + k * (to.0 - slid), turned + k * (to.1 - turned));
                let (mut within, mut past) = (0.0, 1.0);
                for _ in 0..UPUSH_GOAL_BISECTIONS {
                    let mid = 0.5 * (within + past);
                    let (s, t) = along(mid);
                    if outside(&at(s, sign * t)) {
                        past = mid;
                    } else {
                        within = mid;
                    }
                }
                let (s, t) = along(past);
                best = best.min(s + lever * t);
                break;
            }
            (slid, turned, clear) = (to.0, to.1, next_clear);
            if turned >= fabs(target) {
                // Turned all the way: the rest is the straight slide from here, as above.
                let rest = (target_slide - slid).max(0.0);
                best = best.min(slid + rest + lever * turned);
                break;
            }
        }
    }
    sliding_weight(TaskId::PandaUPush, shape) * best
}

/// Scoop: a rise of the cube's centre this small, m, is rounding in the heights, not a cage.
const SCOOP_RISE_ROUNDING: f64 = 1e-12;

/// Scoop: points across the cup at which [`scoop`] tests the cube's way out.
pub const SCOOP_PATH_SAMPLES: usize = 24;

/// The highest point of the segment `a`-`b` over `lo <= x <= hi`, if any of it is there.
fn highest_over(a: [f64; 2], b: [f64; 2], lo: f64, hi: f64) -> Option<f64> {
    let (p, q) = if a[0] <= b[0] { (a, b) } else { (b, a) };
    if q[0] < lo || p[0] > hi {
        return None;
    }
    if q[0] - p[0] <= f64::EPSILON {
        return Some(p[1].max(q[1]));
    }
    let z_at = |x: f64| p[1] + (q[1] - p[1]) * (x - p[0]) / (q[0] - p[0]);
    Some(z_at(p[0].max(lo)).max(z_at(q[0].min(hi))))
}

/// Scoop: the highest point of either tip's segments (`segs`, the right tip's; the left's are
/// their mirror images) over `lo <= x <= hi`, if any of them is there.
fn tips_highest_over(segs: &[[[f64; 2]; 2]], lo: f64, hi: f64) -> Option<f64> {
    let mut top: Option<f64> = None;
    for side in [1.0, -1.0] {
        for [a, b] in segs {
            if let Some(z) = highest_over([side * a[0], a[1]], [side * b[0], b[1]], lo, hi) {
                top = Some(top.map_or(z, |t| t.max(z)));
            }
        }
    }
    top
}

/// Scoop: a tip's segments, each as its two ends.
type TipSegments = [[[f64; 2]; 2]; SCOOP_TIP_SEGMENTS];

/// Scoop: the right tip's segments on its centre line (`pts`) and on its face toward the cup,
/// half a plate's thickness in from the centre line (where a cube rests).
fn tip_segments(pts: &[[f64; 2]; SCOOP_TIP_SEGMENTS + 1]) -> (TipSegments, TipSegments) {
    let (mut centre, mut face) = (
        [[[0.0; 2]; 2]; SCOOP_TIP_SEGMENTS],
        [[[0.0; 2]; 2]; SCOOP_TIP_SEGMENTS],
    );
    for (i, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let (dx, dz) = (b[0] - a[0], b[1] - a[1]);
        let len = libm::sqrt(dx * dx + dz * dz);
        // The normal (dz, -dx) of a segment heading (dx, dz) points into the cup: inward at the
        // base (heading down), up at the bottom (heading inward).
        let k = if len > 0.0 {
            0.5 * SCOOP_PLATE_THICKNESS / len
        } else {
            0.0
        };
        let n = [k * dz, -k * dx];
        centre[i] = [a, b];
        face[i] = [[a[0] + n[0], a[1] + n[1]], [b[0] + n[0], b[1] + n[1]]];
    }
    (centre, face)
}

/// Scoop, for a cube of half side `half` turned flat with the gripper with its centre at `x`
/// (gripper frame): the height of its centre resting on the tips' faces (`None` where no tip
/// is under it), and the height at which it is wholly out of the cup, above the cup's outline
/// (the tips' centre lines, the line between their ends and the opening line between the
/// fingers' lower ends, as the reference's goal region).
fn scoop_floor_and_rim(
    (centre, face): &(TipSegments, TipSegments),
    x: f64,
    half: f64,
) -> (Option<f64>, f64) {
    let (lo, hi) = (x - half, x + half);
    let end = centre[SCOOP_TIP_SEGMENTS - 1][1];
    let chord = highest_over([-end[0], end[1]], end, lo, hi);
    let rim = tips_highest_over(centre, lo, hi)
        .unwrap_or(0.0)
        .max(chord.unwrap_or(0.0))
        .max(0.0);
    (
        tips_highest_over(face, lo, hi).map(|z| z + half),
        rim + half,
    )
}

/// Scoop (gravity), in the gripper's plane (x across, z up, pitched by `pitch` about y): the
/// least rise of the cube's centre, along world up, that takes it out of the tips' cup.
///
/// The cup is the outline of the tips, closed by the line between their ends and by the
/// opening line between the fingers' lower ends. The cube leaves it the cheapest way: turned
/// flat (turning costs no work where there is room), it slides across the cup on the tips to
/// some point and is raised there until it is wholly above the outline (its bottom on the
/// opening line, or on a hooked tip's end where that is higher; the outline runs on the
/// plates' centre lines, as the reference's goal region). The way across follows the tips'
/// floor, their faces toward the cup (a cube higher in the cup is higher in the world too, the
/// pitch being within a quarter turn), so its cost is the highest point of the floor on the
/// way, in world terms: a ridge of the tips between the cube and the lower finger of a pitched
/// gripper must be climbed. MEE = `m g max(0, exit - start)`, the heights of the centre at the
/// cheapest exit so reached and now, the cup's width sampled at [`SCOOP_PATH_SAMPLES`] points.
/// It is 0 when the cube is outside the fingers, or when the gap between the tips somewhere
/// below its centre is at least its width (it can drop through).
///
/// `rel` is the cube's centre in the gripper frame, `opening` the distance between the fingers
/// and `flex` the tips' flex angle (`docs/tasks.md`, Scoop, MEE, says where it misses the
/// lattice reference).
pub fn scoop(
    tip: &ScoopTip,
    shape: &ShapeSpec,
    opening: f64,
    flex: f64,
    rel: [f64; 2],
    pitch: f64,
) -> f64 {
    let half_opening = 0.5 * opening;
    if fabs(rel[0]) >= half_opening {
        return 0.0;
    }
    let half = shape.kind.min_support();
    let pts = tip.polyline(opening, flex);
    let segs = tip_segments(&pts);
    // The narrowest gap between the mirrored tips at points below the cube's centre.
    let gap = pts
        .iter()
        .filter(|p| p[1] <= rel[1])
        .map(|p| 2.0 * p[0].max(0.0))
        .fold(f64::INFINITY, f64::min);
    if gap >= 2.0 * half {
        return 0.0;
    }
    // World up in the gripper frame; a point's height along it.
    let up = [-libm::sin(pitch), libm::cos(pitch)];
    let height = |x: f64, z: f64| up[0] * x + up[1] * z;
    let start = height(rel[0], rel[1]);
    // Across the cup from the cube to each side: the highest floor passed (never above the
    // rim, where the cube is out), and the cheapest exit from a point reached. A cube resting
    // lower than this floor where it is (sampled tips, a cube tilted into a hollow) meets the
    // floor as much lower everywhere (taking the floor as it is, the formula called many free
    // states caged, the reference turning such a cube where there is room).
    let (floor, rim) = scoop_floor_and_rim(&segs, rel[0], half);
    let sunk = floor.map_or(0.0, |z| (z - rel[1]).max(0.0));
    // Where the cube is, then each side's points out to the finger.
    let start_pass = floor.map_or(f64::NEG_INFINITY, |z| height(rel[0], (z - sunk).min(rim)));
    let mut exit = start_pass.max(height(rel[0], rim));
    // As far as the fingers' centre planes: the reference's contact tolerance is more than half
    // a plate, so it takes a cube into the fingers' faces (stopping at the faces, the formula
    // was further from it on a policy's states and on the cradles of `codesign`'s test).
    let reach = (half_opening - half).max(0.0);
    for side in [1.0, -1.0] {
        let mut pass = start_pass;
        for i in 1..=SCOOP_PATH_SAMPLES {
            let x = rel[0] + side * (reach - side * rel[0]) * i as f64 / SCOOP_PATH_SAMPLES as f64;
            let (floor, rim) = scoop_floor_and_rim(&segs, x, half);
            if let Some(z) = floor {
                pass = pass.max(height(x, (z - sunk).min(rim)));
            }
            exit = exit.min(pass.max(height(x, rim)));
        }
    }
    // A rise within rounding of the heights (a quarter-turned gripper) is no rise.
    let rise = exit - start;
    if rise > SCOOP_RISE_ROUNDING {
        shape.mass * GRAVITY * rise
    } else {
        0.0
    }
}

/// The fast MEE of the scene in `state` for the design `morphology` and object `shape`, J.
/// Returns 0 for a shape index the task does not have.
pub fn min_escape_energy(morphology: &Morphology, shape: ShapeId, state: &RobotState) -> f64 {
    let spec = morphology.task().spec();
    let Some(shape) = spec.shape(shape) else {
        return 0.0;
    };
    let d = morphology.values();
    let (o, t) = (&state.object_pose, &state.tool_pose);
    let mee = match morphology.task() {
        TaskId::Catch => catch(
            &Basket::from_values(d),
            shape,
            [o[0] - t[0], o[1] - t[1]],
            o[5],
        ),
        TaskId::VPush => vpush(
            &VTool::from_values(d),
            shape,
            to_frame([o[0], o[1]], [t[0], t[1]], t[5]),
            o[5] - t[5],
        ),
        TaskId::PandaUPush => upush(
            &UTool::from_values(d),
            shape,
            to_frame([o[0], o[1]], [t[0], t[1]], t[5]),
            o[5] - t[5],
        ),
        TaskId::Scoop => scoop(
            &ScoopTip::from_values(d),
            shape,
            state.joints[2],
            state.joints[3],
            scoop_relative(state),
            t[4],
        ),
    };
    // Non-finite state gives a non-finite answer; the contract is a finite value >= 0.
    if mee.is_finite() { mee } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;

    const EPS: f64 = 1e-9;

    #[test]
    fn catch_object_at_the_bottom_needs_rim_height_times_mg() {
        let spec = TaskId::Catch.spec();
        let circle = &spec.shapes[0];
        // Walls straight up: tips at height d1 = 6 (right) and d2 = 8 (left): the rim is 6.
        let b = Basket::from_values(&[10.0, 6.0, 8.0, FRAC_PI_2, FRAC_PI_2]);
        // A disk of radius 3 resting on the bottom: centre at y = 3, bottom at 0.
        let e = catch(&b, circle, [5.0, 3.0], 0.0);
        assert!((e - circle.mass * 9.81 * 6.0).abs() < EPS, "{e}");
        // Half-way up: half the energy.
        let e = catch(&b, circle, [5.0, 6.0], 0.0);
        assert!((e - circle.mass * 9.81 * 3.0).abs() < EPS);
        // Outside the basket: 0.
        assert_eq!(catch(&b, circle, [-5.0, 3.0], 0.0), 0.0);
        assert_eq!(catch(&b, circle, [5.0, 20.0], 0.0), 0.0);
        // A big object whose centre is above the line between the tips but whose bottom is in
        // the basket is caged.
        let low = Basket::from_values(&[10.0, 5.0, 5.0, FRAC_PI_2, FRAC_PI_2]);
        let e = catch(&low, circle, [5.0, 5.5], 0.0);
        assert!((e - circle.mass * 9.81 * 2.5).abs() < EPS, "{e}");
        // A square standing on a corner turns flat on its way out: its centre must rise to the
        // rim plus its half side, not plus its half diagonal.
        let square = &spec.shapes[1];
        let e = catch(&b, square, [5.0, 3.0 * 2f64.sqrt()], PI / 4.0);
        let rise = 6.0 + 3.0 - 3.0 * 2f64.sqrt();
        assert!((e - square.mass * 9.81 * rise).abs() < 1e-9, "{e}");
    }

    #[test]
    fn vpush_object_at_the_apex_needs_push_depth_times_mu_mg() {
        let spec = TaskId::VPush.spec();
        let circle = &spec.shapes[0];
        let v = VTool { theta: PI / 2.0 };
        let depth = (0.5f64).sqrt();
        let e = vpush(&v, circle, [0.0, 0.0], 0.0);
        // Bullet's rule *(ref)*: the plane's 40/77 times the object's 40/77.
        let mu_mg = (40.0 / 77.0) * (40.0 / 77.0) * 0.05 * 9.81;
        assert!((e - mu_mg * (depth + 0.15)).abs() < EPS, "{e}");
        // Slid out so that its rear has just passed the mouth: 0.
        assert!(vpush(&v, circle, [depth + 0.15, 0.0], 0.0).abs() < EPS);
        // Far away: 0.
        assert_eq!(vpush(&v, circle, [3.0, 3.0], 0.0), 0.0);
        // Behind the apex, touching the V from outside: not in it, free (as the reference
        // planner finds); so is a disk beside a finger.
        assert_eq!(vpush(&v, circle, [-0.1, 0.0], 0.0), 0.0);
        assert_eq!(vpush(&v, circle, [0.4, 0.6], 0.0), 0.0);
        // Half in the mouth, its centre outside the triangle: its rear is in, it is counted.
        let e = vpush(&v, circle, [depth + 0.1, 0.0], 0.0);
        assert!((e - mu_mg * 0.05).abs() < EPS, "{e}");
    }

    #[test]
    fn upush_is_the_friction_work_of_the_slide_out_whatever_the_mouth() {
        let spec = TaskId::PandaUPush.spec();
        let circle = &spec.shapes[0];
        // Bullet's rule *(ref)*: the table's 40/77 times the object's 40/77.
        let mu_mg = (40.0 / 77.0) * (40.0 / 77.0) * circle.mass * 9.81;
        // Straight parallel fingers: v_angle near pi/2 with long distal segments along x.
        let wide = UTool::from_values(&[PI / 2.0, 0.12, 0.0, 0.08]);
        let x = 0.05;
        let e = upush(&wide, circle, [x, 0.0], 0.0);
        assert!((e - mu_mg * (wide.depth() - x + 0.04)).abs() < EPS, "{e}");
        // A mouth of 0.06 (1.5 object half-widths) adds nothing: only the depth counts.
        let narrow = UTool::from_values(&[PI / 2.0, 0.06 / (PI / 4.0).sin(), 0.0, 0.08]);
        let e = upush(&narrow, circle, [x, 0.0], 0.0);
        assert!(
            (e - mu_mg * (narrow.depth() - x + 0.04)).abs() < 1e-9,
            "{e}"
        );
        assert_eq!(upush(&wide, circle, [0.3, 0.0], 0.0), 0.0);
    }

    #[test]
    fn a_turned_long_object_counts_by_its_corners_not_by_a_point_behind_its_centre() {
        let spec = TaskId::PandaUPush.spec();
        let rect = &spec.shapes[2]; // 0.12 x 0.06
        let mu_mg = (40.0 / 77.0) * (40.0 / 77.0) * rect.mass * 9.81;
        // A state a trained policy reached: the rectangle across a small U's mouth, its centre
        // 0.11 m out, turned 1.9 rad. The reference planner finds it wholly outside the U; the
        // point straight behind its centre at its rear reach fell inside.
        let u = UTool::from_values(&[1.1021, 0.0651, 0.794, 0.0121]);
        assert_eq!(upush(&u, rect, [0.110, 0.007], 1.90), 0.0);
        // Lying along the axis of a wide U, 1 cm past the mouth: its rear corners are in.
        let wide = UTool::from_values(&[2.0, 0.1, 0.0, 0.05]);
        let x = wide.depth() + 0.01;
        let e = upush(&wide, rect, [x, 0.0], 0.0);
        assert!((e - mu_mg * 0.05).abs() < 1e-9, "{e}");
    }

    #[test]
    fn upush_turns_a_long_object_out_where_its_plates_allow_and_not_through_them() {
        let spec = TaskId::PandaUPush.spec();
        let rect = &spec.shapes[2]; // 0.12 x 0.06
        let mu_mg = (40.0 / 77.0) * (40.0 / 77.0) * rect.mass * 9.81;
        let quarter = PI / 4.0;
        // Turned by pi/4, its rear reach toward the apex is 0.06 cos + 0.03 sin = 0.0636; turned
        // on to pi/2, 0.03. Its half extent across the axis is 0.0636 at pi/4, 0.067 at
        // atan(2) on the way and 0.06 at pi/2.
        let (reach, across) = (0.09 * quarter.cos(), 0.03);
        // Parallel distal plates at +-w from the axis, their inner faces at w - 5 mm.
        let channel = |w: f64| {
            let l1 = w / 1.0f64.sin();
            UTool::from_values(&[2.0, l1, 0.0, 0.15])
        };
        let rel = [0.12, 0.0];
        // Faces at +-0.085: the turn is free and saves more slide than its friction torque costs.
        let wide = channel(0.09);
        let straight = mu_mg * (wide.depth() - rel[0] + reach);
        let turned = mu_mg * (wide.depth() - rel[0] + across + rect.kind.mean_radius() * quarter);
        let e = upush(&wide, rect, rel, quarter);
        // It turns first and then slides; where it leaves is found by bisecting the last step,
        // here to well within 0.1 mm of slide.
        assert!(
            e < straight - 1e-4 * mu_mg && e <= turned + 1e-4 * mu_mg,
            "{e} {straight} {turned}"
        );
        // Faces at +-0.0655: clear of the object at pi/4, in the way of the corners at atan(2)
        // (by 1.5 mm, more than the resting contact of 1.3 mm), so it slides until those corners
        // are past the tips and turns there: the same work as turning at once.
        let narrow = channel(0.0705);
        let e = upush(&narrow, rect, rel, quarter);
        let turned = mu_mg * (narrow.depth() - rel[0] + across + rect.kind.mean_radius() * quarter);
        assert!((e - turned).abs() <= 1e-4 * mu_mg, "{e} {turned}");
    }

    #[test]
    fn scoop_tips_are_floored_half_a_plate_in_from_their_centre_lines() {
        // Straight down at the base, inward along the bottom (a quarter turn over the tip).
        let tip = ScoopTip::from_values(&[0.04, FRAC_PI_2 / 0.04]);
        let pts = tip.polyline(0.06, 0.0);
        let (centre, face) = tip_segments(&pts);
        let t = 0.5 * SCOOP_PLATE_THICKNESS;
        let (first, last) = (0, SCOOP_TIP_SEGMENTS - 1);
        assert_eq!(centre[first][0], pts[0]);
        // The first segment heads nearly straight down: its face is in toward the cup (-x) ...
        assert!((face[first][0][0] - (pts[0][0] - t)).abs() < 0.1 * t);
        assert!((face[first][0][1] - pts[0][1]).abs() < 0.2 * t);
        // ... the last nearly level: its face is up, by half a plate.
        let end = pts[SCOOP_TIP_SEGMENTS];
        assert!((face[last][1][1] - (end[1] + t)).abs() < 0.1 * t);
        assert!((face[last][1][0] - end[0]).abs() < 0.2 * t);
    }

    #[test]
    fn scoop_cradle_and_free_cube() {
        let spec = TaskId::Scoop.spec();
        let cube = &spec.shapes[5]; // half side 0.015
        // A hooked tip: 0.05 m at 40/m bends 2 rad, curling back up.
        let tip = ScoopTip::from_values(&[0.05, 40.0]);
        let opening = 0.06;
        let pts = tip.polyline(opening, 0.0);
        let rim = pts.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        let lowest = pts.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        // Cube resting with its bottom at the tips' lowest point.
        let rel = [0.0, lowest + 0.015];
        let e = scoop(&tip, cube, opening, 0.0, rel, 0.0);
        assert!((e - 0.1 * 9.81 * (rim - lowest)).abs() < EPS, "{e}");
        // Above the tips entirely: free.
        assert_eq!(scoop(&tip, cube, opening, 0.0, [0.0, 0.05], 0.0), 0.0);
        // Outside the fingers: free.
        assert_eq!(
            scoop(&tip, cube, opening, 0.0, [0.05, lowest + 0.015], 0.0),
            0.0
        );
        // Resting a little into the tips (below their lowest sampled point): still cradled.
        let sunk = scoop(&tip, cube, opening, 0.0, [0.0, lowest + 0.0145], 0.0);
        assert!(
            (sunk - 0.1 * 9.81 * (rim - lowest + 0.0005)).abs() < EPS,
            "{sunk}"
        );
        // Pitched, the gripper spills over its lower side: less energy than level.
        let tilted = scoop(&tip, cube, opening, 0.0, rel, 0.3);
        assert!(tilted > 0.0 && tilted < e, "{tilted} vs {e}");
        // It leaves against the lower finger (+x for a positive pitch), its bottom on the
        // opening line: the centre's rise along world up from where it is.
        let (up_x, up_z) = (-f64::sin(0.3), f64::cos(0.3));
        let exit = up_x * (0.5 * opening - 0.015) + up_z * 0.015;
        let want = 0.1 * 9.81 * (exit - (up_x * rel[0] + up_z * rel[1]));
        assert!((tilted - want).abs() < EPS, "{tilted} vs {want}");
        // The same the other way: the pitch's sign picks the finger.
        assert!((scoop(&tip, cube, opening, 0.0, rel, -0.3) - tilted).abs() < EPS);
        // Held on the high side of the pitched cup, off its balance, it starts higher above the
        // same exit: less work.
        let high = scoop(&tip, cube, opening, 0.0, [-0.01, rel[1]], 0.3);
        assert!(high > 0.0 && high < tilted, "{high} vs {tilted}");
        // A cube already in the channel above the opening line: free.
        assert_eq!(scoop(&tip, cube, opening, 0.0, [0.0, 0.02], 0.3), 0.0);
        // Fingers wide open with straight tips: the cube drops through the gap.
        let straight = ScoopTip::from_values(&[0.03, 10.0]);
        assert_eq!(scoop(&straight, cube, 0.1, 0.0, [0.0, -0.02], 0.0), 0.0);
        // A cube whose corner pokes between the tips' ends, narrower than it is wide: the tips
        // below its centre hold it, though none is below its bottom.
        let ends = *tip.polyline(opening, 0.0).last().unwrap();
        assert!(2.0 * ends[0] < 0.03);
        let wedged = scoop(&tip, cube, opening, 0.0, [0.0, ends[1] - 0.002], 0.0);
        assert!(wedged > 0.0, "{wedged}");
    }

    #[test]
    fn scoop_hooked_ends_above_the_opening_line_still_cage_a_cube_over_it() {
        let cube = &TaskId::Scoop.spec().shapes[6]; // half side 0.016
        // Flexed inward by 1 rad, the tips bend 3 rad in all: their ends cross the centre and
        // rise above the opening line (a trained policy's state; the reference finds 1.1 mJ).
        let tip = ScoopTip::from_values(&[0.0498, 40.7]);
        let (opening, flex) = (0.0445, 1.0);
        let pts = tip.polyline(opening, flex);
        let end = pts[pts.len() - 1];
        assert!(end[1] > 0.01 && end[0] < 0.0, "{end:?}");
        let top = pts.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        // The cube's bottom above the opening line, below the ends: caged, by no more than a
        // straight rise clear of the tips' highest point.
        let rel = [0.0, 0.016 + 0.002];
        let e = scoop(&tip, cube, opening, flex, rel, 0.0);
        let straight_up = 0.1 * 9.81 * (top + 0.016 - rel[1]);
        assert!(e > 0.0 && e <= straight_up + EPS, "{e} vs {straight_up}");
        // Clear of the ends: free.
        assert_eq!(
            scoop(&tip, cube, opening, flex, [0.0, top + 0.017], 0.0),
            0.0
        );
    }

    #[test]
    fn every_upush_polygon_has_its_squared_yaws_tried() {
        for shape in TaskId::PandaUPush.spec().shapes {
            if let ShapeKind::Polygon { vertices } = shape.kind {
                assert!(vertices.len() <= UPUSH_MAX_SQUARES, "{}", shape.name);
            }
        }
    }

    #[test]
    fn non_finite_state_gives_zero() {
        let m = Morphology::midpoint(TaskId::VPush);
        let mut s = RobotState::ZERO;
        s.object_pose[0] = f64::NAN;
        assert_eq!(min_escape_energy(&m, ShapeId(0), &s), 0.0);
        assert_eq!(min_escape_energy(&m, ShapeId(9), &RobotState::ZERO), 0.0);
    }
}
