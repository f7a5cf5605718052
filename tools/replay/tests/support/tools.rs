//! Outside tools of the tests (Python rerun-sdk, Chromium, the npm harness): a missing tool fails the
//! test (`tools/test.sh` installs them all).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The tool's value; panics, naming what is missing, when it is not there.
pub fn require<T>(present: Result<T, String>) -> T {
    present.unwrap_or_else(|why| panic!("{why}; install it (see tools/replay/README.md; tools/test.sh does)"))
}

/// The Python interpreter of the checks: `GEARSFD_PYTHON`, default `python3`.
pub fn python() -> String {
    std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

/// Does the Python interpreter have rerun-sdk 0.36.3?
pub fn rerun_sdk() -> Result<(), String> {
    let py = python();
    let out = Command::new(&py).args(["-c", "import rerun; print(rerun.__version__)"]).output();
    match out {
        Ok(o) if o.status.success() && String::from_utf8_lossy(&o.stdout).trim() == "0.36.3" => Ok(()),
        Ok(o) => Err(format!(
            "{py} has no rerun-sdk 0.36.3 (printed {:?}, {})",
            String::from_utf8_lossy(&o.stdout).trim(),
            String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("")
        )),
        Err(e) => Err(format!("cannot run {py}: {e}")),
    }
}

/// The Chromium executable: `GEARSFD_CHROMIUM`, default Debian's `/usr/bin/chromium`.
pub fn chromium() -> Result<String, String> {
    let path = std::env::var("GEARSFD_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".to_owned());
    match Command::new(&path).arg("--version").output() {
        Ok(o) if o.status.success() => Ok(path),
        Ok(o) => Err(format!("{path} --version failed: {}", String::from_utf8_lossy(&o.stderr))),
        Err(e) => Err(format!("no Chromium at {path}: {e}")),
    }
}

/// tools/browser with its npm packages installed (`npm ci`).
pub fn browser_harness() -> Result<PathBuf, String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../browser");
    if !dir.join("node_modules/playwright-core/package.json").is_file() {
        return Err(format!("{} has no node_modules/playwright-core (run `npm ci` there)", dir.display()));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(dir),
        _ => Err("no `node` on PATH".to_owned()),
    }
}

/// Run the replay binary of this build (test profile).
pub fn replay(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd-replay")).args(args).output().unwrap()
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}
