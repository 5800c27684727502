//! Checkpoint files: a small self-describing binary format (little-endian u64/f64 with a
//! magic header and a trailing FNV-1a 64-bit checksum of everything before it), written
//! atomically (write `*.tmp`, fsync, rename) so that a crash during the write never leaves a
//! half-written checkpoint in place, and a damaged file is refused instead of being resumed
//! from silently.

use std::io::Write;
use std::path::Path;

/// File magic and format version (02: with the trailing checksum; 03: SPH state with the
/// background pressure).
pub const MAGIC: &[u8; 8] = b"CHSPCK03";

/// FNV-1a 64-bit hash (the checkpoint checksum).
pub fn checksum(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Accumulates a checkpoint in memory.
#[derive(Default)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// A new checkpoint with the magic header and a kind tag.
    pub fn new(kind: u64) -> Self {
        let mut w = Writer {
            buf: MAGIC.to_vec(),
        };
        w.u64(kind);
        w
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.f64(*x);
        }
    }
    /// Write atomically to `path` (with the trailing checksum).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("tmp");
        {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&self.buf)?;
            f.write_all(&checksum(&self.buf).to_le_bytes())?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    }
}

/// Why a checkpoint could not be read.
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
}

/// Reads a checkpoint back.
pub struct Reader {
    data: Vec<u8>,
    pos: usize,
    path: String,
}

impl Reader {
    /// Open `path` and check the header and kind tag.
    pub fn open(path: &Path, kind: u64) -> Result<Self, CheckpointError> {
        let p = path.display().to_string();
        let data = std::fs::read(path).map_err(|e| CheckpointError::Io {
            path: p.clone(),
            source: e,
        })?;
        if data.len() < 8 || &data[..8] != MAGIC {
            return Err(CheckpointError::BadHeader { path: p });
        }
        if data.len() < 24 {
            return Err(CheckpointError::Damaged { path: p });
        }
        let (body, sum) = data.split_at(data.len() - 8);
        if checksum(body).to_le_bytes() != sum {
            return Err(CheckpointError::Damaged { path: p });
        }
        let mut data = data;
        data.truncate(data.len() - 8);
        let mut r = Reader {
            data,
            pos: 8,
            path: p,
        };
        if r.u64()? != kind {
            return Err(CheckpointError::BadHeader { path: r.path });
        }
        Ok(r)
    }
    fn take(&mut self, n: usize) -> Result<&[u8], CheckpointError> {
        if self.pos + n > self.data.len() {
            return Err(CheckpointError::Mismatch {
                path: self.path.clone(),
                what: "unexpected end of file".into(),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u64(&mut self) -> Result<u64, CheckpointError> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    pub fn f64(&mut self) -> Result<f64, CheckpointError> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    /// A vector that must have `expect` elements (or any length if None).
    pub fn f64s(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<f64>, CheckpointError> {
        let n = self.u64()? as usize;
        if let Some(e) = expect {
            if n != e {
                return Err(CheckpointError::Mismatch {
                    path: self.path.clone(),
                    what: format!("{what}: {n} values, scene needs {e}"),
                });
            }
        }
        (0..n).map(|_| self.f64()).collect()
    }
    /// Error for a value that does not match.
    pub fn mismatch(&self, what: &str) -> CheckpointError {
        CheckpointError::Mismatch {
            path: self.path.clone(),
            what: what.to_string(),
        }
    }
}

/// Truncate `path` to `len` bytes (drop rows written after the checkpoint).
pub fn truncate(path: &Path, len: u64) -> std::io::Result<()> {
    let f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.set_len(len)
}
