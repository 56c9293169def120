//! The one error type of the dataset readers: it names the file, and the line where there is one.

use crate::sensors::SensorError;
use std::path::PathBuf;
use thiserror::Error;

/// Why a dataset could not be read.
#[derive(Debug, Error)]
pub enum DatasetError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file ended early or its compressed stream is corrupt (e.g. a truncated `.gz`).
    #[error("{path}: unreadable after line {line}: {reason}")]
    Corrupt {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// A line that does not follow the format; `line` counts from 1.
    #[error("{path}:{line}: {reason}")]
    Parse {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// The file parses but its content cannot be used (no scans, mixed beam counts, ...).
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
    /// A frame the reader built was refused by the sensor validation.
    #[error("{path}: frame {index}: {source}")]
    Sensor {
        path: PathBuf,
        index: usize,
        source: SensorError,
    },
    /// The path's format could not be recognised, or its reader is not part of this build.
    #[error("{path}: {reason}")]
    Unsupported { path: PathBuf, reason: String },
}

impl DatasetError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn parse(path: impl Into<PathBuf>, line: usize, reason: impl Into<String>) -> Self {
        Self::Parse {
            path: path.into(),
            line,
            reason: reason.into(),
        }
    }

    pub(crate) fn invalid(path: impl Into<PathBuf>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.into(),
            reason: reason.into(),
        }
    }

    /// The line number for parse and corruption errors.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Parse { line, .. } | Self::Corrupt { line, .. } => Some(*line),
            _ => None,
        }
    }
}
