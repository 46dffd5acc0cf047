//! The Python environment of the interop tests and benches (Cyclone DDS, `mcap`,
//! `mcap-ros2-support`, `rosbags`), made once by `tests/python-env.sh` with pinned
//! versions. One place, so that every crate's interop test skips the same way when pip is
//! unreachable.

use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The script that makes the environment.
pub fn python_env_script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/python-env.sh")
}

/// The interop interpreter, made on first use. `None`, after a loud message naming `what`
/// did not run, when pip cannot reach the package index (the script exits 3). Panics on
/// any other failure: a broken environment must fail the test, not skip it.
pub fn python_or_skip(what: &str) -> Option<PathBuf> {
    let out = Command::new("bash")
        .arg(python_env_script())
        .stderr(Stdio::inherit())
        .output()
        .expect("bash runs");
    match out.status.code() {
        Some(0) => Some(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())),
        Some(3) => {
            eprintln!(
                "\n\n*** SKIPPED: pip cannot reach the package index, so {what} did not run ***\n"
            );
            None
        }
        _ => panic!("python-env.sh failed: {out:?}"),
    }
}
