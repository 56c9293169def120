//! The served OpenAPI document and `openapi/openapi.yaml` (the contract) agree.
//! `DIKSLAM_BLESS_OPENAPI=1 cargo test openapi` rewrites the file from the server.

use crate::helpers::*;

#[tokio::test]
async fn the_served_document_matches_openapi_yaml() {
    let app = spawn_app().await;
    let served: utoipa::openapi::OpenApi = app.get("/openapi.json").await.json().await.unwrap();
    let served_yaml = served.to_yaml().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.yaml");
    if std::env::var_os("DIKSLAM_BLESS_OPENAPI").is_some() {
        std::fs::write(&path, &served_yaml).unwrap();
    }
    let contract = std::fs::read_to_string(&path).unwrap();
    assert!(
        served_yaml == contract,
        "the served OpenAPI document differs from openapi/openapi.yaml; \
         rerun with DIKSLAM_BLESS_OPENAPI=1 if the change is intended"
    );
    for path in [
        "/v1/sessions",
        "/v1/sessions/{id}/frames",
        "/v1/maps/{id}",
        "/metrics",
    ] {
        assert!(
            served.paths.paths.contains_key(path),
            "{path} is not documented"
        );
    }
}
