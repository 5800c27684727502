//! Scenes: parse and validate a TOML scene file into typed parameters (the drivers that run
//! them live in [`crate::run`]).
//!
//! * `kind = "homogeneous"`: the polymer core alone in a prescribed flow (no SPH).
//! * `kind = "couette" | "poiseuille"`: channel flows (SPH or the 1-D channel solver).

pub mod error;
pub mod fingerprint;
pub mod raw;
pub mod validate;

pub use error::SceneError;
pub use fingerprint::{Fingerprint, KeyChange};
pub use validate::*;

/// Read and validate a scene file.
pub fn load(path: &std::path::Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    parse_scene(&text)
}
