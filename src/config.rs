//! The server's configuration: defaults, then a TOML file, then `DIKSLAM_*` environment
//! variables; validated once, when loaded.

use crate::store::Durability;
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why the configuration could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Toml {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("{var}: {reason}")]
    Env { var: String, reason: String },
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
}

/// Everything `dikslam serve` needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub server: ServerConfig,
    pub store: StoreConfig,
}

/// The HTTP side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServerConfig {
    /// Address to listen on; loopback by default because there is no authentication.
    pub bind: SocketAddr,
    /// Largest request body accepted; bigger ones get 413.
    pub body_limit_bytes: usize,
    /// Frames a session may have waiting; one more gets 429.
    pub queue_capacity: usize,
    /// What a 429 tells the client to wait, in seconds.
    pub retry_after_s: u32,
    /// Live sessions at most; one more is refused with 429.
    pub max_sessions: usize,
    /// Frames a session processes and commits together at most when it is behind.
    pub batch_max_frames: usize,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            body_limit_bytes: 16 * 1024 * 1024,
            queue_capacity: 8,
            retry_after_s: 1,
            max_sessions: 64,
            batch_max_frames: 16,
        }
    }
}

/// The database.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StoreConfig {
    pub db_path: PathBuf,
    pub durability: Durability,
}

impl Default for StoreConfig {
    fn default() -> Self {
        Self {
            db_path: PathBuf::from("dikslam.db"),
            durability: Durability::Normal,
        }
    }
}

impl Config {
    /// Defaults, overridden by `file` if given, then by `DIKSLAM_*` variables from `env`.
    pub fn load(
        file: Option<&Path>,
        env: impl IntoIterator<Item = (String, String)>,
    ) -> Result<Self, ConfigError> {
        let mut cfg = match file {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
                    path: path.to_owned(),
                    source,
                })?;
                toml::from_str(&text).map_err(|e| ConfigError::Toml {
                    path: path.to_owned(),
                    source: Box::new(e),
                })?
            }
            None => Config::default(),
        };
        for (var, value) in env {
            cfg.apply_env(&var, &value)?;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    fn apply_env(&mut self, var: &str, value: &str) -> Result<(), ConfigError> {
        fn parse<T: std::str::FromStr>(var: &str, value: &str) -> Result<T, ConfigError>
        where
            T::Err: std::fmt::Display,
        {
            value.parse().map_err(|e: T::Err| ConfigError::Env {
                var: var.to_owned(),
                reason: format!("{value:?}: {e}"),
            })
        }
        let s = &mut self.server;
        match var {
            "DIKSLAM_BIND" => s.bind = parse(var, value)?,
            "DIKSLAM_BODY_LIMIT_BYTES" => s.body_limit_bytes = parse(var, value)?,
            "DIKSLAM_QUEUE_CAPACITY" => s.queue_capacity = parse(var, value)?,
            "DIKSLAM_RETRY_AFTER_S" => s.retry_after_s = parse(var, value)?,
            "DIKSLAM_MAX_SESSIONS" => s.max_sessions = parse(var, value)?,
            "DIKSLAM_BATCH_MAX_FRAMES" => s.batch_max_frames = parse(var, value)?,
            "DIKSLAM_DB" => self.store.db_path = PathBuf::from(value),
            "DIKSLAM_DURABILITY" => {
                self.store.durability = match value {
                    "normal" => Durability::Normal,
                    "full" => Durability::Full,
                    _ => {
                        return Err(ConfigError::Env {
                            var: var.to_owned(),
                            reason: format!("{value:?}: expected normal or full"),
                        });
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Checks the values make sense together.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let s = &self.server;
        let positive = [
            ("server.body_limit_bytes", s.body_limit_bytes),
            ("server.queue_capacity", s.queue_capacity),
            ("server.max_sessions", s.max_sessions),
            ("server.batch_max_frames", s.batch_max_frames),
        ];
        for (field, v) in positive {
            if v == 0 {
                return Err(ConfigError::Invalid {
                    field,
                    reason: "must be at least 1".into(),
                });
            }
        }
        if self.store.db_path.as_os_str().is_empty() {
            return Err(ConfigError::Invalid {
                field: "store.db_path",
                reason: "must not be empty".into(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    #[test]
    fn defaults_bind_loopback() {
        let cfg = Config::load(None, env(&[])).unwrap();
        assert!(cfg.server.bind.ip().is_loopback());
        assert_eq!(cfg, Config::default());
    }

    #[test]
    fn environment_overrides_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(
            &path,
            "[server]\nqueue_capacity = 3\nbind = \"127.0.0.1:9000\"\n[store]\ndb_path = \"a.db\"\n",
        )
        .unwrap();
        let cfg =
            Config::load(Some(&path), env(&[("DIKSLAM_DB", "b.db"), ("HOME", "/x")])).unwrap();
        assert_eq!(cfg.server.queue_capacity, 3);
        assert_eq!(cfg.server.bind.port(), 9000);
        assert_eq!(cfg.store.db_path, PathBuf::from("b.db"));
    }

    #[test]
    fn bad_values_name_their_source() {
        let err = Config::load(None, env(&[("DIKSLAM_QUEUE_CAPACITY", "many")])).unwrap_err();
        assert!(err.to_string().starts_with("DIKSLAM_QUEUE_CAPACITY"));
        let err = Config::load(None, env(&[("DIKSLAM_QUEUE_CAPACITY", "0")])).unwrap_err();
        assert!(err.to_string().starts_with("server.queue_capacity"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, "[server]\nqueue = 3\n").unwrap();
        assert!(matches!(
            Config::load(Some(&path), env(&[])),
            Err(ConfigError::Toml { .. })
        ));
    }
}
