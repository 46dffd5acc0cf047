//! Tiny ONNX graphs built in memory, for tests (of this crate and of crates that load
//! models): one node from one input to one output, with the declared names, element types
//! and shapes. Written as raw protobuf so tests need neither Python nor committed binaries.

use crate::sidecar::{Dim, ElementType, TensorSpec};

/// ONNX `TensorProto.DataType` code of an element type.
fn onnx_elem_type(t: ElementType) -> u64 {
    match t {
        ElementType::Float32 => 1,
        ElementType::Uint8 => 2,
        ElementType::Int8 => 3,
        ElementType::Int32 => 6,
        ElementType::Int64 => 7,
        ElementType::Bool => 9,
        ElementType::Float16 => 10,
        ElementType::Float64 => 11,
    }
}

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn field_varint(field: u32, v: u64, out: &mut Vec<u8>) {
    varint(u64::from(field) << 3, out);
    varint(v, out);
}

fn field_bytes(field: u32, bytes: &[u8], out: &mut Vec<u8>) {
    varint((u64::from(field) << 3) | 2, out);
    varint(bytes.len() as u64, out);
    out.extend_from_slice(bytes);
}

fn value_info(t: &TensorSpec) -> Vec<u8> {
    let mut shape = Vec::new();
    for d in &t.shape {
        let mut dim = Vec::new();
        match d {
            Dim::Fixed(n) => field_varint(1, *n as u64, &mut dim),
            Dim::Symbolic(s) => field_bytes(2, s.as_bytes(), &mut dim),
        }
        field_bytes(1, &dim, &mut shape);
    }
    let mut tensor = Vec::new();
    field_varint(1, onnx_elem_type(t.dtype), &mut tensor);
    field_bytes(2, &shape, &mut tensor);
    let mut ty = Vec::new();
    field_bytes(1, &tensor, &mut ty);
    let mut vi = Vec::new();
    field_bytes(1, t.name.as_bytes(), &mut vi);
    field_bytes(2, &ty, &mut vi);
    vi
}

/// A model of one node `op` (an attribute-free unary operator such as `Relu`, `Identity`,
/// `Neg`) from `input` to `output`, opset 17.
pub fn unary_model(op: &str, input: &TensorSpec, output: &TensorSpec) -> Vec<u8> {
    let mut node = Vec::new();
    field_bytes(1, input.name.as_bytes(), &mut node);
    field_bytes(2, output.name.as_bytes(), &mut node);
    field_bytes(3, b"node0", &mut node);
    field_bytes(4, op.as_bytes(), &mut node);
    let mut graph = Vec::new();
    field_bytes(1, &node, &mut graph);
    field_bytes(2, b"tiny", &mut graph);
    field_bytes(11, &value_info(input), &mut graph);
    field_bytes(12, &value_info(output), &mut graph);
    let mut opset = Vec::new();
    field_bytes(1, b"", &mut opset);
    field_varint(2, 17, &mut opset);
    let mut model = Vec::new();
    field_varint(1, 8, &mut model); // IR version 8 goes with opset 17
    field_bytes(2, b"garvey-onnx test_model", &mut model);
    field_bytes(7, &graph, &mut model);
    field_bytes(8, &opset, &mut model);
    model
}

/// A float32 tensor spec, for building test models.
pub fn spec(name: &str, dtype: ElementType, shape: &[Dim]) -> TensorSpec {
    TensorSpec {
        name: name.into(),
        dtype,
        shape: shape.to_vec(),
        description: None,
    }
}
