//! dikslam: a networked DIK-SLAM service. The engine (`sensors`, `vision`, `slam`, `nav`, `eval`)
//! is synchronous and deterministic; `store` and `service` wrap it; `sim` and `datasets` only
//! produce frames.

pub mod allocator;
pub mod config;
pub mod datasets;
pub mod eval;
pub mod geometry;
pub mod nav;
pub mod sensors;
pub mod service;
pub mod sim;
pub mod slam;
pub mod store;
pub mod vision;
