#!/usr/bin/env python3
"""Writes plugins/perception/tests/fixtures/coco_tiny.onnx (+ .toml): a few-KB graph with
the signature of a torchvision COCO detector export (export_torchvision.py) and the same
sidecar, so CI tests garvey's adapter end to end without torch or a 75 MB model.

Input `image` float32 [3, 48, 64], RGB 0..1. It outputs the fixed detections below (boxes
x1 y1 x2 y2 in input pixels, COCO labels, scores), each score times min(1, 2 x the image's
mean), and only those with a score above 0: a mid-grey frame gives the scores as listed, a
black frame no detection at all (so a test also sees that the frame reaches the graph, in
0..1, and an empty output).

    python training/coco/make_fixture.py     # needs torch and onnx (not torchvision)
"""
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import torch  # noqa: E402

import export_torchvision as ex  # noqa: E402

WIDTH, HEIGHT = 64, 48
# (COCO label, box in input pixels, score): what the Rust test expects of them is in
# plugins/perception/tests/coco_adapter.rs.
DETECTIONS = [
    (62, [4.0, 6.0, 24.0, 42.0], 0.9),    # chair -> chair
    (63, [34.0, 10.0, 60.0, 40.0], 0.8),  # couch -> sofa
    (1, [26.0, 2.0, 34.0, 46.0], 0.95),   # person: not mapped, dropped
    (65, [2.0, 2.0, 62.0, 46.0], 0.1),    # bed, under the 0.3 threshold
    (77, [40.0, 30.0, 46.0, 36.0], 0.7),  # cell phone -> phone (a target: no 3D box)
    (12, [10.0, 10.0, 20.0, 20.0], 0.9),  # N/A, never mapped
    (91, [12.0, 12.0, 22.0, 22.0], 0.9),  # past the 91 labels, dropped
]


class TinyCoco(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.register_buffer("boxes", torch.tensor([d[1] for d in DETECTIONS]))
        self.register_buffer("labels", torch.tensor([d[0] for d in DETECTIONS], dtype=torch.int64))
        self.register_buffer("scores", torch.tensor([d[2] for d in DETECTIONS]))

    def forward(self, image):
        scores = self.scores * (2.0 * image.mean()).clamp(max=1.0)
        keep = torch.nonzero(scores > 0).squeeze(1)
        return self.boxes[keep], self.labels[keep], scores[keep]


def main():
    out = ex.REPO / "plugins" / "perception" / "tests" / "fixtures" / "coco_tiny.onnx"
    out.parent.mkdir(parents=True, exist_ok=True)
    ex.check_mapping(ex.COCO_TO_TAXONOMY, ex.COCO_CATEGORIES, ex.taxonomy_names())
    m = TinyCoco().eval()
    torch.onnx.export(m, (torch.full((3, HEIGHT, WIDTH), 0.5),), str(out), input_names=["image"],
                      output_names=["boxes", "labels", "scores"],
                      dynamic_axes={"boxes": {0: "detections"}, "labels": {0: "detections"},
                                    "scores": {0: "detections"}},
                      opset_version=17, dynamo=False)
    text = ex.sidecar_text(
        name="coco-tiny-fixture",
        description="test fixture: fixed detections with a torchvision COCO export's signature",
        width=WIDTH, height=HEIGHT, score_threshold=0.3,
        training="none: fixed outputs, for plugins/perception/tests/coco_adapter.rs",
        command="python training/coco/make_fixture.py",
    )
    out.with_suffix(".toml").write_text(text)
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
