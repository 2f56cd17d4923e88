#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Draws the Z-width boundaries of docs/haptics.md as an SVG, from `hapticon-cli zwidth --csv`.

The standard library only (no matplotlib): one panel per (rate, hand), log K against log B, one
polyline per velocity source; a 1-DoF CSV's exact and Hulin columns are drawn dashed.

    hapticon-cli zwidth --threads 2 --csv /tmp/zwidth.csv > /tmp/zwidth.json
    python3 docs/scripts/zwidth_plot.py /tmp/zwidth.csv docs/img/zwidth.svg
"""

import csv
import math
import sys

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22"]
PANEL_W, PANEL_H, MARGIN = 330, 250, 55


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def log_axis(lo, hi, size, value):
    return size * (math.log10(value) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))


def panel(out, x0, y0, title, curves, b_range, k_range):
    bx = lambda b: x0 + MARGIN + log_axis(*b_range, PANEL_W - MARGIN - 10, b)
    ky = lambda k: y0 + PANEL_H - 35 - log_axis(*k_range, PANEL_H - 65, k)
    out.append(f'<rect x="{x0 + MARGIN}" y="{y0 + 30}" width="{PANEL_W - MARGIN - 10}" '
               f'height="{PANEL_H - 65}" fill="none" stroke="#444"/>')
    out.append(f'<text x="{x0 + PANEL_W / 2 + 20}" y="{y0 + 20}" text-anchor="middle" '
               f'font-size="13">{title}</text>')
    for e in range(math.ceil(math.log10(k_range[0])), math.floor(math.log10(k_range[1])) + 1):
        y = ky(10 ** e)
        out.append(f'<line x1="{x0 + MARGIN}" x2="{x0 + PANEL_W - 10}" y1="{y}" y2="{y}" '
                   'stroke="#ddd"/>')
        out.append(f'<text x="{x0 + MARGIN - 4}" y="{y + 4}" text-anchor="end" '
                   f'font-size="10">1e{e}</text>')
    for e in range(math.ceil(math.log10(b_range[0])), math.floor(math.log10(b_range[1])) + 1):
        x = bx(10 ** e)
        out.append(f'<line x1="{x}" x2="{x}" y1="{y0 + 30}" y2="{y0 + PANEL_H - 35}" '
                   'stroke="#ddd"/>')
        out.append(f'<text x="{x}" y="{y0 + PANEL_H - 22}" text-anchor="middle" '
                   f'font-size="10">1e{e}</text>')
    out.append(f'<text x="{x0 + PANEL_W / 2 + 20}" y="{y0 + PANEL_H - 6}" text-anchor="middle" '
               'font-size="11">virtual damping B [N·s/m]</text>')
    out.append(f'<text x="{x0 + 12}" y="{y0 + PANEL_H / 2}" font-size="11" '
               f'transform="rotate(-90 {x0 + 12} {y0 + PANEL_H / 2})" text-anchor="middle">'
               'max stable K [N/m]</text>')
    for i, (name, points, dashed) in enumerate(curves):
        pts = [(bx(b), ky(max(k, k_range[0]))) for b, k in points]
        path = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
        colour = "#000" if dashed else COLOURS[i % len(COLOURS)]
        dash = ' stroke-dasharray="5,3"' if dashed else ""
        out.append(f'<polyline points="{path}" fill="none" stroke="{colour}" '
                   f'stroke-width="1.6"{dash}/>')


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: zwidth_plot.py BOUNDARIES.csv OUT.svg")
    rows = read(sys.argv[1])
    if not rows:
        sys.exit(f"{sys.argv[1]}: no rows")
    keys = []
    for r in rows:
        key = (float(r["rate_hz"]), r["hand"])
        if key not in keys:
            keys.append(key)
    sources = []
    for r in rows:
        if r["source"] not in sources:
            sources.append(r["source"])
    bs = [float(r["damping"]) for r in rows]
    ks = [float(r["max_stiffness"]) for r in rows if float(r["max_stiffness"]) > 0]
    ks += [float(r[c]) for r in rows for c in ("exact_stiffness",) if c in r]
    b_range = (min(bs), max(bs))
    k_range = (10 ** math.floor(math.log10(min(ks))), 10 ** math.ceil(math.log10(max(ks))))
    cols = min(3, len(keys))
    nrows = math.ceil(len(keys) / cols)
    width, height = cols * PANEL_W + 150, nrows * PANEL_H + 10
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-family="sans-serif"><rect width="100%" height="100%" fill="white"/>']
    for i, (rate, hand) in enumerate(keys):
        curves = []
        for s in sources:
            pts = [(float(r["damping"]), float(r["max_stiffness"])) for r in rows
                   if r["source"] == s and float(r["rate_hz"]) == rate and r["hand"] == hand]
            if pts:
                curves.append((s, pts, False))
        sel = [r for r in rows if float(r["rate_hz"]) == rate and r["hand"] == hand]
        if sel and "exact_stiffness" in sel[0]:
            curves.append(("exact", [(float(r["damping"]), float(r["exact_stiffness"]))
                                     for r in sel], True))
        panel(out, (i % cols) * PANEL_W, (i // cols) * PANEL_H,
              f"{rate / 1000:g} kHz, {hand}", curves, b_range, k_range)
    lx = cols * PANEL_W + 10
    for i, s in enumerate(sources):
        y = 40 + 18 * i
        out.append(f'<line x1="{lx}" x2="{lx + 22}" y1="{y}" y2="{y}" '
                   f'stroke="{COLOURS[i % len(COLOURS)]}" stroke-width="2"/>')
        out.append(f'<text x="{lx + 28}" y="{y + 4}" font-size="11">{s}</text>')
    out.append("</svg>")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
