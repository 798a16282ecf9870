//! The checks every number and point of the world's input passes: finite, positive, not
//! negative, each refusal naming its field.

use crate::error::PlanError;
use crate::model::geometry::Point;

pub(crate) fn finite(field: &str, value: f64) -> Result<f64, PlanError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PlanError::invalid(field, "must be a finite number"))
    }
}

pub(crate) fn positive(field: &str, value: f64) -> Result<f64, PlanError> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(PlanError::invalid(field, "must be greater than 0"))
    }
}

pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, PlanError> {
    if finite(field, value)? >= 0.0 {
        Ok(value)
    } else {
        Err(PlanError::invalid(field, "must not be negative"))
    }
}

pub(super) fn finite_point(field: &str, p: &Point) -> Result<(), PlanError> {
    finite(&format!("{field}[0]"), p.x)?;
    finite(&format!("{field}[1]"), p.y)?;
    Ok(())
}
