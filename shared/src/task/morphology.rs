//! Morphology schemas: the tool-shape parameters `d` of each task, with names, units, bounds and
//! validity rules, and [`Morphology`], a checked set of values.

use core::fmt;

use super::{MAX_MORPHOLOGY, TaskId};

/// One morphology parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name as in the paper and the reference implementation.
    pub name: &'static str,
    /// SI unit of the value (`m`, `rad`, `1/m`); Catch lengths are in the reference's world units.
    pub unit: &'static str,
    /// Inclusive lower bound.
    pub lower: f64,
    /// Inclusive upper bound.
    pub upper: f64,
    /// What the parameter is.
    pub doc: &'static str,
}

impl ParamSpec {
    /// Maps `value` from `[lower, upper]` to `[0, 1]` (the unit cube the optimisers work in).
    pub fn to_unit(&self, value: f64) -> f64 {
        (value - self.lower) / (self.upper - self.lower)
    }

    /// Maps `u` from `[0, 1]` back to `[lower, upper]`.
    pub fn from_unit(&self, u: f64) -> f64 {
        self.lower + u * (self.upper - self.lower)
    }
}

pub(super) const fn param(
    name: &'static str,
    unit: &'static str,
    lower: f64,
    upper: f64,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        unit,
        lower,
        upper,
        doc,
    }
}

/// The smallest mouth half-width of a valid Panda-UPush tool, m *(ref)*.
pub const UPUSH_MIN_MOUTH: f64 = 0.02;

/// Why a set of morphology values is not a valid design for a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MorphologyError {
    /// The task has `expected` parameters; `got` values were given.
    WrongCount {
        /// The task.
        task: TaskId,
        /// Parameters of the task's schema.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The value of `name` is NaN or infinite.
    NotFinite {
        /// The parameter.
        name: &'static str,
    },
    /// The value of `name` is outside its bounds.
    OutOfBounds {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Inclusive lower bound.
        lower: f64,
        /// Inclusive upper bound.
        upper: f64,
    },
    /// Panda-UPush: the mouth half-width `l1 sin(v_angle/2) + l2 sin(a2)` is not above 0.02 m.
    MouthTooNarrow {
        /// The mouth half-width of the design, m.
        mouth: f64,
    },
}

impl fmt::Display for MorphologyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MorphologyError::WrongCount {
                task,
                expected,
                got,
            } => write!(
                f,
                "{task} has {expected} morphology parameters, {got} values were given"
            ),
            MorphologyError::NotFinite { name } => {
                write!(f, "morphology parameter {name} is not finite")
            }
            MorphologyError::OutOfBounds {
                name,
                value,
                lower,
                upper,
            } => write!(
                f,
                "morphology parameter {name} = {value} is outside [{lower}, {upper}]"
            ),
            MorphologyError::MouthTooNarrow { mouth } => write!(
                f,
                "invalid U tool: mouth half-width l1 sin(v_angle/2) + l2 sin(finger_angle) = {mouth:.4} m, must exceed {UPUSH_MIN_MOUTH} m"
            ),
        }
    }
}

impl core::error::Error for MorphologyError {}

/// A checked morphology: the right number of finite values, inside bounds, satisfying the task's
/// validity rule. Values are in [`super::TaskSpec::morphology`] order and units.
#[derive(Clone, Debug, PartialEq)]
pub struct Morphology {
    task: TaskId,
    values: heapless::Vec<f64, MAX_MORPHOLOGY>,
}

impl Morphology {
    /// Checks `values` against the schema of `task`.
    pub fn new(task: TaskId, values: &[f64]) -> Result<Self, MorphologyError> {
        let schema = task.spec().morphology;
        if values.len() != schema.len() {
            return Err(MorphologyError::WrongCount {
                task,
                expected: schema.len(),
                got: values.len(),
            });
        }
        for (spec, &value) in schema.iter().zip(values) {
            if !value.is_finite() {
                return Err(MorphologyError::NotFinite { name: spec.name });
            }
            if value < spec.lower || value > spec.upper {
                return Err(MorphologyError::OutOfBounds {
                    name: spec.name,
                    value,
                    lower: spec.lower,
                    upper: spec.upper,
                });
            }
        }
        if task == TaskId::PandaUPush {
            let mouth = super::geometry::UTool::from_values(values).mouth_half_width();
            if mouth <= UPUSH_MIN_MOUTH {
                return Err(MorphologyError::MouthTooNarrow { mouth });
            }
        }
        let mut checked = heapless::Vec::new();
        // Cannot fail: the length was checked against a schema of at most MAX_MORPHOLOGY entries.
        let _ = checked.extend_from_slice(values);
        Ok(Morphology {
            task,
            values: checked,
        })
    }

    /// The design in the middle of every bound (valid for every task).
    pub fn midpoint(task: TaskId) -> Self {
        let mut values = [0.0; MAX_MORPHOLOGY];
        let schema = task.spec().morphology;
        for (v, spec) in values.iter_mut().zip(schema) {
            *v = 0.5 * (spec.lower + spec.upper);
        }
        // The midpoint is inside every bound, and for Panda-UPush its mouth is
        // 0.085 sin(pi/4) + 0.04 sin(0) = 0.060 m > 0.02 m.
        match Morphology::new(task, &values[..schema.len()]) {
            Ok(m) => m,
            Err(_) => unreachable!("the midpoint of every schema is valid (tested)"),
        }
    }

    /// The task this design is for.
    pub fn task(&self) -> TaskId {
        self.task
    }

    /// The values, in schema order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn midpoints_are_valid_and_bounds_are_enforced() {
        for t in TaskId::ALL {
            let m = Morphology::midpoint(t);
            assert_eq!(m.values().len(), t.spec().morphology.len());
            let mut v: std::vec::Vec<f64> = m.values().into();
            v[0] = t.spec().morphology[0].upper + 1e-9;
            assert!(matches!(
                Morphology::new(t, &v),
                Err(MorphologyError::OutOfBounds { .. })
            ));
            v[0] = f64::NAN;
            assert!(matches!(
                Morphology::new(t, &v),
                Err(MorphologyError::NotFinite { .. })
            ));
            assert!(matches!(
                Morphology::new(t, &v[1..]),
                Err(MorphologyError::WrongCount { .. })
            ));
        }
    }

    #[test]
    fn upush_rejects_a_closed_mouth() {
        // Narrowest fingers turned fully inward: 0.05 sin(pi/12) + 0.08 sin(-pi/3) < 0.
        let v = [PI / 6.0, 0.05, -PI / 3.0, 0.08];
        assert!(matches!(
            Morphology::new(TaskId::PandaUPush, &v),
            Err(MorphologyError::MouthTooNarrow { .. })
        ));
        let ok = [PI / 2.0, 0.1, 0.0, 0.0];
        assert!(Morphology::new(TaskId::PandaUPush, &ok).is_ok());
    }

    #[test]
    fn unit_cube_maps_invert() {
        for t in TaskId::ALL {
            for p in t.spec().morphology {
                for u in [0.0, 0.25, 1.0] {
                    assert!((p.to_unit(p.from_unit(u)) - u).abs() < 1e-12);
                }
            }
        }
    }
}
