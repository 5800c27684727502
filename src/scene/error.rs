//! Scene errors: each names the key, the value and what is allowed.

use thiserror::Error;

/// Why a scene file was rejected. Nothing has been written when one of these is returned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {reason}")]
    Io { path: String, reason: String },
    /// TOML syntax, unknown key or wrong type (the TOML library's message shows the line).
    #[error("scene file is not valid: {0}")]
    Parse(String),
    /// A required key is absent.
    #[error("missing required key `{key}` ({allowed})")]
    Missing { key: String, allowed: String },
    /// A value outside its allowed range or set.
    #[error("invalid value for `{key}`: {value} (allowed: {allowed})")]
    OutOfRange {
        key: String,
        value: String,
        allowed: String,
    },
    /// A key that does not apply to this scene, or a combination that is not allowed.
    #[error("`{key}` = {value} is not allowed here: {why}")]
    Conflict {
        key: String,
        value: String,
        why: String,
    },
}

impl SceneError {
    /// Shorthand for [`SceneError::OutOfRange`].
    pub fn range(key: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        SceneError::OutOfRange {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
    /// Shorthand for [`SceneError::Missing`].
    pub fn missing(key: &str, allowed: &str) -> Self {
        SceneError::Missing {
            key: key.to_string(),
            allowed: allowed.to_string(),
        }
    }
    /// Shorthand for [`SceneError::Conflict`].
    pub fn conflict(key: &str, value: impl std::fmt::Display, why: &str) -> Self {
        SceneError::Conflict {
            key: key.to_string(),
            value: value.to_string(),
            why: why.to_string(),
        }
    }
}
