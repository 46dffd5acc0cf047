"""Writes plugins/soor/tests/fixtures/tiny_soor.onnx (+ .toml): an untrained, tiny SOOR
GRU with the real graph contract, for the Rust classifier and plugin tests.

    /work/venv/bin/python training/soor/make_fixture.py
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import torch  # noqa: E402

import data as ds  # noqa: E402
import soor_encoding as enc  # noqa: E402
import train  # noqa: E402

root = os.path.abspath(os.path.join(HERE, "..", ".."))
out = os.path.join(root, "plugins", "soor", "tests", "fixtures", "tiny_soor.onnx")
objects, scenes = ds.load_taxonomy(root)
torch.manual_seed(0)
SoorGru, _ = train.build_models(torch)
m = SoorGru(enc.vocab_size(len(objects)), len(scenes), "pairs", 6, emb=4, hidden=8, fc=8)
t = torch.randint(1, 60, (2, 3, 6))
lens = torch.tensor([3, 2])
train.LOG_PATH = None
train.export_onnx(torch, m, out, (t, lens), ["tokens", "lengths"],
                  {"tokens": {0: "batch", 1: "steps"}, "lengths": {0: "batch"}, "logits": {0: "batch"}})
train.write_sidecar(out.replace(".onnx", ".toml"), "tiny-soor", "soor_gru", "Untrained test fixture.",
                    [("tokens", "int64", ["batch", "steps", 6]), ("lengths", "int64", ["batch"])],
                    [("logits", "float32", ["batch", len(scenes)])], scenes,
                    {"size_m3": [0.05, 0.3, 1.0], "center_m": 1.5, "min_m": 0.5, "max_m": 3.0},
                    {"layout": "pairs", "restriction": "full", "space": "soor3d", "max_pairs": 200, "object_classes": objects},
                    {"description": "none: random weights (training/soor/make_fixture.py)"}, {"note": "untrained"})
