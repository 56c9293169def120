//! The simulator's error type.

use thiserror::Error;

/// Why a simulation could not be set up or written.
#[derive(Debug, Error)]
pub enum SimError {
    /// The world file is malformed or inconsistent.
    #[error("world: {0}")]
    World(String),
    /// The options make no sense (zero frames, negative rate, ...).
    #[error("options: {0}")]
    Options(String),
    #[error(transparent)]
    Sensor(#[from] crate::sensors::SensorError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// Encoding an image or a JSON file failed.
    #[error("encode: {0}")]
    Encode(String),
}

impl SimError {
    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}
