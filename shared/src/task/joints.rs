//! What [`crate::wire::RobotState::joints`] holds for each task, with the limits that the
//! runtime's sanity check and the simulator enforce.

/// One joint or actuated degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec {
    /// Name.
    pub name: &'static str,
    /// SI unit (Catch: world units).
    pub unit: &'static str,
    /// Inclusive lower limit.
    pub lower: f64,
    /// Inclusive upper limit.
    pub upper: f64,
}

pub(super) const fn joint(
    name: &'static str,
    unit: &'static str,
    lower: f64,
    upper: f64,
) -> JointSpec {
    JointSpec {
        name,
        unit,
        lower,
        upper,
    }
}

/// Whether every entry of `values` is inside the limits of its joint (entries past
/// `specs.len()` are ignored).
pub fn inside_limits(specs: &[JointSpec], values: &[f64]) -> bool {
    specs
        .iter()
        .zip(values)
        .all(|(s, &v)| v >= s.lower && v <= s.upper)
}
