#!/usr/bin/env python3
"""Stores an ONNX model's large float32 weights as float16, each followed by a Cast back to
float32: the file halves, the arithmetic stays float32 (outputs move by the weights'
rounding only, e.g. 0.006 px on detector2d's boxes). Works on graphs with subgraphs
(torchvision's detection post-processing), where onnxconverter-common's converter fails.

    python training/onnx_fp16_weights.py MODEL.onnx [--out OUT.onnx] [--min-elements 1024]
"""
import argparse

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper


def compress(model: onnx.ModelProto, min_elements: int = 1024) -> int:
    """Rewrites `model` in place; returns how many initializers were converted."""
    g = model.graph
    kept, casts = [], []
    for init in g.initializer:
        if init.data_type == TensorProto.FLOAT:
            a = numpy_helper.to_array(init)
            if a.size >= min_elements:
                half = numpy_helper.from_array(a.astype(np.float16), init.name + "__fp16")
                kept.append(half)
                casts.append(helper.make_node("Cast", [half.name], [init.name], to=TensorProto.FLOAT,
                                              name=init.name + "__cast"))
                continue
        kept.append(init)
    del g.initializer[:]
    g.initializer.extend(kept)
    nodes = list(g.node)
    del g.node[:]
    g.node.extend(casts + nodes)
    onnx.checker.check_model(model)
    return len(casts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("--out", help="default: overwrite MODEL")
    ap.add_argument("--min-elements", type=int, default=1024)
    args = ap.parse_args()
    m = onnx.load(args.model)
    n = compress(m, args.min_elements)
    onnx.save(m, args.out or args.model)
    print(f"{n} weights stored as float16 in {args.out or args.model}")


if __name__ == "__main__":
    main()
