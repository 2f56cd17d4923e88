#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Regenerates the figures and the JSON results of docs/analysis-results.md.

Runs hapticon-cli workspace / accuracy / springs with fixed seeds, keeps their JSON documents
and CSV samples in a work folder, and draws the PNGs with matplotlib (Debian: python3-matplotlib;
a documentation tool only, not a build dependency).

    python3 docs/scripts/analysis_figures.py --cli build/app/hapticon-cli \
        --img docs/img --work /tmp/hapticon-analysis
"""

import argparse
import csv
import json
import math
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def run(cli, args, work, name):
    """Runs one CLI command, stores its JSON as NAME.json and returns it."""
    out = subprocess.run([cli] + args, check=True, capture_output=True, text=True).stdout
    with open(os.path.join(work, name + ".json"), "w") as f:
        f.write(out)
    return json.loads(out)


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(header)}


def region_outline(region, apex_z_mm, plane):
    """Outline [mm] of the required region (axis +z) in a plane through the z axis (xz or yz),
    or its widest circle in the xy plane."""
    R, h = region["radius_mm"], region["height_mm"]
    if plane == "xy":
        a = math.sqrt(max(0.0, h * (2 * R - h)))
        if region["shape"] == "sector":
            a = R * math.sin(math.radians(region["half_angle_deg"]))
        t = np.linspace(0, 2 * math.pi, 200)
        return a * np.cos(t), a * np.sin(t)
    if region["shape"] == "sector":
        al = math.radians(region["half_angle_deg"])
        t = np.linspace(-al, al, 100)
        u = np.concatenate([[0.0], R * np.sin(t), [0.0]])
        v = np.concatenate([[0.0], R * np.cos(t), [0.0]])
    else:
        al = math.acos((R - h) / R)
        t = np.linspace(-al, al, 100)
        u = np.concatenate([R * np.sin(t), [R * math.sin(-al)]])
        v = np.concatenate([R * np.cos(t), [R - h]])
    return u, v + apex_z_mm


def workspace_figure(ws, samples, img):
    planes = [("xy", "x", "y"), ("xz", "x", "z"), ("yz", "y", "z")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.5))
    for row, (cloud, prefix) in enumerate([("platform", "p"), ("handle", "h")]):
        cov = ws["coverage"][cloud]
        for col, (plane, a, b) in enumerate(planes):
            ax = axes[row][col]
            ax.scatter(samples[prefix + a] * 1e3, samples[prefix + b] * 1e3, s=0.3, alpha=0.25,
                       c=samples["cond"], cmap="viridis", rasterized=True)
            u, v = region_outline(ws["coverage"]["region"], cov["apex_z_mm"], plane)
            ax.plot(u, v, "r-", lw=1.2, label="required region (fitted apex)")
            ax.set_xlabel(a + " [mm]")
            ax.set_ylabel(b + " [mm]")
            ax.set_aspect("equal")
            ax.set_title("%s, %s plane (coverage %.1f ± %.1f %%)" %
                         (cloud, plane, 100 * cov["fraction"], 100 * cov["std_error"]))
    axes[0][0].legend(loc="lower left", fontsize=7)
    fig.suptitle("Workspace Monte Carlo, seed %d, %d samples (colour: cond(J_d))" %
                 (ws["seed"], ws["samples"]))
    fig.tight_layout()
    fig.savefig(os.path.join(img, "workspace.png"), dpi=110)
    plt.close(fig)


def error_maps_figure(acc, img):
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    for ax, plane in zip(axes, ["xy", "xz", "yz"]):
        m = acc["maps"]["platform"][plane]
        grid = np.array(m["mean_norm_mm"], dtype=float).reshape(m["nv"], m["nu"])
        count = np.array(m["count"]).reshape(m["nv"], m["nu"])
        grid[count == 0] = np.nan
        ext = [m["u0_mm"], m["u0_mm"] + m["nu"] * m["cell_mm"], m["v0_mm"],
               m["v0_mm"] + m["nv"] * m["cell_mm"]]
        im = ax.imshow(grid, origin="lower", extent=ext, cmap="inferno", aspect="equal")
        ax.set_xlabel(plane[0] + " [mm]")
        ax.set_ylabel(plane[1] + " [mm]")
        ax.set_title("mean |error| of the platform, %s" % plane)
        fig.colorbar(im, ax=ax, label="mm")
    fig.suptitle("Platform position error for encoder errors within ±%g\" (uniform), seed %d" %
                 (acc["settings"]["encoder_arcsec"], acc["seed"]))
    fig.tight_layout()
    fig.savefig(os.path.join(img, "accuracy_maps.png"), dpi=110)
    plt.close(fig)


def histograms_figure(acc, corners, img):
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for ax, doc, title in [(axes[0], acc, "uniform"), (axes[1], corners, "worst corner")]:
        hs = doc["histograms"]
        for key, label in [("x", "|e_x|"), ("y", "|e_y|"), ("z", "|e_z|")]:
            h = hs["platform_abs_mm"][key]
            edges = np.linspace(h["lo"], h["hi"], len(h["counts"]) + 1)
            ax.stairs(h["counts"], edges, label=label)
        h = hs["platform_norm_mm"]
        ax.stairs(h["counts"], np.linspace(h["lo"], h["hi"], len(h["counts"]) + 1), label="|e|")
        ax.set_xlabel("platform error [mm]")
        ax.set_ylabel("poses")
        ax.set_title("platform error distribution (%s)" % title)
        ax.legend()
    for doc, label in [(acc, "uniform"), (corners, "worst corner")]:
        h = doc["histograms"]["orientation_arcsec"]
        axes[2].stairs(h["counts"], np.linspace(h["lo"], h["hi"], len(h["counts"]) + 1),
                       label=label)
    axes[2].axvline(450, color="r", ls="--", label="paper: ±450\"")
    axes[2].set_xlabel("handle orientation error [arcsec]")
    axes[2].set_title("orientation error distribution")
    axes[2].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(img, "accuracy_histograms.png"), dpi=110)
    plt.close(fig)


def springs_figure(sp, samples, img):
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for i, ax in enumerate(axes):
        th = np.degrees(samples["q%d" % (i + 1)])
        ax.scatter(th, samples["g%d" % (i + 1)], s=1, alpha=0.3, label="without springs (G)")
        ax.scatter(th, samples["r%d" % (i + 1)], s=1, alpha=0.3, label="with springs (G - tau_s)")
        ax.axvline(math.degrees(sp["set_position_rad"][i]), color="k", lw=0.8)
        ax.set_xlabel("theta_%d [deg]" % (i + 1))
        ax.set_ylabel("torque on joint %d [N m]" % (i + 1))
        ax.set_title("k = %.4f N m/rad, RMS %.3f -> %.3f N m" %
                     (sp["stiffness_nm_per_rad"][i], sp["residual"]["without_springs"]["rms_nm"][i],
                      sp["residual"]["with_springs"]["rms_nm"][i]))
        ax.legend(fontsize=7, markerscale=6)
    fig.tight_layout()
    fig.savefig(os.path.join(img, "springs.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="path to hapticon-cli")
    ap.add_argument("--img", default="docs/img", help="folder for the PNGs")
    ap.add_argument("--work", default="/tmp/hapticon-analysis", help="folder for JSON and CSV")
    ap.add_argument("--workspace-samples", default="5000000")
    ap.add_argument("--accuracy-samples", default="500000")
    args = ap.parse_args()
    os.makedirs(args.img, exist_ok=True)
    os.makedirs(args.work, exist_ok=True)
    w = args.work

    ws = run(args.cli, ["workspace", "--samples", args.workspace_samples, "--seed", "1",
                        "--keep", "60000", "--out", os.path.join(w, "workspace.csv")], w, "workspace")
    run(args.cli, ["workspace", "--mode", "grid", "--seed", "1", "--keep", "0"], w, "workspace_grid")
    run(args.cli, ["workspace", "--samples", args.workspace_samples, "--seed", "1", "--keep", "0",
                   "--region", "cap", "--region-radius-mm", "140.4", "--region-height-mm", "130"],
        w, "workspace_cap140")
    acc = run(args.cli, ["accuracy", "--samples", args.accuracy_samples, "--seed", "1", "--detail",
                         "--keep", "20000", "--out", os.path.join(w, "accuracy.csv")], w, "accuracy")
    corners = run(args.cli, ["accuracy", "--samples", "50000", "--seed", "1", "--mode", "corners",
                             "--detail", "--keep", "0"], w, "accuracy_corners")
    run(args.cli, ["accuracy", "--samples", "50000", "--seed", "1", "--mode", "corners",
                   "--encoder-arcsec", "1800", "--keep", "0"], w, "accuracy_corners_1800")
    sp = run(args.cli, ["springs", "--set-position=0,0,0", "--samples", "200000", "--seed", "1",
                        "--keep", "20000", "--out", os.path.join(w, "springs.csv")], w, "springs")
    run(args.cli, ["springs", "--set-position=0.3927,0.3927,0.3927", "--samples", "200000",
                   "--seed", "1", "--keep", "0"], w, "springs_mid")

    workspace_figure(ws, read_csv(os.path.join(w, "workspace.csv")), args.img)
    error_maps_figure(acc, args.img)
    histograms_figure(acc, corners, args.img)
    springs_figure(sp, read_csv(os.path.join(w, "springs.csv")), args.img)


if __name__ == "__main__":
    main()
