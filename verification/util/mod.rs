//! Helpers shared by the CLI robustness tests (`mod util;` in each test file).

use std::path::Path;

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
