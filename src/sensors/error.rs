//! The one error type of sensor decoding and validation.

use thiserror::Error;

/// Why a piece of sensor input was refused; `field` names what was wrong (e.g. `odometry.theta`).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum SensorError {
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    #[error("{field}: cannot decode image: {reason}")]
    Decode { field: String, reason: String },
}

impl SensorError {
    /// An invalid-value error for `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The field the error is about.
    pub fn field(&self) -> &str {
        match self {
            Self::Invalid { field, .. } | Self::Decode { field, .. } => field,
        }
    }
}

/// Refuses a non-finite number, naming the field.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64, SensorError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SensorError::invalid(
            field,
            format!("must be a finite number, got {value}"),
        ))
    }
}
