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
from segmentation_models import Table1Net, UNet, export_onnx  # noqa: E402

IGNORE = 255
TASKS = {
    # edge_refinement: the C++ Segmenter guided-filters the probabilities by the image (radius in
    # working-width pixels; at_working_width: before resizing them to the image), chosen on sets
    # neither trained nor tested on: depots of seed 13, horizon views of seed 31. The scores this
    # script writes are the network's without it.
    "rock_sand_tube": {"classes": ["sand", "rock", "tube"],
                       "edge_refinement": {"radius": 2, "eps": 3e-4, "at_working_width": True}},
    # top_connected: classes kept only where they reach the image's top row (the C++ Segmenter
    # applies the same after the network, from the model's YAML).
    "sky_terrain": {"classes": ["terrain", "sky"], "top_connected": ["sky"],
                    "edge_refinement": {"radius": 30, "eps": 1e-4}},
}
# AI4Mars mask values: 0 soil, 1 bedrock, 2 sand, 3 big rock, 255 unlabelled.
AI4MARS_TO_LABEL = {0: 0, 1: 1, 2: 0, 3: 1}


def folder_samples(folder):
    """(image, labels, kind, tile) of a labelled folder, in the order of the C++ labelledFolder:
    index.yaml (world capture dataset), index.csv with image,labels (world label values) or
    image,mask (AI4Mars), or <name>_color.png (a MarsScapes panorama cut into square tiles)."""
    out = []
    if os.path.exists(os.path.join(folder, "index.yaml")):
        with open(os.path.join(folder, "index.yaml")) as f:
            for c in yaml.safe_load(f)["captures"]:
                if "labels_left" in c:
                    out.append((os.path.join(folder, c["left"]), os.path.join(folder, c["labels_left"]), "world", None))
    elif os.path.exists(os.path.join(folder, "index.csv")):
        with open(os.path.join(folder, "index.csv")) as f:
            rows = csv.DictReader(f)
            kind = "ai4mars" if "mask" in rows.fieldnames and "labels" not in rows.fieldnames else "world"
            for row in rows:
                out.append((os.path.join(folder, row["image"]), os.path.join(folder, row["mask" if kind == "ai4mars" else "labels"]),
                            kind, None))
    else:
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            if name.endswith("_color.png") and len(name) > 10:
                colour = os.path.join(folder, name)
                h, w = cv2.imread(colour).shape[:2]
                side = min(h, w)
                for x in range(0, w, side):
                    out.append((colour[:-len("_color.png")] + ".png", colour, "marsscapes", (min(x, w - side), 0, side, h)))
    if not out:
        raise SystemExit(f"{folder}: no labelled images (index.yaml, index.csv or *_color.png)")
    return out


def load(sample, task, input_width):
    """Greyscale uint8 image and int64 labels in the task's classes, resized to input_width (the
    model's working width)."""
    image_path, label_path, kind, tile = sample
    image = cv2.imread(image_path, cv2.IMREAD_GRAYSCALE)
    labels = cv2.imread(label_path, cv2.IMREAD_COLOR if kind == "marsscapes" else cv2.IMREAD_UNCHANGED)
    if image is None or labels is None:
        raise SystemExit(f"cannot read {image_path} or {label_path}")
    if tile is not None:
        x, y, w, h = tile
        image, labels = image[y:y + h, x:x + w], labels[y:y + h, x:x + w]
    if kind == "marsscapes":
        if task != "sky_terrain":
            raise SystemExit(f"{label_path}: MarsScapes labels give sky and terrain only")
        bgr = labels.astype(np.int32)
        code = bgr[:, :, 0] + 256 * bgr[:, :, 1] + 65536 * bgr[:, :, 2]
        labels = np.zeros(code.shape, np.uint8)
        labels[code == 19 + 256 * 56 + 65536 * 34] = 1
        labels[(code == 0) | (code == 128 * (1 + 256 + 65536))] = IGNORE
    else:
        if labels.ndim == 3:
            labels = labels[:, :, 0]
        if kind == "ai4mars":
            if task != "rock_sand_tube":
                raise SystemExit(f"{label_path}: AI4Mars labels give rock and sand only")
            mapped = np.full(labels.shape, IGNORE, np.uint8)
            for value, label in AI4MARS_TO_LABEL.items():
                mapped[labels == value] = label
            labels = mapped
        if task == "sky_terrain":
            labels = np.where(labels == IGNORE, IGNORE, (labels == 3).astype(np.uint8))
        elif kind == "world" and (labels == 3).any():
            labels = np.where(labels == 3, IGNORE, labels)
    size = (input_width, max(1, round(image.shape[0] * input_width / image.shape[1])))
    image = cv2.resize(image, size, interpolation=cv2.INTER_AREA if size[0] < image.shape[1] else cv2.INTER_LINEAR)
    labels = cv2.resize(labels, size, interpolation=cv2.INTER_NEAREST)
    return image, labels.astype(np.int64), kind


