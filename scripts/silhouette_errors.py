#!/usr/bin/env python3
"""Where a set of silhouettes differs from a dataset's ground truth.

For the masks `visroad silhouettes --out M` wrote (or any 0/255 PNGs in
M/cam0, M/cam1 named like the frames), after the warm-up: mean IoU, and
the wrong pixels split into false positives within 2 px of the true
silhouette (edges) or farther, the far ones in blobs not connected to the
largest, and misses within 2 px of the silhouette's border (edges) or
deeper inside (camouflage). Not a test dependency; needs numpy and
opencv-python-headless, e.g.

    .venv/bin/python scripts/silhouette_errors.py --dataset V --masks M

Prints one JSON object per camera.
"""

import argparse
import json
import os

import cv2
import numpy as np


def indices(root):
    with open(os.path.join(root, "joints.csv")) as f:
        return [int(line.split(",")[0]) for line in f if line[:1].isdigit()]


def read(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise SystemExit(f"{path}: not a readable image")
    return img > 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--masks", required=True)
    ap.add_argument("--warmup", type=int, default=30)
    a = ap.parse_args()
    k3 = np.ones((3, 3), np.uint8)
    for cam in range(2):
        n = dict(fp_edge=0, fp_far=0, fp_far_detached=0, fn_edge=0, fn_inner=0)
        ious = []
        for index in indices(a.dataset)[a.warmup:]:
            truth = read(os.path.join(a.dataset, "masks", f"cam{cam}", f"{index:06d}.png"))
            mask = read(os.path.join(a.masks, f"cam{cam}", f"{index:06d}.png"))
            near = cv2.dilate(truth.astype(np.uint8), k3, iterations=2) > 0
            deep = cv2.erode(truth.astype(np.uint8), k3, iterations=2) > 0
            fp, fn = mask & ~truth, truth & ~mask
            n["fp_edge"] += int((fp & near).sum())
            n["fp_far"] += int((fp & ~near).sum())
            count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
            if count > 1:
                largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
                n["fp_far_detached"] += int(((labels != largest) & (labels > 0) & ~truth).sum())
            n["fn_edge"] += int((fn & ~deep).sum())
            n["fn_inner"] += int((fn & deep).sum())
            union = (mask | truth).sum()
            ious.append(1.0 if union == 0 else (mask & truth).sum() / union)
        print(json.dumps({"camera": cam, "pairs": len(ious), "iou": round(float(np.mean(ious)), 4), **n}))


if __name__ == "__main__":
    main()
