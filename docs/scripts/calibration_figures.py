#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Figures of docs/calibration.md: calibrates five as-built units in the simulator and prints
the tables (encoder offset errors, static-load ratio, hands-off drift, device time).

    python3 docs/scripts/calibration_figures.py [build/release/app/hapticon-cli] [out-dir]
"""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

cli = sys.argv[1] if len(sys.argv) > 1 else "build/release/app/hapticon-cli"
out = Path(sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="hapticon-cal-"))
out.mkdir(parents=True, exist_ok=True)
nominal = str(Path(__file__).resolve().parents[2] / "resources/devices/reference.json")


def run(*args, ok=(0,)):
    p = subprocess.run([cli, *args], capture_output=True, text=True)
    if p.returncode not in ok:
        sys.exit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return json.loads(p.stdout) if p.stdout.strip() else {}


rows = []
for seed in range(1, 6):
    unit = out / f"unit-{seed}.json"
    cal = out / f"calibrated-{seed}.json"
    run("as-built", "--seed", str(seed), "--out", str(unit))
    rep = run("calibrate", "--plant-device", str(unit), "--seed", str(seed), "--out", str(cal),
              ok=(0, 1))
    err = run("--device", str(cal), "calibration-error", "--truth", str(unit), "--nominal", nominal) \
        if rep.get("written") else {}
    exact = out / f"unit-{seed}-ideal-encoders.json"
    u = json.loads(unit.read_text())
    u["encoders"]["accuracy_arcsec"] = 0
    exact.write_text(json.dumps(u, indent=2))
    cal_exact = out / f"calibrated-{seed}-ideal-encoders.json"
    rep_exact = run("calibrate", "--plant-device", str(exact), "--seed", str(seed), "--steps",
                    "homing,gravity", "--out", str(cal_exact), ok=(0, 1))
    err_exact = run("--device", str(cal_exact), "calibration-error", "--truth", str(exact)) \
        if rep_exact.get("written") else {}
    rows.append((seed, rep, err, err_exact))

print("| unit | device time [s] | offset error, max over 7 joints [arcsec] | same, ideal encoders "
      "[arcsec] | static residual / nominal | drift nominal → calibrated [mm/s] | tilt error [deg] "
      "| check |")
print("|---|---|---|---|---|---|---|---|")
for seed, rep, err, exact in rows:
    if not rep.get("written"):
        print(f"| {seed} | {rep.get('duration_s', 0):.1f} | not written: {rep.get('failures')} |")
        continue
    off = max(abs(x) for x in err["encoder_offset_error_arcsec"])
    off_exact = max(abs(x) for x in exact["encoder_offset_error_arcsec"]) if exact else float("nan")
    print(f"| {seed} | {rep['duration_s']:.1f} | {off:.0f} | {off_exact:.1f} | "
          f"{err['static_residual_ratio']:.3f} | {err['nominal_handle_drift_mm_s']:.1f} → "
          f"{err['handle_drift_mm_s']:.2f} | {err['tilt_error_deg']:.3f} | "
          f"{'pass' if rep['check']['passed'] else 'FAIL'} |")
print()
print("Per joint, offset error [arcsec] (encoders with their ±150 arcsec accuracy error / ideal):")
for seed, rep, err, exact in rows:
    if err:
        print(f"unit {seed}: " + ", ".join(f"{a:+.0f}/{b:+.1f}" for a, b in
              zip(err["encoder_offset_error_arcsec"], exact.get("encoder_offset_error_arcsec", [0] * 7))))
print(f"\nfiles in {out}")
