//! Values that come from outside (command-line flags, or the same settings in a library call)
//! checked against the task, with errors that name the flag and say what was expected.

use shared::task::{Morphology, ShapeId, TaskId};

use crate::error::{Error, Result};

/// `--morphology v1,v2,...` checked against the task's schema.
pub fn morphology(task: TaskId, values: Option<&[f64]>) -> Result<Option<Morphology>> {
    values
        .map(|v| {
            Morphology::new(task, v).map_err(|e| Error::setting("--morphology", format!(": {e}")))
        })
        .transpose()
}

/// `--shape NAME|INDEX` checked against the task's shape set.
pub fn shape(task: TaskId, s: Option<&str>) -> Result<Option<ShapeId>> {
    let Some(s) = s else { return Ok(None) };
    let spec = task.spec();
    spec.parse_shape(s).map(Some).ok_or_else(|| {
        let names: Vec<&str> = spec.shapes.iter().map(|s| s.name).collect();
        Error::setting(
            "--shape",
            format!(
                " '{s}' is not a shape of {task} (names: {}; or an index below {})",
                names.join(", "),
                names.len()
            ),
        )
    })
}

/// A disturbance sigma: finite and not negative.
pub fn sigma(s: f64) -> Result<f64> {
    if s.is_finite() && s >= 0.0 {
        Ok(s)
    } else {
        Err(Error::setting(
            "--sigma",
            format!(" {s} must be a finite number >= 0"),
        ))
    }
}
