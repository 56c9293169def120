//! The live stream of a session over WebSocket: one JSON text message per pose
//! (`{"type":"pose",...}`) and per event (`{"type":"event",...}`), and one per change of the
//! session's path plan (`{"type":"plan",...}`, see `POST .../plan`).

use crate::service::error::{ApiError, Problem};
use crate::service::state::AppState;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::response::Response;
use std::sync::Arc;
use tokio::sync::broadcast;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(stream))
}

/// Upgrades to a WebSocket carrying the session's poses, events and plan changes
/// (`{"type":"plan","version":n,"plan":{...}}` or `"problem"`) as they happen. A client
/// that falls behind by more than 256 messages gets a `{"type":"lagged","missed":n}` message.
#[utoipa::path(
    get, path = "/v1/sessions/{id}/stream", tag = "reads",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 101, description = "Switching to WebSocket"),
        (status = 404, description = "Unknown session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Session not live", body = Problem, content_type = "application/problem+json"),
    )
)]
async fn stream(
    State(app): State<AppState>,
    Path(id): Path<String>,
    ws: WebSocketUpgrade,
) -> Result<Response, ApiError> {
    let handle = app.live(&id).await?;
    let rx = handle.subscribe();
    Ok(ws.on_upgrade(move |socket| forward(socket, rx)))
}

async fn forward(mut socket: WebSocket, mut rx: broadcast::Receiver<Arc<str>>) {
    loop {
        tokio::select! {
            msg = rx.recv() => {
                let text = match msg {
                    Ok(t) => t.to_string(),
                    Err(broadcast::error::RecvError::Lagged(n)) => {
                        format!("{{\"type\":\"lagged\",\"missed\":{n}}}")
                    }
                    Err(broadcast::error::RecvError::Closed) => break,
                };
                if socket.send(Message::Text(text.into())).await.is_err() {
                    break;
                }
            }
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => {}
            },
        }
    }
    let _ = socket.send(Message::Close(None)).await;
}
