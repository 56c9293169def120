//! A small HTTP client of this API (reqwest), used by `dikslam demo`, the load benchmark and the
//! examples; it is also what a Rust robot would write. Frames are encoded as the server expects:
//! a `meta` JSON part, an `rgb` PNG and a 16-bit `depth` PNG.

use super::error::Problem;
use super::wire::{Closed, FrameAck, MapInfo, PoseEntry, SessionInfo};
use crate::sensors::{Frame, SensorError};
use image::{DynamicImage, ImageFormat};
use reqwest::multipart::{Form, Part};
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use thiserror::Error;

/// Why a client call failed.
#[derive(Debug, Error)]
pub enum ClientError {
    #[error("http: {0}")]
    Http(#[from] reqwest::Error),
    #[error("{} ({}): {}{}", .0.title, .0.status, .0.detail,
            .0.field.as_ref().map(|f| format!(" [field {f}]")).unwrap_or_default())]
    Refused(Problem),
    #[error("encoding the frame: {0}")]
    Encode(#[from] SensorError),
    #[error("unexpected answer {status}: {body}")]
    Unexpected { status: u16, body: String },
}

/// A frame ready to post.
#[derive(Debug, Clone)]
pub struct EncodedFrame {
    pub meta: String,
    pub rgb_png: Option<Vec<u8>>,
    pub depth_png: Option<Vec<u8>>,
}

impl EncodedFrame {
    /// Encodes a frame: meta JSON (stamp, odometry, scan), RGB as PNG, depth as 16-bit PNG.
    pub fn from_frame(frame: &Frame) -> Result<Self, SensorError> {
        let mut meta = json!({ "stamp": frame.stamp });
        if let Some(o) = &frame.odometry {
            meta["odometry"] = json!({"x": o.pose.x, "y": o.pose.y, "theta": o.pose.theta});
        }
        if let Some(s) = &frame.scan {
            let ranges: Vec<f32> = s
                .ranges_m
                .iter()
                .map(|r| r.unwrap_or(s.range_max_m + 1.0))
                .collect();
            meta["scan"] = json!({
                "angle_min_rad": s.angle_min_rad,
                "angle_max_rad": s.angle_max_rad(),
                "angle_increment_rad": s.angle_increment_rad,
                "range_min_m": s.range_min_m,
                "range_max_m": s.range_max_m,
                "ranges_m": ranges,
            });
        }
        let rgb_png = match &frame.rgb {
            Some(img) => {
                let mut out = std::io::Cursor::new(Vec::new());
                DynamicImage::ImageRgb8(img.clone())
                    .write_to(&mut out, ImageFormat::Png)
                    .map_err(|e| SensorError::invalid("rgb", e.to_string()))?;
                Some(out.into_inner())
            }
            None => None,
        };
        let depth_png = frame.depth.as_ref().map(|d| d.to_png()).transpose()?;
        Ok(Self {
            meta: meta.to_string(),
            rgb_png,
            depth_png,
        })
    }

    fn form(&self) -> Form {
        let mut form = Form::new().text("meta", self.meta.clone());
        if let Some(b) = &self.rgb_png {
            form = form.part("rgb", Part::bytes(b.clone()).file_name("rgb.png"));
        }
        if let Some(b) = &self.depth_png {
            form = form.part("depth", Part::bytes(b.clone()).file_name("depth.png"));
        }
        form
    }
}

/// A client of one server.
#[derive(Debug, Clone)]
pub struct Client {
    base: String,
    http: reqwest::Client,
}

impl Client {
    /// A client of the server at `base` (e.g. `http://127.0.0.1:8080`).
    pub fn new(base: impl Into<String>) -> Self {
        Self {
            base: base.into().trim_end_matches('/').to_owned(),
            http: reqwest::Client::new(),
        }
    }

    /// Starts a session: `body` is a `POST /v1/sessions` request.
    pub async fn create_session(&self, body: &Value) -> Result<SessionInfo, ClientError> {
        answer(
            self.http
                .post(format!("{}/v1/sessions", self.base))
                .json(body)
                .send()
                .await?,
        )
        .await
    }

    /// Posts one frame.
    pub async fn post_frame(
        &self,
        session: &str,
        frame: &EncodedFrame,
    ) -> Result<FrameAck, ClientError> {
        answer(
            self.http
                .post(format!("{}/v1/sessions/{session}/frames", self.base))
                .multipart(frame.form())
                .send()
                .await?,
        )
        .await
    }

    /// Saves the session's current map as a reference map.
    pub async fn save_map(&self, session: &str, name: &str) -> Result<MapInfo, ClientError> {
        answer(
            self.http
                .post(format!("{}/v1/sessions/{session}/maps", self.base))
                .json(&json!({ "name": name }))
                .send()
                .await?,
        )
        .await
    }

    /// Closes a session, optionally saving its map.
    pub async fn close(&self, session: &str, save_map: bool) -> Result<Closed, ClientError> {
        answer(
            self.http
                .delete(format!(
                    "{}/v1/sessions/{session}?save_map={save_map}",
                    self.base
                ))
                .send()
                .await?,
        )
        .await
    }

    /// The session's acknowledged trajectory.
    pub async fn trajectory(&self, session: &str) -> Result<Vec<PoseEntry>, ClientError> {
        self.get(&format!("/v1/sessions/{session}/trajectory"))
            .await
    }

    /// Any JSON read, e.g. `/v1/sessions/{id}/events`.
    pub async fn get<T: DeserializeOwned>(&self, path: &str) -> Result<T, ClientError> {
        answer(self.http.get(format!("{}{path}", self.base)).send().await?).await
    }

    /// Raw bytes of a read, e.g. a map image.
    pub async fn get_bytes(&self, path: &str) -> Result<Vec<u8>, ClientError> {
        let resp = self.http.get(format!("{}{path}", self.base)).send().await?;
        if resp.status().is_success() {
            Ok(resp.bytes().await?.to_vec())
        } else {
            Err(refusal(resp).await)
        }
    }
}

async fn answer<T: DeserializeOwned>(resp: reqwest::Response) -> Result<T, ClientError> {
    if resp.status().is_success() {
        Ok(resp.json().await?)
    } else {
        Err(refusal(resp).await)
    }
}

async fn refusal(resp: reqwest::Response) -> ClientError {
    let status = resp.status().as_u16();
    let body = resp.text().await.unwrap_or_default();
    match serde_json::from_str::<Problem>(&body) {
        Ok(p) => ClientError::Refused(p),
        Err(_) => ClientError::Unexpected { status, body },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{Odometry, Scan, SensorConfig};

    #[test]
    fn an_encoded_frame_parses_back_to_the_same_meta() {
        let scan = Scan::new(-0.2, 0.2, 0.1, 0.1, 5.0, &[1.0, 9.0, 2.0, 3.0, 4.0]).unwrap();
        let frame = Frame::new(
            2.5,
            Some(Odometry::new(1.0, -2.0, 0.3).unwrap()),
            None,
            None,
            Some(scan.clone()),
            &SensorConfig::default(),
        )
        .unwrap();
        let enc = EncodedFrame::from_frame(&frame).unwrap();
        let back = super::super::meta::parse_meta("meta", enc.meta.as_bytes()).unwrap();
        assert_eq!(back.stamp, 2.5);
        assert_eq!(back.odometry, frame.odometry);
        assert_eq!(back.scan, Some(scan));
    }
}
