//! What the training tests share: a Python that has torch (or a SKIPPED message), and a
//! script of the repository run with it.

use std::path::{Path, PathBuf};
use std::process::Command;

const PROBE: &str = "import torch, torchvision, numpy, PIL, onnx, onnxruntime";

/// The Python to train with, or `None` after a SKIPPED message.
pub fn torch_python(test: &str) -> Option<PathBuf> {
    let has_torch = |py: &Path| {
        Command::new(py)
            .args(["-c", PROBE])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if let Some(py) = std::env::var_os("GARVEY_TORCH_PYTHON") {
        let py = PathBuf::from(py);
        assert!(
            has_torch(&py),
            "GARVEY_TORCH_PYTHON={} cannot `{PROBE}`",
            py.display()
        );
        return Some(py);
    }
    let py = PathBuf::from("python3");
    if has_torch(&py) {
        return Some(py);
    }
    eprintln!(
        "\n\n*** SKIPPED {test}: no Python with torch, torchvision, numpy, PIL, \
         onnx and onnxruntime (GARVEY_TORCH_PYTHON is unset and python3 cannot `{PROBE}`), so \
         its training commands were not run ***\n"
    );
    None
}

/// Runs a script of the repository with `args` in `dir`; its stdout and stderr together.
pub fn run(py: &Path, dir: &Path, script: &str, args: &[&str]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let done = Command::new(py)
        .arg(root.join(script))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("run {script}: {e}"));
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&done.stdout),
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(done.status.success(), "{script} failed:\n{text}");
    text
}
