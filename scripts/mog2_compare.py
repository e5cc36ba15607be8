#!/usr/bin/env python3
"""OpenCV's MOG2 beside visroad's front end on one dataset, in one run.

MOG2 as a user would configure it against a fixed camera: colour frames,
primed once on the dataset's background frame, learning rate 0 from then
on, shadow detection on (shadow pixels count as background), then a 3x3
opening and a 7x7 closing. Its mean IoU against the dataset's masks (after
the same warm-up visroad leaves out) and its time per frame are printed
beside `visroad silhouettes --json` and `visroad bench vision --json`,
which the script runs itself.

Not a test dependency. Needs `opencv-python-headless` and `numpy`, e.g.

    python3 -m venv .venv && .venv/bin/pip install opencv-python-headless numpy
    .venv/bin/python scripts/mog2_compare.py --dataset L --visroad target/release/visroad

Prints one JSON object.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def frame_path(root, cam, index):
    for ext in ("png", "jpg", "jpeg"):
        p = os.path.join(root, f"cam{cam}", f"{index:06d}.{ext}")
        if os.path.exists(p):
            return p
    raise FileNotFoundError(os.path.join(root, f"cam{cam}", f"{index:06d}.png"))


def indices(root):
    with open(os.path.join(root, "joints.csv")) as f:
        rows = [line.split(",")[0] for line in f if line.strip() and not line.startswith(("#", "index"))]
    return [int(r) for r in rows]


def read(path, flags=cv2.IMREAD_COLOR):
    img = cv2.imread(path, flags)
    if img is None:
        raise SystemExit(f"{path}: not a readable image")
    return img


def mog2(root, idx, warmup, limit):
    """Mean IoU per camera and the median ms per frame (subtraction + morphology)."""
    open3 = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))
    close7 = cv2.getStructuringElement(cv2.MORPH_RECT, (7, 7))
    ious, times = [[], []], []
    subs = []
    for cam in range(2):
        bg = read(os.path.join(root, "background", f"cam{cam}.png"))
        sub = cv2.createBackgroundSubtractorMOG2(detectShadows=True)
        sub.apply(bg, learningRate=1.0)
        subs.append(sub)
    for k, index in enumerate(idx[:limit]):
        for cam in range(2):
            frame = read(frame_path(root, cam, index))
            t0 = time.perf_counter()
            fg = subs[cam].apply(frame, learningRate=0.0)
            mask = (fg == 255).astype(np.uint8) * 255  # 127 = shadow
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, open3)
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, close7)
            times.append((time.perf_counter() - t0) * 1e3)
            if k < warmup:
                continue
            truth = read(os.path.join(root, "masks", f"cam{cam}", f"{index:06d}.png"), cv2.IMREAD_GRAYSCALE) > 0
            m = mask > 0
            union = np.logical_or(m, truth).sum()
            ious[cam].append(1.0 if union == 0 else np.logical_and(m, truth).sum() / union)
    return [float(np.mean(v)) for v in ious], float(np.median(times))


def visroad(binary, args):
    out = subprocess.run([binary, "-q", *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True, help="image-folder dataset with masks/ and background/")
    ap.add_argument("--visroad", default="target/release/visroad", help="the visroad binary")
    ap.add_argument("--config", help="visroad --config file (default: the embedded one)")
    ap.add_argument("--warmup", type=int, default=30, help="frames left out of the IoU, as visroad's")
    ap.add_argument("--limit", type=int, default=None, help="only the first N pairs")
    ap.add_argument("--bench-pairs", type=int, default=300, help="visroad bench vision --pairs")
    a = ap.parse_args()
    idx = indices(a.dataset)
    limit = a.limit or len(idx)
    iou, ms_frame = mog2(a.dataset, idx, a.warmup, limit)
    cfg = ["--config", a.config] if a.config else []
    with tempfile.TemporaryDirectory() as tmp:
        sil = visroad(a.visroad, ["silhouettes", *cfg, "--dataset", a.dataset, "--out", tmp, "--warmup", str(a.warmup)])
    bench = visroad(a.visroad, ["bench", "vision", *cfg, "--pairs", str(a.bench_pairs)])
    report = {
        "dataset": a.dataset,
        "pairs": limit,
        "warmup": a.warmup,
        "mog2": {
            "iou_per_camera": [round(v, 4) for v in iou],
            "ms_per_frame_p50": round(ms_frame, 3),
            "ms_per_pair_p50": round(2 * ms_frame, 3),
            "opencv": cv2.__version__,
            "threads": cv2.getNumThreads(),
        },
        "visroad": {
            "iou_per_camera": sil["iou_per_camera"],
            "subtractor": sil["subtractor"],
            "total_ms_p50": bench["total_ms_p50"],
            "threads": bench["threads"],
        },
        "speedup_per_pair": round(2 * ms_frame / bench["total_ms_p50"], 2),
    }
    if limit != len(idx):
        print(f"note: visroad scored all {len(idx)} pairs, MOG2 the first {limit}", file=sys.stderr)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
