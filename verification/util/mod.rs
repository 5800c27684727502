//! Helpers shared by the CLI tests (`mod util;` in each test file): temporary directories,
//! running the `chainsph` binary, reading its outputs, and the kill -9 / checkpoint harness.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_chainsph");

/// A fresh directory under the system temp dir ([`tempfile`]); removed on drop unless the
/// test panicked (then kept for inspection).
pub struct TempDir(tempfile::TempDir);

impl TempDir {
    pub fn new(name: &str) -> Self {
        let d = tempfile::Builder::new()
            .prefix(&format!("chainsph_{name}_"))
            .tempdir()
            .expect("create temp dir");
        TempDir(d)
    }
    pub fn path(&self) -> &Path {
        self.0.path()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.disable_cleanup(true);
            eprintln!("keeping {} for inspection", self.0.path().display());
        }
    }
}

pub fn cmd(threads: Option<usize>) -> Command {
    let mut c = Command::new(BIN);
    c.env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE");
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t.to_string());
    }
    c
}

pub fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write scene");
    p
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Run `chainsph run SCENE --out OUT` to completion.
pub fn run_to_end(scene: &Path, out: &Path, threads: usize, extra: &[&str]) -> Output {
    cmd(Some(threads))
        .arg("run")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("spawn chainsph")
}

/// The CSV outputs of a run directory.
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    pub history: Vec<u8>,
    pub profile: Option<Vec<u8>>,
}

pub fn outputs(dir: &Path) -> Outputs {
    Outputs {
        history: std::fs::read(dir.join("history.csv")).unwrap_or_default(),
        profile: std::fs::read(dir.join("profile.csv")).ok(),
    }
}

/// Every line has the header's column count, every value parses as a finite number, and
/// the file ends with a newline (no half-written row).
pub fn assert_complete_csv(bytes: &[u8], what: &str) {
    let s = std::str::from_utf8(bytes).unwrap_or_else(|e| panic!("{what} is not UTF-8: {e}"));
    assert!(
        s.ends_with('\n'),
        "{what} does not end with a newline (half-written last row): {:?}",
        s.lines().last()
    );
    let mut lines = s.lines();
    let header = lines.next().unwrap_or_else(|| panic!("{what} is empty"));
    let ncol = header.split(',').count();
    for (i, l) in lines.enumerate() {
        let cols: Vec<&str> = l.split(',').collect();
        assert_eq!(
            cols.len(),
            ncol,
            "{what} row {}: {} columns, header has {ncol}: {l:?}",
            i + 1,
            cols.len()
        );
        for c in cols {
            let v: f64 = c
                .parse()
                .unwrap_or_else(|_| panic!("{what} row {}: {c:?} is not a number", i + 1));
            assert!(
                v.is_finite(),
                "{what} row {}: non-finite value {c:?}",
                i + 1
            );
        }
    }
}

pub fn lines_in(path: &Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Poll until `cond` holds (every 2 ms) or the child exits; panics after 60 s.
pub fn wait_until(child: &mut Child, what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    loop {
        if cond() {
            return;
        }
        if let Ok(Some(st)) = child.try_wait() {
            panic!("the run ended ({st}) before {what}; make the scene longer");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

pub fn only_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// One observation of checkpoint.bin while the run is going.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    pub ino: u64,
    pub len: u64,
    /// Magic header present and the trailing checksum matches the rest: a whole file.
    pub complete: bool,
}

pub fn look(path: &Path) -> Option<Seen> {
    use std::io::Read;
    use std::os::unix::fs::MetadataExt;
    let mut f = std::fs::File::open(path).ok()?;
    let m = f.metadata().ok()?;
    let mut data = Vec::new();
    // read through the handle we opened: the file as it was, not a later replacement
    let complete = f.read_to_end(&mut data).is_ok()
        && data.len() >= 16
        && &data[..8] == chainsph::output::checkpoint::MAGIC
        && {
            let (body, sum) = data.split_at(data.len() - 8);
            chainsph::output::checkpoint::checksum(body).to_le_bytes() == sum
        };
    Some(Seen {
        ino: m.ino(),
        len: m.len(),
        complete,
    })
}

/// Run `text` with `--checkpoint-every every`, kill -9 it after at least two checkpoints
/// and a few more rows, and return the run directory and the checkpoint observations.
pub fn run_and_kill(d: &TempDir, text: &str, every: &str) -> (PathBuf, Vec<Seen>) {
    let scene = write_scene(d.path(), "scene_in.toml", text);
    let out = d.path().join("out");
    let mut child = cmd(Some(2))
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .arg("--checkpoint-every")
        .arg(every)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let ck = out.join("checkpoint.bin");
    let h = out.join("history.csv");
    let mut seen: Vec<Seen> = Vec::new();
    let mut rows_at_second = usize::MAX;
    wait_until(&mut child, "two checkpoints and three more rows", || {
        if let Some(s) = look(&ck) {
            if seen.last() != Some(&s) {
                seen.push(s);
            }
        }
        let inos: std::collections::BTreeSet<u64> = seen.iter().map(|s| s.ino).collect();
        if inos.len() >= 2 && rows_at_second == usize::MAX {
            rows_at_second = lines_in(&h);
        }
        rows_at_second != usize::MAX && lines_in(&h) >= rows_at_second + 3
    });
    child.kill().expect("kill -9");
    let _ = child.wait();
    (out, seen)
}
