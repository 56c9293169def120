//! `spawn_app()` and one method per endpoint, so the tests read as what they check.

use dikslam::config::Config;
use dikslam::geometry::CameraIntrinsics;
use dikslam::service::Application;
use image::{DynamicImage, ImageFormat};
use reqwest::multipart::{Form, Part};
use reqwest::{Response, StatusCode};
use serde_json::{Value, json};
use std::net::SocketAddr;

pub struct TestApp {
    pub base: String,
    pub client: reqwest::Client,
    _dir: tempfile::TempDir,
}

/// A server on a free loopback port with a fresh database.
pub async fn spawn_app() -> TestApp {
    spawn_app_with(|_| {}).await
}

/// As [`spawn_app`], with the configuration adjusted first.
pub async fn spawn_app_with(adjust: impl FnOnce(&mut Config)) -> TestApp {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("dikslam.db");
    let mut config = Config::default();
    config.server.bind = SocketAddr::from(([127, 0, 0, 1], 0));
    config.store.db_path = db;
    adjust(&mut config);
    let app = Application::build(&config).await.unwrap();
    let addr = app.local_addr().unwrap();
    tokio::spawn(app.run_until(std::future::pending()));
    TestApp {
        base: format!("http://{addr}"),
        client: reqwest::Client::new(),
        _dir: dir,
    }
}

/// The small camera the tests use (80×60, Kinect field of view).
pub fn small_camera() -> CameraIntrinsics {
    CameraIntrinsics::kinect_640x480().scaled(80, 60)
}

pub fn small_camera_config() -> Value {
    json!({"sensors": {"camera": small_camera()}})
}

pub fn rgb_png(width: u32, height: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(width, height, |x, y| {
        image::Rgb([(x * 3) as u8, (y * 5) as u8, ((x + y) * 7) as u8])
    });
    encode(DynamicImage::ImageRgb8(img))
}

pub fn depth_png16(width: u32, height: u32) -> Vec<u8> {
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(width, height, |x, _| {
        image::Luma([5000 + x as u16 * 10])
    });
    encode(DynamicImage::ImageLuma16(img))
}

pub fn depth_png8(width: u32, height: u32) -> Vec<u8> {
    encode(DynamicImage::ImageLuma8(image::GrayImage::from_pixel(
        width,
        height,
        image::Luma([40]),
    )))
}

fn encode(img: DynamicImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, ImageFormat::Png).unwrap();
    out.into_inner()
}

/// A multipart frame: `meta` as given (text, so it may hold NaN), optional images.
pub fn frame_form(meta: &str, rgb: Option<Vec<u8>>, depth: Option<Vec<u8>>) -> Form {
    let mut form = Form::new().part(
        "meta",
        Part::text(meta.to_owned())
            .mime_str("application/json")
            .unwrap(),
    );
    if let Some(b) = rgb {
        form = form.part(
            "rgb",
            Part::bytes(b)
                .file_name("rgb.png")
                .mime_str("image/png")
                .unwrap(),
        );
    }
    if let Some(b) = depth {
        form = form.part(
            "depth",
            Part::bytes(b)
                .file_name("depth.png")
                .mime_str("image/png")
                .unwrap(),
        );
    }
    form
}

/// The meta JSON of a frame at `stamp` with odometry (x, 0, 0).
pub fn meta(stamp: f64, x: f64) -> String {
    json!({"stamp": stamp, "odometry": {"x": x, "y": 0.0, "theta": 0.0}}).to_string()
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn create_session(&self, body: Value) -> Response {
        self.client
            .post(self.url("/v1/sessions"))
            .json(&body)
            .send()
            .await
            .unwrap()
    }

    /// A new mapping session with the small camera; returns its id.
    pub async fn new_session(&self) -> String {
        let resp = self
            .create_session(json!({"name": "test", "config": small_camera_config()}))
            .await;
        assert_eq!(resp.status(), StatusCode::CREATED);
        let body: Value = resp.json().await.unwrap();
        body["id"].as_str().unwrap().to_owned()
    }

    pub async fn post_form(&self, id: &str, form: Form) -> Response {
        self.client
            .post(self.url(&format!("/v1/sessions/{id}/frames")))
            .multipart(form)
            .send()
            .await
            .unwrap()
    }

    /// Posts a full small RGB-D frame and returns its acknowledgement.
    pub async fn post_good_frame(&self, id: &str, stamp: f64, x: f64) -> Value {
        let resp = self
            .post_form(
                id,
                frame_form(
                    &meta(stamp, x),
                    Some(rgb_png(80, 60)),
                    Some(depth_png16(80, 60)),
                ),
            )
            .await;
        assert_eq!(
            resp.status(),
            StatusCode::OK,
            "{}",
            resp.text().await.unwrap()
        );
        resp.json().await.unwrap()
    }

    pub async fn get(&self, path: &str) -> Response {
        self.client.get(self.url(path)).send().await.unwrap()
    }

    pub async fn delete(&self, path: &str) -> Response {
        self.client.delete(self.url(path)).send().await.unwrap()
    }

    /// The body of a read as text, whatever its status.
    pub async fn get_text(&self, path: &str) -> String {
        self.get(path).await.text().await.unwrap()
    }

    pub async fn get_json(&self, path: &str) -> (StatusCode, Value) {
        let resp = self.get(path).await;
        let status = resp.status();
        (status, resp.json().await.unwrap_or(Value::Null))
    }

    pub async fn trajectory(&self, id: &str) -> Value {
        let (status, body) = self
            .get_json(&format!("/v1/sessions/{id}/trajectory"))
            .await;
        assert_eq!(status, StatusCode::OK);
        body
    }
}

/// Checks a refusal: status, problem+json content type, stable type slug, and the field.
pub async fn assert_problem(resp: Response, status: u16, slug: &str, field: Option<&str>) -> Value {
    assert_eq!(resp.status().as_u16(), status);
    assert_eq!(
        resp.headers()["content-type"],
        "application/problem+json",
        "problem content type"
    );
    let body: Value = resp.json().await.unwrap();
    assert_eq!(
        body["type"],
        format!("https://dikslam.dev/problems/{slug}"),
        "{body}"
    );
    assert_eq!(body["status"], status);
    if let Some(f) = field {
        assert_eq!(body["field"], f, "{body}");
    }
    body
}
