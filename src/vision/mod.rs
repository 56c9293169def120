//! Vision: illumination filters (shadow, highlight) on parallel bands, and Fourier signatures
//! for place recognition.

pub mod filters;
pub mod signature;

pub use signature::{Signature, SignatureConfig, SignatureError, SignatureKind, dis, sim, sim_abs};