def random_view(image, labels, crop, rare, sky, rng):
    """The paper's mirroring (none, horizontal, vertical or both, drawn at random; horizontal only
    when there is a sky class) of a random crop; half of the crops of an image with a rare class
    (the tube) are centred on it."""
    cw, ch = crop
    h, w = labels.shape
    if h < ch or w < cw:  # pad small images (ignored labels) up to the crop
        image = cv2.copyMakeBorder(image, 0, max(0, ch - h), 0, max(0, cw - w), cv2.BORDER_REFLECT_101)
        labels = np.pad(labels, ((0, max(0, ch - h)), (0, max(0, cw - w))), constant_values=IGNORE)
        h, w = labels.shape
    ys, xs = np.nonzero(labels == rare) if rare is not None else ((), ())
    if len(ys) and rng.random() < 0.5:
        k = rng.integers(len(ys))
        y0 = int(np.clip(ys[k] - ch // 2 + rng.integers(-ch // 4, ch // 4 + 1), 0, h - ch))
        x0 = int(np.clip(xs[k] - cw // 2 + rng.integers(-cw // 4, cw // 4 + 1), 0, w - cw))
    else:
        y0, x0 = int(rng.integers(h - ch + 1)), int(rng.integers(w - cw + 1))
    i, l = image[y0:y0 + ch, x0:x0 + cw].astype(np.float32), labels[y0:y0 + ch, x0:x0 + cw]
    if sky is not None and rng.random() < 0.7 and (l == sky).any() and (l != sky).any():
        # The rendered sky is one smooth gradient, often saturated by the auto-exposure: repaint it
        # as another gradient with noise, and scale the ground so that the sky is 1.15 to 2.6 times
        # as bright (Curiosity's Mastcam panorama of MarsScapes 137_1: 2.2), so that the network
        # learns the boundary rather than one grey level.
        ground = (l != sky) & (l != IGNORE)
        level = rng.uniform(110, 250)
        i = np.where(ground, i * (level / rng.uniform(1.15, 2.6)) / max(float(i[ground].mean()), 1.0), i)
        top, bottom = level * rng.uniform(0.85, 1.15, 2)
        ramp = np.linspace(top, bottom, ch, dtype=np.float32)[:, None] + rng.normal(0, rng.uniform(0, 4), (ch, cw))
        i = np.clip(np.where(l == sky, ramp, i), 0, 255)
    # Photometric jitter (gain, gamma, offset): real cameras and real Mars are not the renderer's.
    i = 255.0 * (np.clip(i * rng.uniform(0.7, 1.3) + rng.uniform(-20, 20), 0, 255) / 255.0) ** rng.uniform(0.7, 1.4)
    i = np.clip(i, 0, 255).astype(np.uint8)
    # Sky is above the ground: horizontal mirroring only for sky / terrain.
    flips = (None, 1) if sky is not None else (None, 1, 0, -1)
    flip = flips[rng.integers(len(flips))]
    if flip is not None:
        i, l = cv2.flip(i, flip), cv2.flip(l.astype(np.uint8), flip).astype(np.int64)
    return i, l


def padded_logits(model, image):
    """Logits of a whole image, padded by reflection to the network's stride and cropped back (as
    the C++ Segmenter does)."""
    sh, sw = model.stride
    h, w = image.shape
    x = cv2.copyMakeBorder(image, 0, (-h) % sh, 0, (-w) % sw, cv2.BORDER_REFLECT_101)
    with torch.no_grad():
        out = model.logits(torch.tensor(x, dtype=torch.float32)[None, None] / 255.0)
    return out[0, :, :h, :w]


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


def predict(logits, classes, top_connected=()):
    """Labels of one image's logits (C x H x W); a top_connected class is kept only in the regions
    that reach the top row, elsewhere the next best class wins (as the C++ Segmenter's
    keepTopConnected)."""
    pred = logits.argmax(0).numpy()
    for name in top_connected:
        k = classes.index(name)
        ids = cv2.connectedComponents((pred == k).astype(np.uint8), connectivity=8)[1]
        cut = (ids > 0) & ~np.isin(ids, ids[0])
        if cut.any():
            others = logits.clone()
            others[k] = -np.inf
            pred = np.where(cut, others.argmax(0).numpy(), pred)
    return pred


def evaluate(model, val, classes, loss_fn, top_connected=(), prior=None):
    """Confusion matrices (all, and per data source) and the mean validation loss, whole images."""
    n = len(classes)
    cms = {"all": np.zeros((n, n), np.int64)}
    loss = 0.0
    for image, labels, kind in val:
        logits = padded_logits(model, image)
        loss += float(loss_fn(logits[None], torch.tensor(labels)[None]))
        if prior is not None:
            logits = logits + torch.tensor(prior, dtype=torch.float32)[:, None, None]
        cm = confusion(predict(logits, classes, top_connected).ravel(), labels.ravel(), n)
        cms["all"] += cm
        cms[kind] = cms.get(kind, np.zeros((n, n), np.int64)) + cm
    return cms, loss / max(len(val), 1)


def mean_over(cms, balance, measure):
    """measure of the pooled matrix, or (balance) the mean of each source's, over the classes that
    source has (AI4Mars has no tube), so that a few real images count as much as many renders."""
    if not balance:
        return float(np.mean([s[measure] for s in scores(cms["all"])]))
    return float(np.mean([np.mean([s[measure] for k, s in enumerate(scores(cm)) if cm[k].sum() > 0])
                          for kind, cm in cms.items() if kind != "all"]))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", choices=sorted(TASKS), required=True)
    p.add_argument("--data", action="append", default=[], required=True,
                   help="labelled folder for training and validation (repeatable): world capture dataset, "
                        "world_horizon_views, AI4Mars, MarsScapes")
    p.add_argument("--val", action="append", default=[],
                   help="labelled folder scored every epoch and weighed in the choice of the best epoch like the held-out "
                        "fold, never trained on (repeatable; e.g. real images too few to train on)")
    p.add_argument("--test", action="append", default=[], help="labelled folder scored after training only (repeatable)")
    p.add_argument("--repeat-real", type=int, default=2, help="times each real (AI4Mars, MarsScapes) image is seen per epoch")
    p.add_argument("--balance-sources", action="store_true",
                   help="choose the epoch and the prior exponents on the mean over data sources (synthetic, real) of "
                        "their scores, not on the pooled held-out fold")
    p.add_argument("--input-width", type=int, default=612,
                   help="working width: every image is resized to it (keeping its aspect), here and in C++")
    p.add_argument("--crop", default="240x256", help="training crop WxH (multiples of the network stride)")
    p.add_argument("--arch", choices=("table1", "unet"),
                   help="network: table1 (the paper's Table 1, with the options below; rock_sand_tube only) or unet "
                        "(the small U-Net); default: table1 for rock_sand_tube, unet for sky_terrain")
    p.add_argument("--scale", type=float, default=0.5, help="Table 1 layer table: 1.0 (2448x2048) or 0.5")
    p.add_argument("--width", type=float, default=0.25, help="filters relative to the paper's (Table 1) or base width (sky)")
    p.add_argument("--no-skips", action="store_true", help="without the FCN skip connections")
    p.add_argument("--no-context", action="store_true", help="without the context block (with --no-skips: Table 1 exactly)")
    p.add_argument("--context-dilations", default="2",
                   help="dilations of the context block's convolutions after its first, comma-separated")
    p.add_argument("--refine", type=int, default=0,
                   help="filters of a full-resolution refinement after the rock network's last deconvolution (0: none)")
    p.add_argument("--full-res", action="store_true",
                   help="U-Net: a full-resolution convolution of the image into the last upsampling (sharper edges)")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--max-steps", type=int, default=0, help="stop after this many optimiser steps (tests)")
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--lr-schedule", choices=("constant", "cosine"), default="constant",
                   help="cosine: the rate falls to zero along a cosine over --epochs (settles a noisy optimum)")
    p.add_argument("--folds", type=int, default=8, help="k of the k-fold split (the paper's 8)")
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
    rng = np.random.default_rng(a.seed)
    torch.set_num_threads(a.threads)
    torch.use_deterministic_algorithms(True)
    classes = TASKS[a.task]["classes"]
    try:
        cw, ch = (int(v) for v in a.crop.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--crop '{a.crop}' is not WxH")
    if a.input_width < 8:
        raise SystemExit(f"--input-width {a.input_width}: too small")

    try:
        dilations = tuple(int(d) for d in a.context_dilations.split(","))
    except ValueError:
        raise SystemExit(f"--context-dilations '{a.context_dilations}' is not a comma-separated list of integers")
    if any(d < 1 for d in dilations):
        raise SystemExit(f"--context-dilations '{a.context_dilations}': dilations must be at least 1")

    folders = [folder_samples(folder) for folder in a.data]
    arch = a.arch or ("table1" if a.task == "rock_sand_tube" else "unet")
    if arch == "table1" and a.task != "rock_sand_tube":
        raise SystemExit(f"--arch table1 is the rock/sand/tube network, not {a.task}'s")
    model = (Table1Net(len(classes), a.scale, a.width, skips=not a.no_skips, context=not a.no_context,
                       dilations=dilations, refine=a.refine) if arch == "table1"
             else UNet(len(classes), max(4, int(16 * a.width * 4)), full_res=a.full_res))
    sh, sw = model.stride
    if ch % sh or cw % sw:
        raise SystemExit(f"--crop {cw}x{ch}: width must be a multiple of {sw} and height of {sh}")

    # Item n of each folder is held out when n % folds == fold (segmentation_eval --folds --fold
    # picks the same images).
    train, val = [], []
    for items in folders:
        for n, item in enumerate(items):
            (val if n % a.folds == a.fold % a.folds else train).append(load(item, a.task, a.input_width))
    if not train or not val:
        raise SystemExit("need labelled images for both training and validation (more images, or fewer --folds)")
    train += [t for t in train if t[2] != "world" for _ in range(max(0, a.repeat_real - 1))]
    extra_val = {os.path.basename(os.path.normpath(f)): [load(item, a.task, a.input_width) for item in folder_samples(f)]
                 for f in a.val}
    counts = np.bincount(np.concatenate([l[l != IGNORE].ravel() for _, l, _ in train]), minlength=len(classes))
    weights = 1.0 / np.maximum(counts, 1)  # Eq. 4: 1 / N_k
    weights = weights / weights.sum() * len(classes)
    loss_fn = torch.nn.CrossEntropyLoss(weight=torch.tensor(weights, dtype=torch.float32), ignore_index=IGNORE)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    schedule = (torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=a.epochs) if a.lr_schedule == "cosine"
                else None)
    top = TASKS[a.task].get("top_connected", [])
    rare = classes.index("tube") if "tube" in classes else None
    sky = classes.index("sky") if "sky" in classes else None
    print(f"{a.task}: {len(train)} training images, {len(val)} validation, classes {classes}, "
          f"pixels per class {counts.tolist()}, working width {a.input_width}, crops {cw}x{ch}", flush=True)

    best, best_state, best_epoch, stale, steps, log = -1.0, None, -1, 0, 0, []
    for epoch in range(a.epochs):
        t0 = time.time()
        model.train()
        total, seen = 0.0, 0
        perm = rng.permutation(len(train))
        for b in range(0, len(perm), a.batch):
            views = [random_view(train[i][0], train[i][1], (cw, ch), rare, sky, rng) for i in perm[b:b + a.batch]]
            x = torch.tensor(np.stack([v[0] for v in views]), dtype=torch.float32)[:, None] / 255.0
            y = torch.tensor(np.stack([v[1] for v in views]))
            opt.zero_grad()
            loss = loss_fn(model.logits(x), y)
            loss.backward()
            opt.step()
            total += float(loss) * len(views)
            seen += len(views)
            steps += 1
            if a.max_steps and steps >= a.max_steps:
                break
        if schedule is not None:
            schedule.step()
        model.eval()
        # The epoch is chosen on the network's own labels; top_connected is scored after training.
        cms, val_loss = evaluate(model, val, classes, loss_fn)
        per_class = scores(cms["all"])
        accuracy = mean_over(cms, a.balance_sources, "accuracy")
        # The best epoch: the mean of the held-out fold's accuracy and each --val folder's.
        extra = {name: evaluate(model, items, classes, loss_fn)[0]["all"] for name, items in extra_val.items()}
        criterion = float(np.mean([accuracy] + [np.mean([s["accuracy"] for s in scores(cm)]) for cm in extra.values()]))
        entry = dict(epoch=epoch, train_loss=total / max(seen, 1), val_loss=val_loss, accuracy=accuracy,
                     criterion=criterion,
                     confusion=cms["all"].tolist(), classes={c: s for c, s in zip(classes, per_class)},
                     iou_by_source={k: [round(s["iou"], 4) for s in scores(cm)] for k, cm in cms.items()},
                     iou_by_val_folder={k: [round(s["iou"], 4) for s in scores(cm)] for k, cm in extra.items()},
                     seconds=round(time.time() - t0, 1), lr=opt.param_groups[0]["lr"])
        log.append(entry)
        print(json.dumps(entry), flush=True)
        if criterion > best:
            best, best_epoch, stale = criterion, epoch, 0
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            stale += 1
        if stale >= a.patience or (a.max_steps and steps >= a.max_steps):
            break

    model.load_state_dict(best_state)
    model.eval()
    # 1 / N_k weights make the network over-predict rare classes (the paper's accuracy hardly sees
    # it: a false positive barely moves a true-negative rate). Adding alpha_k log N_k to class k's
    # logit undoes the weighting (alpha_k = 1: calibrated posteriors); each alpha_k (class 0 the
    # reference) is chosen for the mean IoU on the held-out fold, by coordinate ascent.
    log_prior = np.log(np.maximum(counts, 1) / counts.sum())
    cached = [(padded_logits(model, image), labels, kind) for image, labels, kind in val]

    def scored(exponents):
        offsets = torch.tensor(exponents * (log_prior - log_prior[0]), dtype=torch.float32)[:, None, None]
        n = len(classes)
        cms = {"all": np.zeros((n, n), np.int64)}
        for logits, labels, kind in cached:
            cm = confusion(predict(logits + offsets, classes, top).ravel(), labels.ravel(), n)
            cms["all"] += cm
            cms[kind] = cms.get(kind, np.zeros((n, n), np.int64)) + cm
        return mean_over(cms, a.balance_sources, "iou"), cms

    exponents = np.zeros(len(classes))
    for _ in range(2):
        for k in range(1, len(classes)):
            trials = {}
            for alpha in (0.0, 0.25, 0.5, 0.75, 1.0):
                trial = exponents.copy()
                trial[k] = alpha
                trials[alpha] = scored(trial)[0]
            exponents[k] = max(trials, key=trials.get)
            print(f"prior exponent of {classes[k]}: {exponents[k]} (mean IoU {trials[exponents[k]]:.4f})", flush=True)
    _, cms = scored(exponents)
    prior = exponents * (log_prior - log_prior[0])
    model.prior.copy_(torch.tensor(prior, dtype=torch.float32)[None, :, None, None])
    del cached
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    export_onnx(model, a.out, ch, cw)
    def summary(cm):
        return dict(accuracy=float(np.mean([s["accuracy"] for s in scores(cm)])),
                    iou={c: round(s["iou"], 4) for c, s in zip(classes, scores(cm))},
                    pixel_accuracy=round(float(np.trace(cm) / max(cm.sum(), 1)), 4))

    tests = {}
    for folder in a.test:
        tcms, _ = evaluate(model, [load(item, a.task, a.input_width) for item in folder_samples(folder)], classes,
                           loss_fn, top, prior)
        tests[os.path.basename(os.path.normpath(folder))] = summary(tcms["all"])
        print(f"test {folder}: {tests[os.path.basename(os.path.normpath(folder))]}", flush=True)

    meta = dict(task=a.task, arch=arch, classes=classes, input="greyscale [0, 1], 1x1xHxW", stride=[sh, sw],
                top_connected=top, edge_refinement=TASKS[a.task].get("edge_refinement", {"radius": 0}),
                input_width=a.input_width, command=" ".join(os.path.basename(v) if v == sys.argv[0] else v
                                                            for v in sys.argv),
                val_folders=list(extra_val), seed=a.seed, folds=a.folds, fold=a.fold % a.folds,
                best_epoch=best_epoch, epochs_run=len(log),
                prior_exponents={c: float(e) for c, e in zip(classes, exponents)},
                validation={k: summary(cm) for k, cm in cms.items()}, test=tests,
                training_images=len(train), validation_images=len(val))
    with open(os.path.splitext(a.out)[0] + ".yaml", "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False)
    with open(os.path.splitext(a.out)[0] + ".log.json", "w") as f:
        json.dump(log, f)
    if a.check:
        # A validation image at the working width (so C++ does not resize it), the probabilities
        # of the whole padded-and-cropped image, as the C++ Segmenter computes them.
        os.makedirs(a.check, exist_ok=True)
        image = val[0][0]
        cv2.imwrite(os.path.join(a.check, "input.png"), image)
        y = torch.softmax(padded_logits(model, image) + model.prior[0], dim=0)[None].numpy().astype(np.float32)
        y.tofile(os.path.join(a.check, "output.f32"))
        with open(os.path.join(a.check, "output.txt"), "w") as f:
            f.write(" ".join(str(d) for d in y.shape) + "\n")
    print(f"best epoch {best_epoch}: accuracy {best:.4f}, prior exponents {exponents.tolist()}; wrote {a.out}",
          flush=True)


if __name__ == "__main__":
    main()
