//! Checkpoint files: the envelope. A file is
//!
//! `MAGIC (8 bytes) ‖ postcard(header) ‖ postcard(state) ‖ FNV-1a 64 checksum (8 bytes, LE)`
//!
//! where header and state are any serde types (the drivers' checkpoint header and the solver
//! state, each described once by its `derive`). postcard is compact and deterministic (f64 as
//! its 8 little-endian bytes, integers as varints, no padding or maps), so the same state
//! always gives the same bytes. The file is written atomically (write `*.tmp`, fsync, rename),
//! so a crash during the write never leaves a half-written checkpoint in place, and a damaged
//! file is refused by the checksum instead of being resumed from silently.

use std::io::Write;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

/// File magic and format version (02: with the trailing checksum; 03: SPH state with the
/// background pressure; 04: serde/postcard header + state, physics fingerprint; 05: particle
/// kinds `Fluid | Wall(boundary)` instead of `Fluid | BottomWall | TopWall`; 06: the polymer
/// state tagged by `polymer.model`, fields or conformation moments).
pub const MAGIC: &[u8; 8] = b"CHSPCK06";

/// FNV-1a 64-bit hash (the checkpoint checksum).
pub fn checksum(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read checkpoint {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} is not a chainsph checkpoint of this version or kind")]
    BadHeader { path: String },
    #[error(
        "checkpoint {path} is damaged (checksum mismatch: truncated or modified after it was \
         written); it cannot be resumed from"
    )]
    Damaged { path: String },
    #[error("checkpoint {path} is truncated or does not match the scene ({what})")]
    Mismatch { path: String, what: String },
    #[error("cannot encode the checkpoint state: {0}")]
    Encode(#[source] postcard::Error),
}

/// Write `header` and `state` atomically to `path`.
pub fn save<H: Serialize, S: Serialize>(
    path: &Path,
    header: &H,
    state: &S,
) -> Result<(), CheckpointError> {
    let mut buf = MAGIC.to_vec();
    buf = postcard::to_extend(header, buf).map_err(CheckpointError::Encode)?;
    buf = postcard::to_extend(state, buf).map_err(CheckpointError::Encode)?;
    let io = |source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    };
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&buf).map_err(io)?;
        f.write_all(&checksum(&buf).to_le_bytes()).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// A checkpoint whose envelope (magic, checksum) is sound and whose header is read; the state
/// is decoded by [`Opened::state`] once the caller has checked the header.
pub struct Opened<H> {
    pub header: H,
    path: String,
    rest: Vec<u8>,
}

/// Open `path`, check magic and checksum, decode the header.
pub fn open<H: DeserializeOwned>(path: &Path) -> Result<Opened<H>, CheckpointError> {
    let p = path.display().to_string();
    let data = std::fs::read(path).map_err(|e| CheckpointError::Io {
        path: p.clone(),
        source: e,
    })?;
    if data.len() < 8 || &data[..8] != MAGIC {
        return Err(CheckpointError::BadHeader { path: p });
    }
    if data.len() < 16 {
        return Err(CheckpointError::Damaged { path: p });
    }
    let (body, sum) = data.split_at(data.len() - 8);
    if checksum(body).to_le_bytes() != sum {
        return Err(CheckpointError::Damaged { path: p });
    }
    let (header, rest) =
        postcard::take_from_bytes::<H>(&body[8..]).map_err(|e| CheckpointError::Mismatch {
            path: p.clone(),
            what: format!("header: {e}"),
        })?;
    Ok(Opened {
        header,
        rest: rest.to_vec(),
        path: p,
    })
}

impl<H> Opened<H> {
    /// Decode the state (the whole rest of the file).
    pub fn state<S: DeserializeOwned>(&self) -> Result<S, CheckpointError> {
        match postcard::take_from_bytes::<S>(&self.rest) {
            Ok((s, [])) => Ok(s),
            Ok((_, extra)) => Err(self.mismatch(format!("{} bytes after the state", extra.len()))),
            Err(e) => Err(self.mismatch(format!("state: {e}"))),
        }
    }

    /// The file path as shown in messages.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Error for a state that does not match the scene.
    pub fn mismatch(&self, what: impl Into<String>) -> CheckpointError {
        CheckpointError::Mismatch {
            path: self.path.clone(),
            what: what.into(),
        }
    }
}

/// Truncate `path` to `len` bytes (drop rows written after the checkpoint).
pub fn truncate(path: &Path, len: u64) -> std::io::Result<()> {
    let f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.set_len(len)
}
