//! Turns a `POST /v1/sessions` body into an engine configuration: the preset, overridden key by
//! key by the client's `config`, refusing unknown keys and invalid values with their field.

use super::error::ApiError;
use super::wire::CreateSession;
use crate::slam::SessionConfig;
use serde_json::{Map, Value};

/// The session modes the API accepts.
pub const MODES: [&str; 3] = ["mapping", "localization", "auto"];

/// The engine configuration and mode a create request asks for.
pub fn resolve(req: &CreateSession) -> Result<(SessionConfig, String), ApiError> {
    let mode = req.mode.clone().unwrap_or_else(|| "mapping".into());
    if !MODES.contains(&mode.as_str()) {
        return Err(invalid("mode", format!("{mode:?} is not one of {MODES:?}")));
    }
    let base = SessionConfig::preset(req.preset.as_deref().unwrap_or("auto"))
        .map_err(|e| invalid("preset", e.reason))?;
    let mut overrides = req
        .config
        .clone()
        .unwrap_or_else(|| Value::Object(Map::new()));
    let Value::Object(o) = &mut overrides else {
        return Err(invalid("config", "must be a JSON object".to_owned()));
    };
    if o.contains_key("mode") {
        return Err(invalid(
            "config.mode",
            "set the mode at the top level".to_owned(),
        ));
    }
    o.insert("mode".into(), Value::String(mode.clone()));
    let config = base
        .with_overrides(&overrides)
        .map_err(|e| invalid(&e.field, e.reason))?;
    Ok((config, mode))
}

fn invalid(field: &str, detail: String) -> ApiError {
    ApiError::InvalidConfig {
        field: field.to_owned(),
        detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn req(config: Value) -> CreateSession {
        CreateSession {
            config: Some(config),
            ..CreateSession::default()
        }
    }

    #[test]
    fn overrides_reach_nested_fields() {
        let (cfg, mode) =
            resolve(&req(json!({"seed": 7, "sensors": {"depth_scale": 1000.0}}))).unwrap();
        assert_eq!(
            (cfg.seed, cfg.sensors.depth_scale, mode.as_str()),
            (7, 1000.0, "mapping")
        );
        assert_eq!(cfg.mode, crate::slam::SessionMode::Mapping);
        assert_eq!(cfg.sensors.camera, SessionConfig::default().sensors.camera);
    }

    #[test]
    fn unknown_keys_bad_types_and_modes_name_their_field() {
        let field = |r: &CreateSession| resolve(r).unwrap_err().problem().field.unwrap();
        assert_eq!(
            field(&req(json!({"sensors": {"dpth": 1}}))),
            "config.sensors.dpth"
        );
        assert_eq!(field(&req(json!({"seed": "x"}))), "config");
        let bad_mode = CreateSession {
            mode: Some("flying".into()),
            ..CreateSession::default()
        };
        assert_eq!(field(&bad_mode), "mode");
        let baseline = CreateSession {
            preset: Some("baseline-mcl".into()),
            mode: Some("auto".into()),
            ..CreateSession::default()
        };
        let (cfg, _) = resolve(&baseline).unwrap();
        assert!(!cfg.stages.kidnap_recovery);
        assert_eq!(cfg.mode, crate::slam::SessionMode::Auto);
        let unknown = CreateSession {
            preset: Some("fast".into()),
            ..CreateSession::default()
        };
        assert_eq!(field(&unknown), "preset");
    }
}
