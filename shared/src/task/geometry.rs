//! Tool geometry from morphology values: the formulas of `docs/tasks.md`, in one place, for the
//! physics (`firmware-sim`), the fast MEE ([`crate::mee`]) and the reference MEE (`codesign`).
//!
//! All tools are described in their own frame; planar tools in the (x, y) plane, the scoop in
//! the gripper's (x, z) plane.

use libm::{cos, sin};

/// Catch: plate thickness *(ref)*, world units.
pub const BASKET_PLATE_THICKNESS: f64 = 0.5;
/// Catch: where the basket's frame starts in the world *(ref)*.
pub const BASKET_START: [f64; 2] = [25.0, 5.0];

/// The Catch basket: a bottom plate from `(0, 0)` to `(d0, 0)` (0.5 thick, below the frame's
/// origin) and two walls hinged at its ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Basket {
    /// Bottom plate length.
    pub d0: f64,
    /// Right wall length.
    pub d1: f64,
    /// Left wall length.
    pub d2: f64,
    /// Right wall angle, rad.
    pub alpha0: f64,
    /// Left wall angle, rad.
    pub alpha1: f64,
}

impl Basket {
    /// From Catch morphology values `[d0, d1, d2, alpha0, alpha1]`.
    pub fn from_values(v: &[f64]) -> Self {
        Basket {
            d0: v[0],
            d1: v[1],
            d2: v[2],
            alpha0: v[3],
            alpha1: v[4],
        }
    }

    /// Tip of the right wall: `(d0 - d1 cos alpha0, d1 sin alpha0)`.
    pub fn right_tip(&self) -> [f64; 2] {
        [
            self.d0 - self.d1 * cos(self.alpha0),
            self.d1 * sin(self.alpha0),
        ]
    }

    /// Tip of the left wall: `(d2 cos alpha1, d2 sin alpha1)`.
    pub fn left_tip(&self) -> [f64; 2] {
        [self.d2 * cos(self.alpha1), self.d2 * sin(self.alpha1)]
    }

    /// The basket's opening as a convex quadrilateral, counter-clockwise: left tip, origin,
    /// bottom's right end, right tip. (Convex because both wall angles are in `[pi/2, pi]`.)
    pub fn polygon(&self) -> [[f64; 2]; 4] {
        [
            self.left_tip(),
            [0.0, 0.0],
            [self.d0, 0.0],
            self.right_tip(),
        ]
    }
}

/// VPush: finger length, thickness and height, m *(ref)*.
pub const V_FINGER_LENGTH: f64 = 1.0;
/// VPush: finger thickness, m *(ref)*.
pub const V_FINGER_THICKNESS: f64 = 0.1;
/// VPush: finger (and object) height, m *(ref)*.
pub const V_HEIGHT: f64 = 0.1;

/// The VPush tool: two fingers of length `L` from the apex at the origin, opening along +x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VTool {
    /// Opening angle, rad.
    pub theta: f64,
}

impl VTool {
    /// From VPush morphology values `[theta]`.
    pub fn from_values(v: &[f64]) -> Self {
        VTool { theta: v[0] }
    }

    /// The finger tips `(L cos(theta/2), +L sin(theta/2))` and `(L cos(theta/2), -L sin(theta/2))`.
    pub fn tips(&self) -> [[f64; 2]; 2] {
        let (c, s) = (cos(self.theta / 2.0), sin(self.theta / 2.0));
        [
            [V_FINGER_LENGTH * c, V_FINGER_LENGTH * s],
            [V_FINGER_LENGTH * c, -V_FINGER_LENGTH * s],
        ]
    }

    /// Depth of the V along its axis, `L cos(theta/2)`.
    pub fn depth(&self) -> f64 {
        V_FINGER_LENGTH * cos(self.theta / 2.0)
    }

    /// The V's triangle: apex, upper tip, lower tip.
    pub fn triangle(&self) -> [[f64; 2]; 3] {
        let [a, b] = self.tips();
        [[0.0, 0.0], a, b]
    }
}

/// Panda-UPush: tool plate thickness, m *(ref)*.
pub const U_THICKNESS: f64 = 0.01;
/// Panda-UPush: tool plate height, m *(ref)*.
pub const U_HEIGHT: f64 = 0.02;
/// Panda-UPush: height of the tool above the table, m *(ref)*.
pub const U_TIP_HEIGHT: f64 = 0.12;

/// The Panda-UPush tool: from the apex at the origin, two fingers of length `l1` at
/// `+-v_angle/2` to the tool's x axis, then two distal segments of length `l2` at `+-a2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UTool {
    /// Opening angle of the fingers, rad.
    pub v_angle: f64,
    /// Finger length, m.
    pub l1: f64,
    /// Distal segment angle to the tool axis, rad (negative turns the tips inward).
    pub a2: f64,
    /// Distal segment length, m.
    pub l2: f64,
}

impl UTool {
    /// From Panda-UPush morphology values `[v_angle, finger_length, finger_angle, distal_length]`.
    pub fn from_values(v: &[f64]) -> Self {
        UTool {
            v_angle: v[0],
            l1: v[1],
            a2: v[2],
            l2: v[3],
        }
    }

