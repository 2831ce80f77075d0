#!/usr/bin/python3
"""Plots of an evaluation run (scripts/evaluate --plots DIR).

Reads the per-pair CSV the evaluate tool writes and draws, into DIR:
  velocities.png   angular and linear velocity of base_link per axis against ground truth
  errors.png       histograms of the rotation error and the translation direction error
  trajectory.png   top view of the integrated trajectories (the two principal axes of the
                   ground-truth path); directions without scale are scaled to the true
                   distance of each pair, which favours those methods
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

AXES = ["vx", "vy", "vz", "wx", "wy", "wz"]
UNITS = {"v": "m/s", "w": "rad/s"}
COLOURS = {"hfr_egomotion": "tab:red", "hfr_fixed_basis": "tab:orange", "orb_essential": "tab:blue", "klt_basis_ls": "tab:green",
           "zero_motion": "tab:grey"}


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit("plot_evaluation: %s has no rows" % path)
    by = {}
    for r in rows:
        by.setdefault(r["method"], []).append(r)
    out = {}
    for m, rs in by.items():
        out[m] = {k: np.array([float(r[k]) for r in rs]) for k in rs[0] if k != "method"}
    return out


def main():
    if len(sys.argv) != 3:
        raise SystemExit("usage: plot_evaluation.py PAIRS_CSV OUT_DIR")
    data = load(sys.argv[1])
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    methods = [m for m in COLOURS if m in data] + [m for m in data if m not in COLOURS]
    first = data[methods[0]]
    t = first["stamp"] - first["stamp"][0]

    fig, ax = plt.subplots(6, 1, figsize=(11, 13), sharex=True)
    order = [3, 4, 5, 0, 1, 2]  # angular first, as in the paper's figure
    for i, a in enumerate(order):
        name = AXES[a]
        ax[i].plot(t, first["gt_" + name], color="black", lw=1.6, label="ground truth")
        for m in methods:
            if m == "zero_motion":
                continue
            d = data[m]
            label = m if d["metric"].min() > 0 or name[0] == "w" else m + " (direction × true distance)"
            ax[i].plot(t, d[name], color=COLOURS.get(m), lw=0.8, alpha=0.85, label=label)
        # Gross failures (a flipped rotation) would flatten the axis: clip to the truth's range.
        g = first["gt_" + name]
        span = max(float(np.abs(g).max()), 1e-6)
        ax[i].set_ylim(-3.0 * span, 3.0 * span)
        ax[i].set_ylabel("%s (%s)" % (name, UNITS[name[0]]))
        ax[i].grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8, ncol=2)
    ax[-1].set_xlabel("time (s)")
    fig.suptitle("base_link velocity per axis against ground truth (axes clipped at 3x the truth's range)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "velocities.png"), dpi=90)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    top = max(float(np.percentile(data[m]["rot_err_deg"], 98)) for m in methods)
    bins = np.linspace(0.0, max(top, 0.5), 40)
    for m in methods:
        ax[0].hist(data[m]["rot_err_deg"], bins=bins, histtype="step", lw=1.5, color=COLOURS.get(m),
                   label="%s (median %.3f°)" % (m, np.median(data[m]["rot_err_deg"])))
        d = data[m]["dir_err_deg"]
        d = d[d >= 0]
        if m != "zero_motion" and d.size:
            ax[1].hist(d, bins=np.linspace(0, 180, 37), histtype="step", lw=1.5, color=COLOURS.get(m),
                       label="%s (median %.1f°)" % (m, np.median(d)))
    ax[0].set_xlabel("rotation error per pair (deg)")
    ax[1].set_xlabel("translation direction error per pair (deg; true translation ≥ 5 mm)")
    for a in ax:
        a.set_ylabel("pairs")
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "errors.png"), dpi=90)
    plt.close(fig)

    gt = np.stack([first["gt_px"], first["gt_py"], first["gt_pz"]], axis=1)
    centre = gt.mean(axis=0)
    _, _, vt = np.linalg.svd(gt - centre)
    plane = vt[:2]
    fig, ax = plt.subplots(figsize=(7, 7))
    g2 = (gt - centre) @ plane.T
    ax.plot(g2[:, 0], g2[:, 1], color="black", lw=2, label="ground truth")
    for m in methods:
        if m == "zero_motion":
            continue
        p = np.stack([data[m]["px"], data[m]["py"], data[m]["pz"]], axis=1)
        p2 = (p - centre) @ plane.T
        ax.plot(p2[:, 0], p2[:, 1], color=COLOURS.get(m), lw=1, label=m)
    ax.set_aspect("equal")
    ax.set_xlabel("principal axis 1 (m)")
    ax.set_ylabel("principal axis 2 (m)")
    ax.set_title("integrated trajectories, top view")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "trajectory.png"), dpi=90)
    plt.close(fig)
    print("plots: " + ", ".join(os.path.join(out, n) for n in ("velocities.png", "errors.png", "trajectory.png")))


if __name__ == "__main__":
    main()
