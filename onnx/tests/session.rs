//! End-to-end: provision ONNX Runtime (from the cache, or PyPI on a fresh machine, or
//! `ORT_DYLIB_PATH`), load tiny models with sidecars, run one, and refuse broken ones.

use garvey_onnx::sidecar::{Dim, ElementType, ModelSidecar};
use garvey_onnx::test_model::{spec, unary_model};
use garvey_onnx::{ModelSession, OnnxError, output_tensor};
use std::path::Path;

const SIDECAR: &str = r#"
format = 1
classes = ["a", "b", "c"]

[model]
name = "relu"
kind = "test"
opset = 17

[[inputs]]
name = "x"
dtype = "float32"
shape = ["batch", 3]

[[outputs]]
name = "y"
dtype = "float32"
shape = ["batch", 3]

[training]
description = "none: built by garvey-onnx's test_model"
"#;

fn write_relu(dir: &Path) -> std::path::PathBuf {
    let x = spec(
        "x",
        ElementType::Float32,
        &[Dim::Symbolic("batch".into()), Dim::Fixed(3)],
    );
    let y = spec(
        "y",
        ElementType::Float32,
        &[Dim::Symbolic("batch".into()), Dim::Fixed(3)],
    );
    let model = dir.join("relu.onnx");
    std::fs::write(&model, unary_model("Relu", &x, &y)).unwrap();
    model
}

#[test]
fn loads_checks_and_runs_a_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_relu(dir.path());
    std::fs::write(dir.path().join("relu.toml"), SIDECAR).unwrap();
    let mut m = ModelSession::load(&model, &["y"]).unwrap();
    assert_eq!(m.sidecar.classes, ["a", "b", "c"]);
    let input =
        ort::value::Tensor::from_array(([2usize, 3], vec![-1.0f32, 2.0, -3.0, 4.0, 0.5, -0.5]))
            .unwrap();
    let outputs = m.session.run(ort::inputs!["x" => input]).unwrap();
    let (shape, y) = output_tensor::<f32>(&outputs, "y", &model).unwrap();
    assert_eq!(&**shape, &[2, 3]);
    assert_eq!(y, &[0.0, 2.0, 0.0, 4.0, 0.5, 0.0]);
    // An absent output or another element type is an error naming the model, not a panic.
    let err = output_tensor::<f32>(&outputs, "boxes", &model)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("relu.onnx") && err.contains("no output `boxes` (outputs: y)"),
        "{err}"
    );
    let err = output_tensor::<i64>(&outputs, "y", &model)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("relu.onnx") && err.contains("output `y`"),
        "{err}"
    );
}

#[test]
fn refuses_a_model_without_an_output_its_caller_reads() {
    // A detector-like graph whose graph and sidecar agree, but which has no `boxes`.
    let dir = tempfile::tempdir().unwrap();
    let shape = [Dim::Symbolic("detections".into())];
    let image = spec("image", ElementType::Float32, &shape);
    let scores = spec("scores", ElementType::Float32, &shape);
    let model = dir.path().join("det.onnx");
    std::fs::write(&model, unary_model("Identity", &image, &scores)).unwrap();
    let sidecar = SIDECAR
        .replace("name = \"x\"", "name = \"image\"")
        .replace("name = \"y\"", "name = \"scores\"")
        .replace("[\"batch\", 3]", "[\"detections\"]");
    std::fs::write(dir.path().join("det.toml"), sidecar).unwrap();
    assert!(ModelSession::load(&model, &["scores"]).is_ok());
    let err = ModelSession::load(&model, &["boxes", "labels", "scores"]).unwrap_err();
    assert!(matches!(err, OnnxError::MissingOutputs { .. }), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("det.onnx"), "{msg}");
    assert!(
        msg.contains("has no output `boxes`, `labels`") && msg.contains("its outputs: `scores`"),
        "{msg}"
    );
}

#[test]
fn refuses_a_sidecar_that_does_not_match() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_relu(dir.path());
    let bad = SIDECAR.replace("name = \"y\"", "name = \"probs\"").replace(
        "shape = [\"batch\", 3]\n\n[training]",
        "shape = [\"batch\", 4]\n\n[training]",
    );
    std::fs::write(dir.path().join("relu.toml"), bad).unwrap();
    let err = ModelSession::load(&model, &["y"]).unwrap_err();
    assert!(matches!(err, OnnxError::Mismatch { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("relu.onnx") && msg.contains("relu.toml"),
        "{msg}"
    );
    assert!(
        msg.contains("graph output `y` is not in the sidecar"),
        "{msg}"
    );
}

#[test]
fn refuses_missing_and_corrupt_files_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_relu(dir.path());
    // No sidecar.
    let err = ModelSession::load(&model, &["y"]).unwrap_err().to_string();
    assert!(err.contains("relu.toml"), "{err}");
    // No model.
    let err = ModelSession::load(&dir.path().join("absent.onnx"), &["y"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("absent.onnx") && err.contains("not found"),
        "{err}"
    );
    // Corrupt model.
    let corrupt = dir.path().join("corrupt.onnx");
    std::fs::write(&corrupt, b"\x08\x08garbage that is not protobuf").unwrap();
    std::fs::write(dir.path().join("corrupt.toml"), SIDECAR).unwrap();
    let err = ModelSession::load(&corrupt, &["y"]).unwrap_err();
    assert!(matches!(err, OnnxError::Model { .. }), "{err}");
    assert!(err.to_string().contains("corrupt.onnx"), "{err}");
    // Corrupt sidecar.
    std::fs::write(dir.path().join("relu.toml"), "format = 1\n[model\n").unwrap();
    let err = ModelSidecar::load(&dir.path().join("relu.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("relu.toml:2:"), "{err}");
}
