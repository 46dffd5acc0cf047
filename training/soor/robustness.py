"""Robustness curve of the scene classifiers: top-1 against detector miss rate and box
jitter, measured by `garvey soor eval --boxes noisy:miss=M,jitter=J` (the Rust inference
path, on the test split).

    python training/soor/robustness.py --data data/soor-sim-25000
    python training/soor/robustness.py --data DIR --models soor_gru_pairs,soor_cooccurrence \\
        --miss 0,0.1,0.2,0.3,0.4,0.5 --jitter 0,0.1,0.2 --json curve.json

Prints one markdown table per jitter (rows: miss rate, columns: models). GARVEY_BIN
names the garvey binary (default target/release/garvey, else `cargo run --release`).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def garvey():
    b = os.environ.get("GARVEY_BIN") or os.path.join(ROOT, "target", "release", "garvey")
    return [b] if os.path.exists(b) else ["cargo", "run", "--release", "-q", "--"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--models", default="soor_gru_pairs,soor_cooccurrence,scene_bag_of_objects",
                    help="model names under --model-dir, or paths to .onnx files")
    ap.add_argument("--model-dir", default=os.path.join(ROOT, "assets", "models"))
    ap.add_argument("--miss", default="0,0.1,0.2,0.3,0.4,0.5")
    ap.add_argument("--jitter", default="0,0.1,0.2")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    models = [m if m.endswith(".onnx") else os.path.join(args.model_dir, m + ".onnx") for m in args.models.split(",") if m]
    misses = [float(x) for x in args.miss.split(",")]
    jitters = [float(x) for x in args.jitter.split(",")]
    out = []
    png = os.path.join(tempfile.mkdtemp(), "confusion.png")
    for j in jitters:
        for m in misses:
            for model in models:
                boxes = "gt" if m == 0 and j == 0 else "noisy:miss=%g,jitter=%g" % (m, j)
                cmd = garvey() + ["soor", "eval", "--data", args.data, "--model", model, "--boxes", boxes,
                                  "--seed", str(args.seed), "--json", "--confusion-png", png]
                r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit("%s failed:\n%s" % (" ".join(cmd), r.stderr))
                d = json.loads(r.stdout)
                out.append({"model": os.path.basename(model)[:-5], "miss": m, "jitter": j,
                            "top1": d["top1"], "top3": d["top3"], "n": d["n"]})
                print("miss %.1f jitter %.1f %s: top-1 %.4f top-3 %.4f" % (m, j, out[-1]["model"], d["top1"], d["top3"]), file=sys.stderr)
    names = [os.path.basename(x)[:-5] for x in models]
    for j in jitters:
        print("\njitter %g: top-1 (top-3)\n" % j)
        print("| miss | " + " | ".join(names) + " |")
        print("|---|" + "---|" * len(names))
        for m in misses:
            cells = []
            for n in names:
                r = next(x for x in out if x["model"] == n and x["miss"] == m and x["jitter"] == j)
                cells.append("%.1f (%.1f)" % (100 * r["top1"], 100 * r["top3"]))
            print("| %.1f | %s |" % (m, " | ".join(cells)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
