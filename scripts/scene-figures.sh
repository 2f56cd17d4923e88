#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The haptic scene's latency figures of docs/haptics.md ("Latency"): from the sample's t_mono to
# the torque written with the scene's command, p50/p99/max, and the cycles of delay, at 1 and
# 4 kHz, with the scene's thread at normal priority and at SCHED_FIFO 10.
#
#   scripts/scene-figures.sh [BUILD_DIR] [SECONDS]    (default build/test, 10)
#
# Needs jq. Prints a Markdown table; the raw JSON reports stay in $OUT (default a new temporary
# directory).
set -euo pipefail
build=${1:-build/test}
seconds=${2:-10}
cli="$build/app/hapticon-cli"
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
echo "| rate | scene thread | cycles | commands taken | p50 [µs] | p99 [µs] | max [µs] | 1 cycle behind | 2 | ≥ 4 |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for rate in 1000 4000; do
  for prio in 0 10; do
    f="$out/scene_${rate}_${prio}.json"
    "$cli" run --device sim --rate "$rate" --duration "$seconds" --enable-force \
      --scene spring --scene-priority "$prio" > "$f"
    label=$([ "$prio" = 0 ] && echo normal || echo "SCHED_FIFO $prio")
    jq -r --arg r "$((rate / 1000)) kHz" --arg l "$label" \
      '"| \($r) | \($l) | \(.cycles) | \(.scene.latency_us.count) | \(.scene.latency_us.p50|round) | \(.scene.latency_us.p99|round) | \(.scene.latency_us.max|round) | \(.scene.delay_cycles["1"]) | \(.scene.delay_cycles["2"]) | \(.scene.delay_cycles["4+"]) |"' "$f"
  done
done
echo "reports: $out" >&2