    /// The joints of the upper half, apex first: apex, finger end, distal tip (the lower half is
    /// the mirror image in the x axis).
    pub fn upper_polyline(&self) -> [[f64; 2]; 3] {
        let (c, s) = (cos(self.v_angle / 2.0), sin(self.v_angle / 2.0));
        let knee = [self.l1 * c, self.l1 * s];
        let tip = [
            knee[0] + self.l2 * cos(self.a2),
            knee[1] + self.l2 * sin(self.a2),
        ];
        [[0.0, 0.0], knee, tip]
    }

    /// Half-width of the mouth, `l1 sin(v_angle/2) + l2 sin(a2)`, m.
    pub fn mouth_half_width(&self) -> f64 {
        self.upper_polyline()[2][1]
    }

    /// Depth of the U along its axis, `l1 cos(v_angle/2) + l2 cos(a2)`, m.
    pub fn depth(&self) -> f64 {
        self.upper_polyline()[2][0]
    }
}

/// Scoop: the finger above the tip, m (a plate from the tip's base upward).
pub const SCOOP_FINGER_LENGTH: f64 = 0.08;
/// Scoop: finger and tip plate thickness, m.
pub const SCOOP_PLATE_THICKNESS: f64 = 0.003;
/// Scoop: finger and tip width across the gripper's plane (along y), m.
pub const SCOOP_PLATE_WIDTH: f64 = 0.03;
/// Scoop: the tip is built as this many thin cuboids along its arc.
pub const SCOOP_TIP_SEGMENTS: usize = 8;

/// A scoop fingertip: an arc of length `length` and curvature `curvature` that starts at the
/// lower end of its finger heading straight down (turned inward by the flex angle) and bends
/// inward. A bend of more than `pi/2` in all makes the tip curl back up into a hook.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScoopTip {
    /// Arc length l6, m.
    pub length: f64,
    /// Curvature kappa, 1/m.
    pub curvature: f64,
}

impl ScoopTip {
    /// From Scoop morphology values `[tip_length, tip_curvature]`.
    pub fn from_values(v: &[f64]) -> Self {
        ScoopTip {
            length: v[0],
            curvature: v[1],
        }
    }

    /// The point at arc length `s` of the right tip, in the gripper frame (x across, z up), for a
    /// finger opening `opening` (distance between the fingers, m) and flex angle `flex` (rad,
    /// positive inward). The left tip is its mirror image in x.
    ///
    /// With `psi(s) = flex + kappa s` the heading, measured from straight down toward the centre:
    /// `x(s) = w/2 + (cos psi(s) - cos flex) / kappa`, `z(s) = -(sin psi(s) - sin flex) / kappa`.
    pub fn point(&self, s: f64, opening: f64, flex: f64) -> [f64; 2] {
        let k = self.curvature;
        let psi = flex + k * s;
        [
            0.5 * opening + (cos(psi) - cos(flex)) / k,
            -(sin(psi) - sin(flex)) / k,
        ]
    }

    /// The right tip sampled at `SCOOP_TIP_SEGMENTS + 1` evenly spaced arc lengths, base first.
    pub fn polyline(&self, opening: f64, flex: f64) -> [[f64; 2]; SCOOP_TIP_SEGMENTS + 1] {
        let mut pts = [[0.0; 2]; SCOOP_TIP_SEGMENTS + 1];
        for (i, p) in pts.iter_mut().enumerate() {
            let s = self.length * i as f64 / SCOOP_TIP_SEGMENTS as f64;
            *p = self.point(s, opening, flex);
        }
        pts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn basket_tips_follow_the_reference_formulas() {
        let b = Basket::from_values(&[8.0, 6.0, 7.0, 2.0 * PI / 3.0, 3.0 * PI / 4.0]);
        let r = b.right_tip();
        assert!((r[0] - (8.0 + 6.0 * 0.5)).abs() < 1e-12);
        assert!((r[1] - 6.0 * (3.0f64).sqrt() / 2.0).abs() < 1e-12);
        let l = b.left_tip();
        assert!((l[0] + 7.0 / 2.0f64.sqrt()).abs() < 1e-12);
        assert!((l[1] - 7.0 / 2.0f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn v_and_u_dimensions() {
        let v = VTool { theta: PI / 2.0 };
        assert!((v.depth() - (0.5f64).sqrt()).abs() < 1e-12);
        let u = UTool::from_values(&[PI / 2.0, 0.1, 0.0, 0.05]);
        assert!((u.mouth_half_width() - 0.1 * (0.5f64).sqrt()).abs() < 1e-12);
        assert!((u.depth() - (0.1 * (0.5f64).sqrt() + 0.05)).abs() < 1e-12);
    }

    #[test]
    fn scoop_tip_is_an_arc_of_the_given_length_and_curvature() {
        let tip = ScoopTip::from_values(&[0.05, 40.0]);
        let pts = tip.polyline(0.06, 0.0);
        assert_eq!(pts[0], [0.03, 0.0]);
        // Every sampled point is at radius 1/kappa from the arc's centre (w/2 - 1/kappa, 0).
        let c = [0.03 - 1.0 / 40.0, 0.0];
        for p in pts {
            let r = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
            assert!((r - 1.0 / 40.0).abs() < 1e-12);
        }
        // Bend 2 rad > pi/2: the tip has turned past horizontal and its end has come back up.
        let end = pts[SCOOP_TIP_SEGMENTS];
        let lowest = pts.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        assert!(end[1] > lowest);
        assert!(end[0] < 0.03);
    }
}
