#!/usr/bin/env python3
"""Per-class peak thresholds for the target detector, chosen on validation looks.

A search for the keys stops at a false *keys*, not at a false mug, so each class gets the
lowest threshold of a grid at which its own false detections stay at or below
`--max-false` per 100 surface looks on the validation split of a training export (never
the evaluation seeds). Runs `garvey perception eval --targets` once per grid value and
writes `[thresholds] class_thresholds` (in the sidecar's class order) into the sidecar,
with the table it chose from under `[metrics.class_thresholds]`.

    python training/targets/choose_thresholds.py --data /work/data/targets/sim2
"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, required=True, help="a `garvey sim export-targets` directory")
    p.add_argument("--split", default="val")
    p.add_argument("--garvey", type=Path, default=REPO / "target/release/garvey")
    p.add_argument("--model", type=Path, default=REPO / "assets/models/target_detector.onnx")
    p.add_argument("--max-false", type=float, default=1.0, help="false detections of a class per 100 looks")
    p.add_argument("--grid", default="0.3,0.35,0.4,0.45,0.5,0.55,0.6,0.65,0.7,0.75,0.8,0.85,0.9")
    a = p.parse_args()
    rows = []
    for t in [float(x) for x in a.grid.split(",")]:
        out = subprocess.run(
            [str(a.garvey), "--json", "perception", "eval", "--targets", "--data", str(a.data),
             "--split", a.split, "--target-model", str(a.model), "--target-threshold", str(t)],
            check=True, capture_output=True, text=True)
        r = json.loads(out.stdout)
        rows.append((t, r))
        print(f"{t:.2f}: " + ", ".join(
            f"{c} recall {r['recall_by_class'][c]['recall'] or 0:.2f} false {r['false_per_100_looks_by_class'][c]:.2f}"
            for c in r["recall_by_class"]), flush=True)
    sidecar = a.model.with_suffix(".toml")
    text = sidecar.read_text()
    classes = json.loads(re.search(r"^classes = (\[.*\])$", text, re.M).group(1))
    chosen = []
    table = []
    for c in classes:
        ok = [t for t, r in rows if r["false_per_100_looks_by_class"][c] <= a.max_false]
        t = min(ok) if ok else rows[-1][0]
        r = dict(rows)[t]
        chosen.append(t)
        table.append(f'{c} = {{ threshold = {t}, recall = {r["recall_by_class"][c]["recall"] or 0:.3f}, '
                     f'false_per_100_looks = {r["false_per_100_looks_by_class"][c]:.2f} }}')
    text = re.sub(r"^class_thresholds = .*\n", "", text, flags=re.M)
    text = re.sub(r"(\[thresholds\]\n)", r"\1class_thresholds = " + json.dumps(chosen) + "\n", text, count=1)
    text = re.sub(r"\n\[metrics\.class_thresholds\]\n(?:.*\n)*?(?=\n\[|\Z)", "\n", text)
    text = text.rstrip("\n") + (
        f"\n\n[metrics.class_thresholds]\n# chosen by training/targets/choose_thresholds.py on {a.data} ({a.split}):"
        f" the lowest grid value with at most {a.max_false} false detections of the class per 100 looks\n"
        + "\n".join(table) + "\n")
    sidecar.write_text(text)
    print("class_thresholds", dict(zip(classes, chosen)))


if __name__ == "__main__":
    main()
