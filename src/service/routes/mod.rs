//! One file per HTTP resource, each with its own `router()`.

pub mod frames;
pub mod health;
pub mod live;
pub mod maps;
pub mod plan;
pub mod reads;
pub mod sessions;
pub mod stream;
