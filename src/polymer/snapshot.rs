//! Serialisable state of the polymer core for checkpoints: configuration fields (serialised
//! whole, [`ConfigFields`]) and the dynamic part of a control variate. Restoring checks that
//! the saved arrays have the shape the scene builds, so a checkpoint of another scene is
//! refused with a typed error instead of being read into the wrong layout.

use super::{ConfigFields, ControlVariate};

/// A saved array whose shape is not the one the running simulation has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what}: the checkpoint has {found}, the scene needs {expected}")]
pub struct ShapeMismatch {
    pub what: &'static str,
    pub found: String,
    pub expected: String,
}

/// Replace `target` by `saved` if both have the same points × fields × springs layout.
pub fn restore_fields(
    target: &mut ConfigFields,
    saved: ConfigFields,
    what: &'static str,
) -> Result<(), ShapeMismatch> {
    let shape = |f: &ConfigFields| {
        (
            f.points,
            f.fields,
            f.springs,
            f.qx.len(),
            f.qy.len(),
            f.qz.len(),
        )
    };
    if shape(target) != shape(&saved) {
        let show = |f: &ConfigFields| {
            format!(
                "{} points × {} fields × {} springs ({} values per component)",
                f.points,
                f.fields,
                f.springs,
                f.qx.len()
            )
        };
        return Err(ShapeMismatch {
            what,
            found: show(&saved),
            expected: show(target),
        });
    }
    *target = saved;
    Ok(())
}

/// The evolving part of a [`ControlVariate`]: its fields and, for the Hookean control, the
/// exact Rouse moments (flattened by `RouseMoments::to_flat`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlSnapshot {
    /// `[polymer] variance_reduction` of the control (`VarianceReduction::key`): a checkpoint
    /// of one control variate is refused by a scene with another, even where the arrays
    /// have the same length.
    pub kind: String,
    pub fields: ConfigFields,
    pub moments: Option<Vec<f64>>,
}

impl ControlSnapshot {
    /// Take the state of `cv`.
    pub fn of(cv: &ControlVariate) -> Self {
        ControlSnapshot {
            kind: cv.kind.key().to_string(),
            fields: cv.fields.clone(),
            moments: cv.moments.as_ref().map(|m| m.to_flat()),
        }
    }

    /// Put the state back into `cv` (a control of the same kind and layout).
    pub fn restore(self, cv: &mut ControlVariate) -> Result<(), ShapeMismatch> {
        if self.kind != cv.kind.key() {
            return Err(ShapeMismatch {
                what: "polymer.variance_reduction of the control variate",
                found: format!("\"{}\"", self.kind),
                expected: format!("\"{}\"", cv.kind.key()),
            });
        }
        restore_fields(&mut cv.fields, self.fields, "control fields")?;
        match (cv.moments.as_mut(), self.moments) {
            (None, None) => Ok(()),
            (Some(m), Some(v)) => {
                let n = m.to_flat().len();
                if v.len() == n && m.set_flat(&v) {
                    Ok(())
                } else {
                    Err(ShapeMismatch {
                        what: "control Rouse moments",
                        found: format!("{} values", v.len()),
                        expected: format!("{n} values"),
                    })
                }
            }
            (m, v) => Err(ShapeMismatch {
                what: "control Rouse moments",
                found: if v.is_some() { "moments" } else { "none" }.into(),
                expected: if m.is_some() { "moments" } else { "none" }.into(),
            }),
        }
    }
}

/// Save and restore an optional control variate together.
pub fn restore_control(
    cv: Option<&mut ControlVariate>,
    saved: Option<ControlSnapshot>,
) -> Result<(), ShapeMismatch> {
    match (cv, saved) {
        (None, None) => Ok(()),
        (Some(cv), Some(s)) => s.restore(cv),
        (cv, s) => Err(ShapeMismatch {
            what: "control variate",
            found: if s.is_some() { "one" } else { "none" }.into(),
            expected: if cv.is_some() { "one" } else { "none" }.into(),
        }),
    }
}
