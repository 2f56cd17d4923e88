#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Tables and plots of docs/estimation-results.md.

  bench_table.py-style use:  estimation_figures.py table BENCH.json
      prints the benchmark JSON of `hapticon-cli benchmark` as a Markdown table;
  estimation_figures.py plot RECORDING.csv EST1.csv[:label] [EST2.csv[:label] ...] OUT.png
      [--joint J] [--t0 S] [--t1 S]
      plots q, qd, qdd of joint J (default 1) from `hapticon-cli estimate` outputs against the
      recording's ground truth (needs python3-matplotlib).
  estimation_figures.py autotune LABEL:AUTOTUNE.json:TRUTHTUNE.json [...]
      prints auto-tune against the truth-based optimum (`hapticon-cli autotune` and
      `hapticon-cli truth-tune` outputs on the same recording) as a Markdown table: the RMSE of
      q, qd, qdd of each and their ratios.
"""
import csv
import json
import sys


def table(path):
    doc = json.load(open(path))
    print(f"Scenario `{doc['scenario']}`, {doc['duration_s']} s at {doc['rate_hz']} Hz, "
          f"seed {doc['seed']}; RMSE = mean over joints 1-6 after a 1 s warm-up.\n")
    print("| estimator | q RMSE [rad] | q̇ RMSE [rad/s] | q̈ RMSE [rad/s²] | q̈ max [rad/s²] "
          "| q̇ lag [ms] | q̈ lag [ms] | NIS mean [95 % bounds] | step [ns] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, e in doc["estimators"].items():
        nis = e["nis"]
        nis_s = "-" if nis is None else f"{nis['mean']:.3g} [{nis['lo']:.4g}, {nis['hi']:.4g}]"
        print(f"| {name} | {e['q']['rmse']:.3g} | {e['qd']['rmse']:.3g} | {e['qdd']['rmse']:.3g} "
              f"| {e['qdd']['max']:.3g} | {e['qd']['lag_ms']:.2f} | {e['qdd']['lag_ms']:.2f} "
              f"| {nis_s} | {e['step_ns']:.0f} |")


def autotune(specs):
    print("| recording | auto-tune q̈ / q̇ / q RMSE | truth optimum (q̈) q̈ / q̇ / q RMSE "
          "| ratio q̈ | ratio q̇ | ratio q | auto-tune q̈ lag [ms] |")
    print("|---|---|---|---|---|---|---|")
    for spec in specs:
        label, at_path, tt_path = spec.split(":")
        at, tt = json.load(open(at_path)), json.load(open(tt_path))
        a = {g: at["scores"][g]["rmse"] for g in ("q", "qd", "qdd")}
        b = tt["best"]["rmse"]
        print(f"| {label} | {a['qdd']:.4g} / {a['qd']:.4g} / {a['q']:.4g} "
              f"| {b['qdd']:.4g} / {b['qd']:.4g} / {b['q']:.4g} "
              f"| {a['qdd'] / b['qdd']:.3f} | {a['qd'] / b['qd']:.3f} | {a['q'] / b['q']:.3f} "
              f"| {at['scores']['qdd']['lag_ms']:.2f} |")


def read(path):
    rows = list(csv.DictReader(open(path)))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def plot(args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    joint, t0, t1 = 1, None, None
    rest = []
    i = 0
    while i < len(args):
        if args[i] == "--joint":
            joint = int(args[i + 1]); i += 2
        elif args[i] == "--t0":
            t0 = float(args[i + 1]); i += 2
        elif args[i] == "--t1":
            t1 = float(args[i + 1]); i += 2
        else:
            rest.append(args[i]); i += 1
    rec, ests, out = rest[0], rest[1:-1], rest[-1]
    truth = read(rec)
    t = truth["t"]
    sel = [k for k, x in enumerate(t) if (t0 is None or x >= t0) and (t1 is None or x <= t1)]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, (sig, est_col, unit) in zip(axes, [("q", "q_hat", "rad"), ("qd", "qd_hat", "rad/s"),
                                               ("qdd", "qdd_hat", "rad/s²")]):
        ax.plot([t[k] for k in sel], [truth[f"{sig}{joint}"][k] for k in sel], "k", lw=2.0,
                label="truth")
        for spec in ests:
            path, _, label = spec.partition(":")
            e = read(path)
            ax.plot([e["t"][k] for k in sel], [e[f"{est_col}{joint}"][k] for k in sel], lw=1.0,
                    label=label or path)
        ax.set_ylabel(f"{sig}{joint} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "table":
        table(sys.argv[2])
    elif len(sys.argv) >= 3 and sys.argv[1] == "autotune":
        autotune(sys.argv[2:])
    elif len(sys.argv) >= 5 and sys.argv[1] == "plot":
        plot(sys.argv[2:])
    else:
        print(__doc__)
        sys.exit(2)
