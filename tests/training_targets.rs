//! The target verifier's training command (`training/targets/verifier.py`) on three small
//! `garvey sim export-targets` exports: one as `--data` (its train and val splits), one
//! as `--extra` (more training crops, every split) and one as `--threshold-data` (where
//! the per-class thresholds and the sidecar's metrics are measured). It must train a few
//! steps, write the ONNX model and a sidecar that names all three exports.
//!
//!     GARVEY_TORCH_PYTHON=/path/to/venv/bin/python \
//!         cargo test --test training_targets -- --nocapture
//!
//! Needs the same Python as `tests/training_real_layout.rs` (else SKIPPED, and passes).
//! About 10 s on 2 shared cores; everything goes to cargo's target tmp dir.

#[path = "common/python.rs"]
mod python;

use python::{run, torch_python};
use std::path::Path;
use std::process::Command;

/// A 6-building export with one look per target and one negative look per building.
fn export(dir: &Path, first_seed: u64) -> String {
    let out = dir.join(format!("targets_{first_seed}"));
    let seed = first_seed.to_string();
    let done = Command::new(env!("CARGO_BIN_EXE_garvey"))
        .args([
            "sim",
            "export-targets",
            "--first-seed",
            &seed,
            "--buildings",
            "6",
        ])
        .args([
            "--looks-per-target",
            "1",
            "--negative-looks",
            "1",
            "--overwrite",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run garvey");
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    out.to_str().expect("a UTF-8 path").to_string()
}

#[test]
fn the_verifier_trains_on_more_exports_and_chooses_thresholds_on_another() {
    let Some(py) = torch_python("training_targets") else {
        return;
    };
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("training_targets");
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    // Seeds 900010-900015 have train and val buildings; the others need none.
    let (data, extra, thresholds) = (
        export(&tmp, 900_010),
        export(&tmp, 900_000),
        export(&tmp, 900_020),
    );
    let at = |name: &str| tmp.join(name).to_str().expect("a UTF-8 path").to_string();
    let (frames, work, out) = (at("frames"), at("work"), at("out"));
    let log = run(
        &py,
        &tmp,
        "training/targets/verifier.py",
        &[
            "--data",
            &data,
            "--extra",
            &extra,
            "--threshold-data",
            &thresholds,
            "--frames-dir",
            &frames,
            "--work-dir",
            &work,
            "--out-dir",
            &out,
            "--steps",
            "3",
            "--batch",
            "16",
            "--threads",
            "1",
            "--eval-every",
            "1000",
        ],
    );
    assert!(log.contains(&format!("--extra {extra}: ")), "{log}");
    assert!(
        Path::new(&out).join("target_verifier.onnx").is_file(),
        "{log}"
    );
    let sidecar = std::fs::read_to_string(Path::new(&out).join("target_verifier.toml")).unwrap();
    assert!(
        sidecar.contains(&format!("{data}: ")) && sidecar.contains(&format!("--extra {extra}: ")),
        "{sidecar}"
    );
    assert!(
        sidecar.contains(&format!("looks = \"{thresholds}: every frame, ")),
        "{sidecar}"
    );
    assert!(sidecar.contains("class_thresholds = ["), "{sidecar}");
}
