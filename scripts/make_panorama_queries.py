#!/usr/bin/python3
"""Skyline heading queries from a real labelled panorama (MarsScapes): pinhole "photographs" cut
from the equirectangular panorama at known headings, with the sky mask of its labels, and the
panorama's own horizon as the reference horizon (CSV yaw_deg,elevation_deg), for
`skyline_localization_eval --reference-horizon`.

The panorama's angular scale is not published: it is taken as --deg-per-px on both axes, with
the horizontal at --horizon-row. Headings are then exact in those units, so the check covers the
camera model, the delineation on real intensities, the sky segmentation (with --mask model in the
evaluation) and the heading search, not the panorama's calibration.

usage: make_panorama_queries.py --image 137_1.png --labels 137_1_color.png --out DIR
"""
import argparse
import math
import os
import sys

import cv2
import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--image", required=True, help="panorama image")
    p.add_argument("--labels", required=True, help="colour-coded labels of the panorama")
    p.add_argument("--sky-rgb", default="34,56,19", help="label colour of sky / far background (R,G,B)")
    p.add_argument("--out", required=True, help="query set folder to write")
    p.add_argument("--deg-per-px", type=float, default=0.05, help="assumed angular scale of the panorama")
    p.add_argument("--horizon-row", type=float, default=-1, help="row of the horizontal (default: the middle)")
    p.add_argument("--count", type=int, default=12, help="queries, evenly spread over the panorama")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=320)
    p.add_argument("--hfov-deg", type=float, default=40.0)
    a = p.parse_args()

    pano = cv2.imread(a.image, cv2.IMREAD_GRAYSCALE)
    labels = cv2.imread(a.labels, cv2.IMREAD_COLOR)
    if pano is None or labels is None:
        sys.exit("make_panorama_queries: cannot read %s or %s" % (a.image, a.labels))
    if labels.shape[:2] != pano.shape[:2]:
        labels = cv2.resize(labels, (pano.shape[1], pano.shape[0]), interpolation=cv2.INTER_NEAREST)
    r, g, b = (int(v) for v in a.sky_rgb.split(","))
    sky = np.all(labels == np.array([b, g, r], np.uint8), axis=2).astype(np.uint8) * 255
    terrain = (sky == 0) & np.any(labels != 0, axis=2)  # black: unlabelled
    rows, cols = pano.shape
    row0 = a.horizon_row if a.horizon_row >= 0 else (rows - 1) / 2.0
    s = a.deg_per_px
    yaw_of = lambda c: -c * s  # columns run clockwise: yaw (counter-clockwise) falls to the right

    os.makedirs(os.path.join(a.out, "images"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "masks"), exist_ok=True)
    # Reference horizon: per column, the first non-sky row below sky (the labelled skyline).
    with open(os.path.join(a.out, "horizon.csv"), "w") as f:
        f.write("yaw_deg,elevation_deg\n")
        for c in range(cols):
            col = sky[:, c] > 0
            edges = np.nonzero(col[:-1] & terrain[1:, c])[0]  # sky directly above labelled terrain
            if len(edges):
                f.write("%.4f,%.4f\n" % (yaw_of(c), (row0 - (edges[0] + 0.5)) * s))

    fx = a.width / 2.0 / math.tan(math.radians(a.hfov_deg) / 2)
    cx, cy = (a.width - 1) / 2.0, (a.height - 1) / 2.0
    u, v = np.meshgrid(np.arange(a.width), np.arange(a.height))
    half = math.degrees(math.atan(cx / fx))
    queries = []
    for k in range(a.count):
        centre = (half / s + 5) + k * (cols - 2 * (half / s + 5)) / max(1, a.count - 1)  # whole views only
        # Pinhole ray -> azimuth and elevation -> panorama pixel (equirectangular).
        az = np.degrees(np.arctan2(u - cx, fx))
        el = np.degrees(np.arctan2(cy - v, np.hypot(fx, u - cx)))
        map_x = (centre + az / s).astype(np.float32)
        map_y = (row0 - el / s).astype(np.float32)
        img = cv2.remap(pano, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        msk = cv2.remap(sky, map_x, map_y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        name = "%04d.png" % k
        cv2.imwrite(os.path.join(a.out, "images", name), img)
        cv2.imwrite(os.path.join(a.out, "masks", name), msk)
        queries.append((name, yaw_of(centre)))
    with open(os.path.join(a.out, "camera_info.yaml"), "w") as f:
        f.write("image_width: %d\nimage_height: %d\ncamera_name: panorama_crop\n"
                "camera_matrix: {rows: 3, cols: 3, data: [%r, 0, %r, 0, %r, %r, 0, 0, 1]}\n"
                "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
                "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
                "projection_matrix: {rows: 3, cols: 4, data: [%r, 0, %r, 0, 0, %r, %r, 0, 0, 0, 1, 0]}\n"
                % (a.width, a.height, fx, cx, fx, cy, fx, cx, fx, cy))
    with open(os.path.join(a.out, "queries.yaml"), "w") as f:
        f.write("# Crops of %s at known headings (assumed %.3f deg/px); reference horizon: horizon.csv\n"
                % (os.path.basename(a.image), s))
        f.write("camera_info: camera_info.yaml\nqueries:\n")
        for name, yaw in queries:
            f.write("  - {image: images/%s, sky_mask: masks/%s, x_m: 0, y_m: 0, heading_deg: %.4f, "
                    "pitch_deg: 0, roll_deg: 0}\n" % (name, name, yaw))
    print("%s: %d queries, reference horizon of %d columns" % (a.out, len(queries), cols))


if __name__ == "__main__":
    main()
