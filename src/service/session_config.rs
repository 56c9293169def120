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
    let mut merged = serde_json::to_value(&base).map_err(|e| invalid("config", e.to_string()))?;
    if let Some(overrides) = &req.config {
        let Value::Object(o) = overrides else {
            return Err(invalid("config", "must be a JSON object".to_owned()));
        };
        if o.contains_key("mode") {
            return Err(invalid(
                "config.mode",
                "set the mode at the top level".to_owned(),
            ));
        }
        merge(&mut merged, o, "config")?;
    }
    if let Value::Object(m) = &mut merged {
        m.insert("mode".into(), Value::String(mode.clone()));
    }
    let config: SessionConfig =
        serde_json::from_value(merged).map_err(|e| invalid("config", e.to_string()))?;
    Ok((config, mode))
}

/// Writes `overrides` into `base`, refusing keys `base` does not have.
fn merge(base: &mut Value, overrides: &Map<String, Value>, path: &str) -> Result<(), ApiError> {
    let Value::Object(target) = base else {
        return Err(invalid(path, "is not an object".to_owned()));
    };
    for (key, value) in overrides {
        let field = format!("{path}.{key}");
        match target.get_mut(key) {
            None => return Err(invalid(&field, "is not a configuration key".to_owned())),
            Some(slot @ Value::Object(_)) => match value {
                Value::Object(inner) => merge(slot, inner, &field)?,
                _ => *slot = value.clone(),
            },
            Some(slot) => *slot = value.clone(),
        }
    }
    Ok(())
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
