#!/usr/bin/env python3
"""How far a 7-Scenes sequence's poses are from the motion its images show (doc/depth.md,
"The dataset's poses and their error").

For frame pairs GAP apart, the dense flow (OpenCV DIS, MEDIUM, full resolution) at textured
pixels of smooth registered depth is fitted over a 6-DOF correction of the pair's relative pose
(Gauss-Newton, Cauchy weights), the depth images registered to colour as evaluate_depth's
--register-7scenes does, the colour camera's focal length 525 px. Prints the corrections' spread
per axis (1.4826 MAD): the poses' error over GAP frames, if the registered depth is right.

usage: /usr/bin/python3 scripts/pose_error.py DATASET_DIR [--frames A:B] [--gaps 1,3] [--json F]
"""
import argparse
import json
import sys

import cv2
import numpy as np

F, CX, CY = 525.0, 320.0, 240.0


def load(root, i):
    g = cv2.imread("%s/frame-%06d.color.jpg" % (root, i), cv2.IMREAD_GRAYSCALE)
    d = cv2.imread("%s/frame-%06d.depth.png" % (root, i), cv2.IMREAD_UNCHANGED)
    if g is None or d is None:
        sys.exit("cannot read frame %d of %s" % (i, root))
    d = d.astype(np.float32) / 1000.0
    d[d >= 65.0] = 0.0
    return g, d, np.loadtxt("%s/frame-%06d.pose.txt" % (root, i))


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def rodrigues(w):
    return cv2.Rodrigues(np.asarray(w, float).reshape(3, 1))[0]


def samples(root, a, gap, rng, grid):
    u, v, mx, my = grid
    g0, d0, T0 = load(root, a)
    g1, _, T1 = load(root, a + gap)
    flow = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(g0, g1, None)
    z = cv2.remap(d0, mx, my, cv2.INTER_NEAREST, borderValue=0)
    k = np.ones((5, 5), np.uint8)
    zmin, zmax = cv2.erode(z, k), cv2.dilate(z, k)
    ok = (z > 0.3) & (zmin > 0) & (zmax - zmin < 0.03 * z)
    gx, gy = cv2.Sobel(g0, cv2.CV_32F, 1, 0), cv2.Sobel(g0, cv2.CV_32F, 0, 1)
    ok &= np.hypot(gx, gy) > 40
    ok[:16], ok[-16:], ok[:, :16], ok[:, -16:] = False, False, False, False
    idx = np.flatnonzero(ok.ravel())
    idx = rng.choice(idx, min(3000, idx.size), replace=False)
    X = np.stack([(u.ravel()[idx] - CX) / F, (v.ravel()[idx] - CY) / F, np.ones(idx.size)]) * z.ravel()[idx]
    target = np.stack([u.ravel()[idx] + flow[..., 0].ravel()[idx], v.ravel()[idx] + flow[..., 1].ravel()[idx]])
    return X, target, np.linalg.inv(T1) @ T0


def project(X, T, d):
    R = rodrigues(d[3:]) @ T[:3, :3]
    Y = R @ X + (T[:3, 3] + d[:3])[:, None]
    return np.stack([CX + F * Y[0] / Y[2], CY + F * Y[1] / Y[2]])


def fit(X, target, T, scale=0.3, steps=10):
    """The correction d = (dt, dw) of T (X' = exp(dw) R X + t + dt), Cauchy-weighted."""
    d = np.zeros(6)
    for _ in range(steps):
        r = (project(X, T, d) - target).ravel()
        J = np.empty((r.size, 6))
        for i in range(6):
            e = np.zeros(6)
            e[i] = 1e-6
            J[:, i] = ((project(X, T, d + e) - target).ravel() - r) / 1e-6
        w = 1.0 / (1.0 + (r / scale) ** 2)
        step = np.linalg.solve(J.T @ (w[:, None] * J), -J.T @ (w * r))
        d += step
        if np.abs(step).max() < 1e-7:
            break
    return d, np.median(np.abs(project(X, T, d) - target)), np.median(np.abs(project(X, T, np.zeros(6)) - target))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dataset")
    ap.add_argument("--frames", default="400:496", help="first:last frame of the pairs (default 400:496)")
    ap.add_argument("--gaps", default="1,3", help="pair gaps in frames (default 1,3)")
    ap.add_argument("--every", type=int, default=4, help="a pair every this many frames (default 4)")
    ap.add_argument("--json", help="writes the figures")
    a = ap.parse_args()
    lo, hi = (int(x) for x in a.frames.split(":"))
    v, u = np.mgrid[0:480, 0:640].astype(np.float32)
    grid = (u, v, CX + 1.114 * (u - CX) + 10, CY + 1.114 * (v - CY) + 2)
    rng = np.random.default_rng(0)
    out = {}
    for gap in (int(x) for x in a.gaps.split(",")):
        d, before, after = [], [], []
        for f in range(lo, hi - gap + 1, a.every):
            X, target, T = samples(a.dataset, f, gap, rng, grid)
            c, r1, r0 = fit(X, target, T)
            d.append(c)
            after.append(r1)
            before.append(r0)
        d = np.array(d)
        mad = 1.4826 * np.median(np.abs(d - np.median(d, 0)), 0)
        rot = np.degrees(mad[3:])
        out[str(gap)] = {"pairs": len(d), "rotation_deg_per_axis": rot.round(4).tolist(),
                         "translation_m_per_axis": mad[:3].round(5).tolist(),
                         "flow_residual_px_median_before": float(np.median(before)),
                         "flow_residual_px_median_after": float(np.median(after))}
        print("gap %d, %d pairs: rotation error per axis %s deg, translation %s mm; flow residual %.3f -> %.3f px"
              % (gap, len(d), np.round(rot, 3), np.round(mad[:3] * 1000, 1), np.median(before), np.median(after)))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
