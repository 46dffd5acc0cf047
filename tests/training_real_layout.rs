//! The three training commands on the real SUN RGB-D layout (issue #23):
//! `training/make_real_layout_fixture.py` writes a 10-frame folder exactly as the Frustum
//! PointNets toolbox exports it (train_data_idx.txt / val_data_idx.txt with unpadded ids,
//! jpg frames of two sizes, column-major calib with 1-based K, raw class names, a
//! `curtain`, a 17-token line, a malformed line at label_dimension/000006.txt:2, NaN depth
//! rows, `scenes.txt` with `furniture_store`), and `training/detector2d`,
//! `training/frustum` and `training/soor` each train on it for a few steps with
//! `--format sunrgbd`: each must succeed, write its ONNX model and sidecar, and print one
//! skip report naming what it left out.
//!
//!     GARVEY_TORCH_PYTHON=/path/to/venv/bin/python \
//!         cargo test --test training_real_layout -- --nocapture
//!
//! Needs a Python with torch, torchvision, numpy, Pillow, onnx and onnxruntime:
//! `$GARVEY_TORCH_PYTHON` when set (then a Python without them fails the test: it was
//! asked for), else `python3` when it has them; otherwise the test prints SKIPPED and why,
//! and passes. Everything goes to cargo's git-ignored target tmp dir, never the source
//! tree. One torch thread, one command at a time: about 30 s on 2 shared cores.

#[path = "common/python.rs"]
mod python;

use python::{run, torch_python};
use std::path::Path;

/// The one skip-report line of a run.
fn skip_report(out: &str) -> &str {
    let lines: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("skip report: "))
        .collect();
    assert_eq!(lines.len(), 1, "one skip report, not {lines:?}:\n{out}");
    lines[0]
}

/// The model and its sidecar exist, and the sidecar's metrics are the val split's.
fn assert_model(onnx: &Path) {
    let sidecar = onnx.with_extension("toml");
    assert!(onnx.is_file(), "{} is missing", onnx.display());
    let text =
        std::fs::read_to_string(&sidecar).unwrap_or_else(|e| panic!("{}: {e}", sidecar.display()));
    assert!(
        text.contains("split = \"val\""),
        "{}:\n{text}",
        sidecar.display()
    );
}

/// What every command reads: the unknown `curtain` and the malformed line, by file:line.
fn assert_label_skips(report: &str) {
    assert!(
        report.contains("labels of unknown object classes: 'curtain' 3 (first "),
        "{report}"
    );
    assert!(
        report.contains("1 malformed label lines (first ")
            && report.contains("label_dimension/000006.txt:2: expected 13 tokens"),
        "{report}"
    );
}

#[test]
fn each_training_command_trains_on_a_sunrgbd_toolbox_export() {
    let Some(py) = torch_python("training_real_layout") else {
        return;
    };
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("training_real_layout");
    // The training commands resume from checkpoints in their work folders: start clean.
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let at = |name: &str| tmp.join(name).to_str().expect("a UTF-8 path").to_string();
    let data = at("fixture");
    let common = [
        "--data",
        data.as_str(),
        "--format",
        "sunrgbd",
        "--threads",
        "1",
    ];
    run(
        &py,
        &tmp,
        "training/make_real_layout_fixture.py",
        &[data.as_str()],
    );

    let (d2d, detector) = (at("d2d"), at("d2d/detector2d.onnx"));
    let mut args = common.to_vec();
    args.extend(["--steps", "2", "--batch", "2", "--eval-frames", "2"]);
    args.extend(["--min-class-count", "2", "--fp32-weights"]);
    args.extend(["--work-dir", d2d.as_str(), "--out", detector.as_str()]);
    let out = run(&py, &tmp, "training/detector2d/train.py", &args);
    assert!(
        out.contains("the val split val_data_idx.txt serves as the test split"),
        "{out}"
    );
    assert_label_skips(skip_report(&out));
    assert_model(Path::new(&detector));

    let (fpn, frustum) = (at("fpn"), at("fpn/frustum_pointnet.onnx"));
    let mut args = common.to_vec();
    args.extend(["--steps", "2", "--batch", "8", "--min-class-count", "2"]);
    args.extend(["--work-dir", fpn.as_str(), "--out", frustum.as_str()]);
    let out = run(&py, &tmp, "training/frustum/train.py", &args);
    let report = skip_report(&out);
    assert_label_skips(report);
    assert!(
        report.contains("4 depth rows that are not 6 finite numbers (first ")
            && report.contains("depth/000004.txt:6: token 1: 'NaN' is not a finite number"),
        "{report}"
    );
    assert_model(Path::new(&frustum));

    let (soor, work) = (at("soor"), at("soor/work"));
    let mut args = common.to_vec();
    args.extend(["--models", "soor3d_pairs,bag", "--epochs", "1"]);
    args.extend(["--min-per-class", "2", "--restart"]);
    args.extend(["--out", soor.as_str(), "--work", work.as_str()]);
    let out = run(&py, &tmp, "training/soor/train.py", &args);
    let report = skip_report(&out);
    assert_label_skips(report);
    assert!(
        report.contains("1 frames of unknown scene classes: 'furniture_store' 1 (first ")
            && report.contains("scenes.txt:10)"),
        "{report}"
    );
    assert!(
        out.contains("{'train': 6, 'val': 3, 'test': 3} scenes"),
        "{out}"
    );
    for model in ["soor_gru_pairs.onnx", "scene_bag_of_objects.onnx"] {
        assert_model(&Path::new(&soor).join(model));
    }
}
