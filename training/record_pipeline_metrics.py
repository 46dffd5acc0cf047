#!/usr/bin/env python3
"""Record the measured pipeline figures in the perception models' sidecars.

The training scripts write each model's own test metrics; the figures that matter for
the robot come from the Rust pipeline (`garvey perception eval`), which runs both models
together on the test split. This script copies that report into a `[metrics.pipeline]`
table (and, with --truth-report, the box network's figures on ground-truth 2D boxes into
`[metrics.pipeline_gt_boxes]`) of assets/models/detector2d.toml and frustum_pointnet.toml,
replacing tables of those names written before:

    garvey --json perception eval --data DIR > eval.json
    garvey --json perception eval --data DIR --proposals ground-truth > eval_gt.json
    python training/record_pipeline_metrics.py eval.json --truth-report eval_gt.json \\
        --command "garvey perception eval --data DIR"
"""
from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def toml_table(name: str, report: dict, command: str | None) -> str:
    lines = [f"[metrics.{name}]"]
    if command:
        lines.append(f"command = {json.dumps(command)}")
    for key in ("data", "split", "frames", "proposals", "map3d", "miou3d", "rate_hz", "rust_overhead_ratio", "proposals_per_frame"):
        if key in report:
            v = report[key]
            lines.append(f"{key} = {json.dumps(round(v, 4) if isinstance(v, float) else v)}")
    for key in ("recall2d_by_kind", "latency_ms", "ap2d", "recall2d", "ap3d"):
        if report.get(key):
            lines.append("")
            lines.append(f"[metrics.{name}.{key}]")
            for k, v in report[key].items():
                lines.append(f"{k} = {round(float(v), 4)}")
    return "\n".join(lines) + "\n"


def replace_table(text: str, name: str, table: str) -> str:
    # Drop [metrics.NAME] and its sub-tables (up to the next table that is not one of them).
    pattern = re.compile(rf"^\[metrics\.{name}(\.[^\]]+)?\]\n(?:(?!\[).*\n|\n)*", re.M)
    text = pattern.sub("", text).rstrip("\n") + "\n\n"
    return text + table


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("report", type=Path, help="JSON of `garvey --json perception eval`")
    p.add_argument("--truth-report", type=Path, help="the same with --proposals ground-truth")
    p.add_argument("--command", help="the eval command, recorded beside the figures")
    p.add_argument("--models", type=Path, default=REPO / "assets" / "models")
    a = p.parse_args()
    tables = [("pipeline", json.loads(a.report.read_text()))]
    if a.truth_report:
        tables.append(("pipeline_gt_boxes", json.loads(a.truth_report.read_text())))
    for sidecar in ("detector2d.toml", "frustum_pointnet.toml"):
        path = a.models / sidecar
        text = path.read_text()
        for name, report in tables:
            command = a.command if name == "pipeline" else (a.command and a.command + " --proposals ground-truth")
            text = replace_table(text, name, toml_table(name, report, command))
        path.write_text(text)
        print(f"updated {path}")


if __name__ == "__main__":
    main()
