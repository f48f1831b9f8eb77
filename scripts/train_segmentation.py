#!/usr/bin/env python3
"""Trains a segmentation network of planetary_perception on the CPU and exports it to ONNX.

Tasks:
  rock_sand_tube  the tube-localization paper's network (Table 1), classes sand, rock, tube (the
                  label values of common/labels.h), trained on capture datasets of the synthetic
                  world (--world) and on real AI4Mars Navcam images (--ai4mars: bedrock and big rock
                  = rock, soil and sand = sand, unlabelled pixels ignored).
  sky_terrain     a small encoder-decoder, classes terrain, sky, on horizon views of the world.

As in the paper: greyscale input; per-pixel softmax; cross-entropy weighted by 1/N_k (Eq. 4);
Adam, learning rate 1e-4; mirroring (horizontal, vertical, both); k-fold validation (one held-out
fold per run, --fold); the kept model is the epoch with the best mean per-class accuracy (the mean
of the true-positive and true-negative rates), not the lowest loss. Each epoch logs the losses, the
confusion matrix and TP/FP/TN/FN per class. Deterministic given --seed.

Run it with Debian's /usr/bin/python3 (python3-torch, python3-onnx, python3-opencv).
"""
import argparse
import csv
import json
import os
import random
import sys
import time

import cv2
import numpy as np
import torch
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from segmentation_models import SkyNet, Table1Net, export_onnx  # noqa: E402

IGNORE = 255
TASKS = {
    "rock_sand_tube": {"classes": ["sand", "rock", "tube"]},
    "sky_terrain": {"classes": ["terrain", "sky"]},
}
# AI4Mars mask values: 0 soil, 1 bedrock, 2 sand, 3 big rock, 255 unlabelled.
AI4MARS_TO_LABEL = {0: 0, 1: 1, 2: 0, 3: 1}


def world_samples(folder, task):
    """(image path, label path) of every left image of a capture dataset."""
    with open(os.path.join(folder, "index.yaml")) as f:
        index = yaml.safe_load(f)
    out = []
    for c in index["captures"]:
        if "labels_left" in c:
            out.append((os.path.join(folder, c["left"]), os.path.join(folder, c["labels_left"]), "world"))
    if not out:
        raise SystemExit(f"{folder}: no captures with labels_left")
    return out


def ai4mars_samples(folder):
    out = []
    with open(os.path.join(folder, "index.csv")) as f:
        for row in csv.DictReader(f):
            out.append((os.path.join(folder, row["image"]), os.path.join(folder, row["mask"]), "ai4mars"))
    if not out:
        raise SystemExit(f"{folder}/index.csv: no images")
    return out


def load(sample, task, size):
    image_path, label_path, kind = sample
    image = cv2.imread(image_path, cv2.IMREAD_GRAYSCALE)
    labels = cv2.imread(label_path, cv2.IMREAD_UNCHANGED)
    if image is None or labels is None:
        raise SystemExit(f"cannot read {image_path} or {label_path}")
    if labels.ndim == 3:
        labels = labels[:, :, 0]
    if kind == "ai4mars":
        mapped = np.full(labels.shape, IGNORE, np.uint8)
        for value, label in AI4MARS_TO_LABEL.items():
            mapped[labels == value] = label
        labels = mapped
    if task == "sky_terrain":
        labels = np.where(labels == IGNORE, IGNORE, (labels == 3).astype(np.uint8))
    image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    labels = cv2.resize(labels, size, interpolation=cv2.INTER_NEAREST)
    return image.astype(np.float32) / 255.0, labels.astype(np.int64)


def mirrored(images, labels):
    """The paper's augmentation: each image, and its horizontal, vertical and double mirror."""
    out_i, out_l = [], []
    for i, l in zip(images, labels):
        for flip in (None, 1, 0, -1):
            out_i.append(i if flip is None else cv2.flip(i, flip))
            out_l.append(l if flip is None else cv2.flip(l.astype(np.uint8), flip).astype(np.int64))
    return out_i, out_l


def confusion(pred, truth, n):
    valid = truth != IGNORE
    return np.bincount(truth[valid] * n + pred[valid], minlength=n * n).reshape(n, n)


