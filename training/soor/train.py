"""Train garvey's scene classifiers and export them to ONNX with sidecars.

    python training/soor/train.py --sim-scenes 25000          # simulate, train, export all
    python training/soor/train.py --data data/soor-sim-25200  # an existing export
    python training/soor/train.py --data DIR --models soor3d_pairs --epochs 3

Models (SOOR.md): `soor3d_pairs` (the default classifier), `soor3d_words` (thesis
layout), `cooccurrence` (Object(i) Object(j) words only), `soor2d` (Song et al. 2020 on
image boxes), `bag` (class counts -> multinomial logistic regression).

Splits come from the export's train/val/test lists, which garvey draws by building; this
script refuses splits that share a building. Classes with fewer than --min-per-class
training scenes are re-balanced with copies whose pair order is permuted. Early stopping
on validation top-1. Everything resumable: checkpoints and the encoded data live under
--work (default training/soor/checkpoints/, git-ignored); logs go to --work/train.log.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import soor_encoding as enc  # noqa: E402
import data as ds  # noqa: E402

ALL_MODELS = ["soor3d_pairs", "soor3d_words", "cooccurrence", "soor2d", "bag"]


def log(msg):
    line = "%s %s" % (time.strftime("%H:%M:%S"), msg)
    print(line, flush=True)
    if LOG_PATH:
        with open(LOG_PATH, "a") as f:
            f.write(line + "\n")


LOG_PATH = None


# ---------------------------------------------------------------- thresholds

def size_thresholds(scenes, key):
    sums, counts = {}, {}
    for s in scenes:
        for o in s[key]:
            sums[o[0]] = sums.get(o[0], 0.0) + enc.volume(o)
            counts[o[0]] = counts.get(o[0], 0) + 1
    means = [sums[c] / counts[c] for c in sorted(sums)]
    return enc.size_thresholds_from_class_means(means)


def distance_quantiles(scenes, key, qs, max_pairs=enc.MAX_PAIRS, sample=3000, seed=0):
    rng = random.Random(seed)
    pool = scenes if len(scenes) <= sample else rng.sample(scenes, sample)
    dc, dn, dx = [], [], []
    for s in pool:
        objs = s[key]
        if not objs:
            continue
        for i, j in enc.pair_order(objs, max_pairs):
            c, mn, mx = enc.distances(objs[i], objs[j])
            dc.append(c)
            dn.append(mn)
            dx.append(mx)
    out = []
    for q in qs:
        pick = lambda v: sorted(v)[min(len(v) - 1, int(q * len(v)))]  # noqa: E731
        out.append({"center_m": pick(dc), "min_m": pick(dn), "max_m": pick(dx)})
    return out


# ---------------------------------------------------------------- encoding

def encode_split(scenes, key, config, restriction, n_obj):
    width = 6 if restriction == "full" else 2
    out = []
    for s in scenes:
        objs = s[key]
        if not objs:
            continue
        pairs = enc.encode_scene(objs, config)
        out.append((enc.ids(pairs, n_obj, restriction), s["label"], objs))
    return out, width


def rebalance(encoded, config, restriction, n_obj, n_classes, min_per_class, seed):
    """Copies of under-represented classes with permuted pair order (SOOR.md)."""
    rng = random.Random(seed)
    by_class = {c: [e for e in encoded if e[1] == c] for c in range(n_classes)}
    extra = []
    for c, items in by_class.items():
        if not items:
            continue
        need = min_per_class - len(items)
        k = 0
        while need > 0:
            ids, label, objs = items[k % len(items)]
            order = enc.pair_order(objs, config.get("max_pairs", enc.MAX_PAIRS))
            rng.shuffle(order)
            pairs = enc.encode_scene(objs, config, order=order)
            extra.append((enc.ids(pairs, n_obj, restriction), label, objs))
            need -= 1
            k += 1
    return encoded + extra


def counts_split(scenes, n_obj):
    out = []
    for s in scenes:
        if not s["objects"]:
            continue
        v = [0.0] * n_obj
        for o in s["objects"]:
            v[o[0]] += 1.0
        out.append((v, s["label"]))
    return out


# ---------------------------------------------------------------- models

def build_models(torch):
    nn = torch.nn

    class SoorGru(nn.Module):
        """Embedding -> GRU -> h at the last real step -> FC -> ReLU -> FC (logits)."""

        def __init__(self, vocab, n_classes, layout, width, emb=32, hidden=128, fc=128):
            super().__init__()
            self.layout, self.width = layout, width
            self.emb = nn.Embedding(vocab, emb, padding_idx=0)
            step_in = emb * width if layout == "pairs" else emb
            self.gru = nn.GRU(step_in, hidden, batch_first=True)
            self.fc1 = nn.Linear(hidden, fc)
            self.fc2 = nn.Linear(fc, n_classes)

        def forward(self, tokens, lengths):
            x = self.emb(tokens)
            if self.layout == "pairs":
                x = x.flatten(2)  # [B, T, width * emb]: the six word embeddings side by side
            y, _ = self.gru(x)
            idx = (lengths - 1).clamp(min=0).view(-1, 1, 1).expand(-1, 1, y.shape[2])
            h = y.gather(1, idx).squeeze(1)
            return self.fc2(torch.relu(self.fc1(h)))

    class Bag(nn.Module):
        def __init__(self, n_obj, n_classes):
            super().__init__()
            self.lin = nn.Linear(n_obj, n_classes)

        def forward(self, counts):
            return self.lin(counts)

    return SoorGru, Bag


def batches_seq(torch, items, width, layout, batch, shuffle, rng):
    order = list(range(len(items)))
    if shuffle:
        rng.shuffle(order)
        # Bucket by length inside chunks so padding stays small.
        chunk = batch * 20
        order = sum((sorted(order[i:i + chunk], key=lambda k: len(items[k][0])) for i in range(0, len(order), chunk)), [])
        groups = [order[i:i + batch] for i in range(0, len(order), batch)]
        rng.shuffle(groups)
    else:
        order.sort(key=lambda k: len(items[k][0]))
        groups = [order[i:i + batch] for i in range(0, len(order), batch)]
    for g in groups:
        steps = max(len(items[k][0]) // width for k in g)
        t = torch.zeros((len(g), steps * width), dtype=torch.long)
        lens = torch.zeros(len(g), dtype=torch.long)
        for r, k in enumerate(g):
            ids = items[k][0]
            t[r, :len(ids)] = torch.tensor(ids, dtype=torch.long)
            lens[r] = len(ids) // width if layout == "pairs" else len(ids)
        if layout == "pairs":
            t = t.view(len(g), steps, width)
        y = torch.tensor([items[k][1] for k in g], dtype=torch.long)
        yield g, t, lens, y


def batches_bag(torch, items, batch, shuffle, rng):
    order = list(range(len(items)))
    if shuffle:
        rng.shuffle(order)
    for i in range(0, len(order), batch):
        g = order[i:i + batch]
        x = torch.tensor([items[k][0] for k in g], dtype=torch.float32)
        y = torch.tensor([items[k][1] for k in g], dtype=torch.long)
        yield g, x, None, y


def evaluate(torch, model, batcher, n_classes):
    """(top1, top2, top3, probs per item in item order, labels)."""
    model.eval()
    probs, labels, index = [], [], []
    with torch.no_grad():
        for g, x, lens, y in batcher():
            logits = model(x, lens) if lens is not None else model(x)
            probs.append(torch.softmax(logits, 1))
            labels.append(y)
            index.extend(g)
    p = torch.cat(probs)
    y = torch.cat(labels)
    top = p.topk(3, 1).indices
    hit = [(top[:, :k] == y[:, None]).any(1).float().mean().item() for k in (1, 2, 3)]
    inv = sorted(range(len(index)), key=lambda r: index[r])
    return hit[0], hit[1], hit[2], p[inv], y[inv]


def metrics(torch, p, y, scene_names):
    top = p.topk(3, 1).indices
    out = {"n": int(len(y))}
    for k in (1, 2, 3):
        out["top%d" % k] = round((top[:, :k] == y[:, None]).any(1).float().mean().item(), 4)
    per = {}
    for c, name in enumerate(scene_names):
        m = y == c
        if m.any():
            per[name] = round((top[m, :1] == c).any(1).float().mean().item(), 4)
    out["per_class"] = per
    groups = {}
    for g, names in ds.GROUPS.items():
        ids = torch.tensor([scene_names.index(n) for n in names])
        m = (y[:, None] == ids[None, :]).any(1)
        if m.any():
            groups[g] = {
                "n": int(m.sum()),
                "top1": round((top[m, :1] == y[m, None]).any(1).float().mean().item(), 4),
                "top3": round((top[m, :3] == y[m, None]).any(1).float().mean().item(), 4),
            }
    out["groups"] = groups
    return out


def train_model(torch, name, model, make_train, make_val, args, work):
    ckpt = os.path.join(work, name + ".pt")
    opt = torch.optim.Adam(model.parameters(), lr=args.lr, weight_decay=1e-5 if name != "bag" else 1e-4)
    state = {"epoch": 0, "best": -1.0, "best_state": None, "bad": 0}
    if os.path.exists(ckpt) and not args.restart:
        saved = torch.load(ckpt, weights_only=False)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["opt"])
        state = saved["state"]
        log("%s: resumed at epoch %d (best val top-1 %.4f)" % (name, state["epoch"], state["best"]))
    loss_fn = torch.nn.CrossEntropyLoss()
    while state["epoch"] < args.epochs and state["bad"] < args.patience:
        model.train()
        t0, total, nb = time.time(), 0.0, 0
        for _, x, lens, y in make_train(state["epoch"]):
            opt.zero_grad()
            logits = model(x, lens) if lens is not None else model(x)
            loss = loss_fn(logits, y)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            opt.step()
            total += loss.item()
            nb += 1
        v1, v2, v3, _, _ = evaluate(torch, model, make_val, None)
        state["epoch"] += 1
        if v1 > state["best"]:
            state["best"], state["bad"] = v1, 0
            state["best_state"] = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            state["bad"] += 1
        log("%s: epoch %d loss %.4f val top1 %.4f top3 %.4f (%.0f s)" % (name, state["epoch"], total / max(nb, 1), v1, v3, time.time() - t0))
        torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "state": state}, ckpt)
    if state["best_state"] is not None:
        model.load_state_dict(state["best_state"])
    return state


# ---------------------------------------------------------------- export

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def toml_table(name, d):
    lines = ["[%s]" % name]
    nested = []
    for k, v in d.items():
        if isinstance(v, dict):
            nested.append((k, v))
        else:
            lines.append("%s = %s" % (k, toml_value(v)))
    text = "\n".join(lines) + "\n"
    for k, v in nested:
        text += "\n" + toml_table(name + "." + k, v)
    return text


def write_sidecar(path, model_name, kind, description, inputs, outputs, classes, thresholds, config, training, metrics_d):
    parts = ["# Sidecar of %s (DATA.md \"ONNX model contracts\"), written by training/soor/train.py.\n" % os.path.basename(path.replace(".toml", ".onnx")),
             "format = 1\n", "classes = %s\n" % toml_value(classes), "\n",
             toml_table("model", {"name": model_name, "kind": kind, "opset": 17, "description": description})]
    for kind_name, specs in (("inputs", inputs), ("outputs", outputs)):
        for s in specs:
            parts.append("\n[[%s]]\nname = %s\ndtype = %s\nshape = %s\n" % (kind_name, json.dumps(s[0]), json.dumps(s[1]), toml_value(s[2])))
    if thresholds:
        parts.append("\n" + toml_table("thresholds", thresholds))
    parts.append("\n" + toml_table("config", config))
    parts.append("\n" + toml_table("training", training))
    parts.append("\n" + toml_table("metrics", metrics_d))
    with open(path, "w") as f:
        f.write("".join(parts))


def export_onnx(torch, model, path, sample_inputs, input_names, dynamic_axes):
    model.eval()
    torch.onnx.export(model, sample_inputs, path, input_names=input_names, output_names=["logits"],
                      dynamic_axes=dynamic_axes, opset_version=17, dynamo=False)
    import numpy as np
    import onnxruntime as ort
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    feeds = {n: t.numpy() for n, t in zip(input_names, sample_inputs)}
    got = sess.run(["logits"], feeds)[0]
    want = model(*sample_inputs).detach().numpy()
    err = float(np.abs(got - want).max())
    log("exported %s (max |onnxruntime - torch| = %.2e)" % (path, err))
    if err > 1e-4:
        raise RuntimeError("ONNX export of %s disagrees with torch by %g" % (path, err))


# ---------------------------------------------------------------- main

def simulate(n, out, seed):
    per_class = int(math.ceil(n / 21.0))
    if os.path.exists(os.path.join(out, "train.txt")):
        log("using the existing simulator export in %s" % out)
        return
    garvey = os.environ.get("GARVEY_BIN") or os.path.join(ROOT, "target", "release", "garvey")
    cmd = [garvey] if os.path.exists(garvey) else ["cargo", "run", "--release", "-q", "--"]
    cmd += ["sim", "export", "--per-class", str(per_class), "--labels-only", "--seed", str(seed), "--out", out]
    log("simulating: " + " ".join(cmd))
    subprocess.run(cmd, cwd=ROOT, check=True)


def main():
    global LOG_PATH
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--data", help="a SUN RGB-D-layout folder with train/val/test lists")
    src.add_argument("--sim-scenes", type=int, help="export this many balanced scenes from the simulator first")
    ap.add_argument("--sim-seed", type=int, default=0)
    ap.add_argument("--models", default=",".join(ALL_MODELS), help="comma list of " + ", ".join(ALL_MODELS))
    ap.add_argument("--out", default=os.path.join(ROOT, "assets", "models"))
    ap.add_argument("--work", default=os.path.join(HERE, "checkpoints"))
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--patience", type=int, default=4)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--min-per-class", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--limit", type=int, default=0, help="frames per split (0 = all), for smoke tests")
    ap.add_argument("--tune-distances", action="store_true", help="pick distance thresholds on validation among quantiles 0.33/0.5/0.67 (three short trainings)")
    ap.add_argument("--skip-unknown", action="store_true")
    ap.add_argument("--restart", action="store_true", help="ignore checkpoints")
    args = ap.parse_args()

    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    LOG_PATH = os.path.join(args.work, "train.log")
    import torch
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)

    command = " ".join(["python", "training/soor/train.py"] + sys.argv[1:])
    if args.sim_scenes:
        args.data = os.path.join(ROOT, "data", "soor-sim-%d" % args.sim_scenes)
        simulate(args.sim_scenes, args.data, args.sim_seed)
    object_names, scene_names = ds.load_taxonomy(ROOT)
    n_obj, n_cls = len(object_names), len(scene_names)
    splits = ds.read_dataset(args.data, object_names, scene_names, args.skip_unknown, args.limit)
    for s in ("train", "val", "test"):
        if s not in splits:
            raise SystemExit("%s has no %s.txt" % (args.data, s))
    bsets = {s: {x["building"] for x in splits[s] if x["building"] is not None} for s in splits}
    for a, b in (("train", "val"), ("train", "test"), ("val", "test")):
        shared = bsets[a] & bsets[b]
        if shared:
            raise SystemExit("splits %s and %s share buildings %s" % (a, b, sorted(shared)[:5]))
    log("data %s: %s scenes; buildings %s" % (args.data, {s: len(v) for s, v in splits.items()}, {s: len(v) for s, v in bsets.items()}))
    description = "%s: %d train / %d val / %d test scenes, splits by building (%d / %d / %d buildings)" % (
        os.path.relpath(args.data, ROOT), len(splits["train"]), len(splits["val"]), len(splits["test"]),
        len(bsets["train"]), len(bsets["val"]), len(bsets["test"]))

    dtoml = os.path.join(args.data, "dataset.toml")
    if os.path.exists(dtoml):
        import tomllib
        with open(dtoml, "rb") as f:
            d = tomllib.load(f)
        description += "; simulator export (garvey sim export: seed %s, units %s, %s frames, labels_only %s)" % (
            d.get("seed"), d.get("units"), d.get("frames"), d.get("labels_only"))
    SoorGru, Bag = build_models(torch)
    wanted = [m for m in args.models.split(",") if m]
    for m in wanted:
        if m not in ALL_MODELS:
            raise SystemExit("unknown model %s (have %s)" % (m, ", ".join(ALL_MODELS)))
    results = {}
    for name in wanted:
        rng = random.Random(args.seed)
        torch.manual_seed(args.seed)
        if name == "bag":
            tr = counts_split(splits["train"], n_obj)
            va = counts_split(splits["val"], n_obj)
            te = counts_split(splits["test"], n_obj)
            model = Bag(n_obj, n_cls)
            mk = lambda items, shuffle: (lambda *_: batches_bag(torch, items, args.batch, shuffle, rng))  # noqa: E731
            state = train_model(torch, name, model, mk(tr, True), mk(va, False), args, args.work)
            _, _, _, p, y = evaluate(torch, model, mk(te, False), n_cls)
            met = metrics(torch, p, y, scene_names)
            onnx_path = os.path.join(args.out, "scene_bag_of_objects.onnx")
            export_onnx(torch, model, onnx_path, (torch.tensor([tr[0][0], tr[1][0]], dtype=torch.float32),), ["counts"], {"counts": {0: "batch"}, "logits": {0: "batch"}})
            write_sidecar(onnx_path.replace(".onnx", ".toml"), "scene-bag-of-objects", "bag_of_objects",
                          "Bag of objects: per-class object counts -> multinomial logistic regression.",
                          [("counts", "float32", ["batch", n_obj])], [("logits", "float32", ["batch", n_cls])],
                          scene_names, None, {"object_classes": object_names},
                          {"description": description, "command": command, "epochs": state["epoch"], "val_top1": round(state["best"], 4)},
                          flat_metrics(met))
            results[name] = met
            log("%s test: %s" % (name, json.dumps(met)))
            continue

        key = "objects_2d" if name == "soor2d" else "objects"
        restriction = "cooccurrence" if name == "cooccurrence" else "full"
        layout = "words" if name == "soor3d_words" else "pairs"
        size = size_thresholds(splits["train"], key)
        cands = distance_quantiles(splits["train"], key, [0.33, 0.5, 0.67] if args.tune_distances else [0.5], seed=args.seed)
        dist = cands[0] if len(cands) == 1 else None
        if dist is None:
            best = None
            for q, cand in zip([0.33, 0.5, 0.67], cands):
                cfg = dict(size_m3=size, max_pairs=enc.MAX_PAIRS, **cand)
                tr, w = encode_split(splits["train"], key, cfg, restriction, n_obj)
                va, _ = encode_split(splits["val"], key, cfg, restriction, n_obj)
                m = SoorGru(enc.vocab_size(n_obj), n_cls, layout, w, hidden=args.hidden)
                sub = argparse.Namespace(**vars(args))
                sub.epochs, sub.patience, sub.restart = 2, 99, True
                st = train_model(torch, "%s_tune_q%.2f" % (name, q), m,
                                 lambda *_: batches_seq(torch, tr, w, layout, args.batch, True, rng),
                                 lambda *_: batches_seq(torch, va, w, layout, args.batch, False, rng), sub, args.work)
                log("%s: distance quantile %.2f %s -> val top1 %.4f" % (name, q, cand, st["best"]))
                if best is None or st["best"] > best[0]:
                    best = (st["best"], cand)
            dist = best[1]
        cfg = dict(size_m3=size, max_pairs=enc.MAX_PAIRS, **dist)
        tr, width = encode_split(splits["train"], key, cfg, restriction, n_obj)
        tr = rebalance(tr, cfg, restriction, n_obj, n_cls, args.min_per_class, args.seed)
        va, _ = encode_split(splits["val"], key, cfg, restriction, n_obj)
        te, _ = encode_split(splits["test"], key, cfg, restriction, n_obj)
        counts = [sum(1 for e in tr if e[1] == c) for c in range(n_cls)]
        counts = [c for c in counts if c > 0]
        log("%s: %d training sequences after re-balancing (min per class present %d), thresholds %s" % (name, len(tr), min(counts), cfg))
        model = SoorGru(enc.vocab_size(n_obj), n_cls, layout, width, hidden=args.hidden)
        state = train_model(torch, name, model,
                            lambda *_: batches_seq(torch, tr, width, layout, args.batch, True, rng),
                            lambda *_: batches_seq(torch, va, width, layout, args.batch, False, rng), args, args.work)
        t0 = time.time()
        _, _, _, p, y = evaluate(torch, model, lambda *_: batches_seq(torch, te, width, layout, args.batch, False, rng), n_cls)
        met = metrics(torch, p, y, scene_names)
        met["torch_eval_s"] = round(time.time() - t0, 2)
        file = {"soor3d_pairs": "soor_gru_pairs", "soor3d_words": "soor_gru_words", "cooccurrence": "soor_cooccurrence", "soor2d": "soor2d_gru"}[name]
        onnx_path = os.path.join(args.out, file + ".onnx")
        _, t, lens, _ = next(batches_seq(torch, te[:2], width, layout, 2, False, rng))
        if layout == "pairs":
            in_shape = ["batch", "steps", width]
            axes = {"tokens": {0: "batch", 1: "steps"}, "lengths": {0: "batch"}, "logits": {0: "batch"}}
        else:
            in_shape = ["batch", "words"]
            axes = {"tokens": {0: "batch", 1: "words"}, "lengths": {0: "batch"}, "logits": {0: "batch"}}
        export_onnx(torch, model, onnx_path, (t, lens), ["tokens", "lengths"], axes)
        write_sidecar(onnx_path.replace(".onnx", ".toml"), file.replace("_", "-"), "soor_gru",
                      {"soor3d_pairs": "SOOR-3D GRU, one step per pair (pairs layout).",
                       "soor3d_words": "SOOR-3D GRU, one step per word (the thesis's words layout).",
                       "cooccurrence": "Co-occurrence baseline: the SOOR GRU on Object(i) Object(j) words only.",
                       "soor2d": "2D SOOR (Song et al. 2020): the SOOR GRU on image-box relations."}[name],
                      [("tokens", "int64", in_shape), ("lengths", "int64", ["batch"])],
                      [("logits", "float32", ["batch", n_cls])], scene_names,
                      {"size_m3": [float(x) for x in cfg["size_m3"]], "center_m": float(cfg["center_m"]), "min_m": float(cfg["min_m"]), "max_m": float(cfg["max_m"])},
                      {"layout": layout, "restriction": "co_occurrence" if restriction == "cooccurrence" else "full",
                       "space": "soor2d" if name == "soor2d" else "soor3d", "max_pairs": enc.MAX_PAIRS,
                       "vocab_size": enc.vocab_size(n_obj), "embedding": 32, "hidden": args.hidden, "object_classes": object_names},
                      {"description": description, "command": command, "epochs": state["epoch"], "val_top1": round(state["best"], 4),
                       "train_sequences": len(tr), "min_per_class_after_rebalancing": min(counts),
                       "size_thresholds": "class-mean volumes of the training split, quartile boundaries (SOOR.md)",
                       "distance_thresholds": "quantiles of training-pair distances" + (", tuned on validation" if args.tune_distances else " (median)")},
                      flat_metrics(met))
        results[name] = met
        log("%s test: %s" % (name, json.dumps(met)))
    with open(os.path.join(args.work, "results.json"), "w") as f:
        json.dump(results, f, indent=2)
    log("done: %s" % {k: (v["top1"], v["top3"]) for k, v in results.items()})


def flat_metrics(met):
    out = {"split": "test", "n": met["n"], "top1": met["top1"], "top2": met["top2"], "top3": met["top3"]}
    for g, v in met["groups"].items():
        out["%s_top1" % g] = v["top1"]
        out["%s_top3" % g] = v["top3"]
    out["per_class_top1"] = met["per_class"]
    return out


if __name__ == "__main__":
    main()
