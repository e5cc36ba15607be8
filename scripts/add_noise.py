#!/usr/bin/env python3
"""A copy of an image-folder dataset with extra Gaussian sensor noise.

Every frame and background frame gets independent noise of the given
standard deviation per channel (seeded, so the copy is reproducible); the
masks and joints.csv are copied unchanged. Used to check that a front-end
choice made on the lab's validation set holds on noisier footage
(docs/results/vision.md). Not a test dependency; needs numpy and
opencv-python-headless, e.g.

    .venv/bin/python scripts/add_noise.py V Vn6 6
"""

import os
import shutil
import sys

import cv2
import numpy as np


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    src, dst, sigma = sys.argv[1], sys.argv[2], float(sys.argv[3])
    if not sigma >= 0:
        raise SystemExit(f"sigma {sys.argv[3]}: expected a non-negative number")
    rng = np.random.default_rng(1)
    os.makedirs(dst)
    shutil.copy(os.path.join(src, "joints.csv"), dst)
    shutil.copytree(os.path.join(src, "masks"), os.path.join(dst, "masks"))
    for folder in ("background", "cam0", "cam1"):
        os.makedirs(os.path.join(dst, folder))
        for name in sorted(os.listdir(os.path.join(src, folder))):
            img = cv2.imread(os.path.join(src, folder, name), cv2.IMREAD_COLOR)
            if img is None:
                raise SystemExit(f"{os.path.join(src, folder, name)}: not a readable image")
            noisy = img.astype(np.float32) + rng.normal(0.0, sigma, img.shape)
            cv2.imwrite(os.path.join(dst, folder, name), np.clip(np.rint(noisy), 0, 255).astype(np.uint8))


if __name__ == "__main__":
    main()