def scores(cm):
    """Per class TP, FP, TN, FN, IoU, and the paper's accuracy: mean over classes of (TPR + TNR) / 2."""
    total = cm.sum()
    out = []
    for k in range(cm.shape[0]):
        tp = cm[k, k]
        fn = cm[k].sum() - tp
        fp = cm[:, k].sum() - tp
        tn = total - tp - fn - fp
        tpr = tp / max(tp + fn, 1)
        tnr = tn / max(tn + fp, 1)
        iou = tp / max(tp + fp + fn, 1)
        out.append(dict(tp=int(tp), fp=int(fp), tn=int(tn), fn=int(fn), iou=float(iou), accuracy=float((tpr + tnr) / 2)))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", choices=sorted(TASKS), required=True)
    p.add_argument("--world", action="append", default=[], help="capture dataset folder (repeatable)")
    p.add_argument("--ai4mars", help="AI4Mars folder with index.csv (rock_sand_tube only)")
    p.add_argument("--size", default="384x320", help="training resolution WxH (multiples of the network stride)")
    p.add_argument("--scale", type=float, default=0.5, help="Table 1 layer table: 1.0 (2448x2048) or 0.5")
    p.add_argument("--width", type=float, default=0.25, help="filters relative to the paper's (Table 1) or base width (sky)")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--max-steps", type=int, default=0, help="stop after this many optimiser steps (tests)")
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--folds", type=int, default=8)
    p.add_argument("--fold", type=int, default=0, help="held-out fold")
    p.add_argument("--patience", type=int, default=10, help="epochs without a better accuracy before stopping")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", required=True, help="output ONNX file; a .yaml beside it records classes and scores")
    p.add_argument("--check", help="also write a reference input and the network's output here (for C++ tests)")
    a = p.parse_args()

    random.seed(a.seed)
    np.random.seed(a.seed)
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    torch.use_deterministic_algorithms(True)
    classes = TASKS[a.task]["classes"]
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size '{a.size}' is not WxH")

    samples = []
    for folder in a.world:
        samples += world_samples(folder, a.task)
    if a.ai4mars:
        if a.task != "rock_sand_tube":
            raise SystemExit("--ai4mars is for rock_sand_tube")
        samples += ai4mars_samples(a.ai4mars)
    if len(samples) < 2:
        raise SystemExit("need at least two labelled images (--world, --ai4mars)")
    model = (Table1Net(len(classes), a.scale, a.width) if a.task == "rock_sand_tube"
             else SkyNet(len(classes), max(4, int(16 * a.width * 4))))
    sh, sw = model.stride
    if h % sh or w % sw:
        raise SystemExit(f"--size {w}x{h}: width must be a multiple of {sw} and height of {sh}")

    order = list(range(len(samples)))
    random.shuffle(order)
    folds = max(2, min(a.folds, len(samples)))
    val_idx = [i for n, i in enumerate(order) if n % folds == a.fold % folds]
    train_idx = [i for i in order if i not in set(val_idx)]
    train = [load(samples[i], a.task, (w, h)) for i in train_idx]
    val = [load(samples[i], a.task, (w, h)) for i in val_idx]
    ti, tl = mirrored([x for x, _ in train], [y for _, y in train])
    counts = np.bincount(np.concatenate([l[l != IGNORE].ravel() for l in tl]), minlength=len(classes))
    weights = 1.0 / np.maximum(counts, 1)  # Eq. 4: 1 / N_k
    weights = weights / weights.sum() * len(classes)
    loss_fn = torch.nn.CrossEntropyLoss(weight=torch.tensor(weights, dtype=torch.float32), ignore_index=IGNORE)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    X = torch.tensor(np.stack(ti))[:, None]
    Y = torch.tensor(np.stack(tl))
    VX = torch.tensor(np.stack([x for x, _ in val]))[:, None]
    VY = np.stack([y for _, y in val])
    print(f"{a.task}: {len(train)} training images (x4 mirrored), {len(val)} validation, classes {classes}, "
          f"pixels per class {counts.tolist()}", flush=True)

    best, best_state, best_epoch, stale, steps, log = -1.0, None, -1, 0, 0, []
    for epoch in range(a.epochs):
        t0 = time.time()
        model.train()
        perm = torch.randperm(len(X))
        total = 0.0
        for b in range(0, len(X), a.batch):
            idx = perm[b:b + a.batch]
            opt.zero_grad()
            loss = loss_fn(model.logits(X[idx]), Y[idx])
            loss.backward()
            opt.step()
            total += float(loss) * len(idx)
            steps += 1
            if a.max_steps and steps >= a.max_steps:
                break
        model.eval()
        with torch.no_grad():
            logits = model.logits(VX)
            val_loss = float(loss_fn(logits, torch.tensor(VY)))
            pred = logits.argmax(1).numpy()
        cm = confusion(pred.ravel(), VY.ravel(), len(classes))
        per_class = scores(cm)
        accuracy = float(np.mean([s["accuracy"] for s in per_class]))
        entry = dict(epoch=epoch, train_loss=total / len(X), val_loss=val_loss, accuracy=accuracy,
                     confusion=cm.tolist(), classes={c: s for c, s in zip(classes, per_class)},
                     seconds=time.time() - t0)
        log.append(entry)
        print(json.dumps(entry), flush=True)
        if accuracy > best:
            best, best_epoch, stale = accuracy, epoch, 0
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            stale += 1
        if stale >= a.patience or (a.max_steps and steps >= a.max_steps):
            break

    model.load_state_dict(best_state)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    export_onnx(model, a.out, h, w)
    best_entry = log[best_epoch]
    meta = dict(task=a.task, classes=classes, input="greyscale [0, 1], 1x1xHxW", stride=[sh, sw],
                command=" ".join(sys.argv), seed=a.seed, best_epoch=best_epoch, validation=dict(
                    accuracy=best_entry["accuracy"],
                    iou={c: s["iou"] for c, s in best_entry["classes"].items()}),
                training_images=len(train), validation_images=len(val))
    with open(os.path.splitext(a.out)[0] + ".yaml", "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False)
    if a.check:
        os.makedirs(a.check, exist_ok=True)
        x = VX[:1]
        with torch.no_grad():
            y = model(x).numpy().astype(np.float32)
        cv2.imwrite(os.path.join(a.check, "input.png"), (x[0, 0].numpy() * 255).round().astype(np.uint8))
        # The exact input the network saw, and its output, as raw float32 with their shapes.
        xq = torch.tensor(cv2.imread(os.path.join(a.check, "input.png"), cv2.IMREAD_GRAYSCALE) / 255.0,
                          dtype=torch.float32)[None, None]
        with torch.no_grad():
            yq = model(xq).numpy().astype(np.float32)
        yq.tofile(os.path.join(a.check, "output.f32"))
        with open(os.path.join(a.check, "output.txt"), "w") as f:
            f.write(" ".join(str(d) for d in yq.shape) + "\n")
    print(f"best epoch {best_epoch}: accuracy {best:.4f}; wrote {a.out}", flush=True)


if __name__ == "__main__":
    main()
