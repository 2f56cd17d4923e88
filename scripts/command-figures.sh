#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The command figures of docs/streams.md ("Commands in"): latency from a command's send
# (t_send, CLOCK_MONOTONIC) to the write of the first torque that carried it, p50/p99/max, for
# JSON and binary commands at 1 and 4 kHz (run --command + send-wrench at the loop rate on this
# machine, 127.0.0.1), and the sphere example's round trip (run --stream bin + --command bin +
# examples/sphere_client --stamp-sample: from the cycle's device read, through the state packet,
# the client and its command, to the torque written that carries the force).
#
#   scripts/command-figures.sh [BUILD_DIR] [SECONDS]    (default build/test, 10)
#
# Needs jq and ss. Prints a Markdown table; the raw JSON reports stay in $OUT (default a new
# temporary directory).
set -euo pipefail
build=${1:-build/test}
seconds=${2:-10}
cli="$build/app/hapticon-cli"
sphere="$build/examples/sphere_client/sphere_client"
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
port_state=39881
port_cmd=39882

wait_bound() {  # port
  for _ in $(seq 500); do
    if ss -uln | grep -q "127.0.0.1:$1 "; then return 0; fi
    sleep 0.02
  done
  echo "nothing bound port $1" >&2
  return 1
}
row() {  # label file
  jq -r --arg l "$1" '"| \($l) | \(.command.accepted) | \(.command.dropped.total) | \(.command.latency_us.p50 | floor) | \(.command.latency_us.p99 | floor) | \(.command.latency_us.max | floor) | \(.missed_deadlines) |"' "$2"
}

echo "| rate, format, client | accepted | dropped | p50 [µs] | p99 [µs] | max [µs] | deadline misses |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for rate in 1000 4000; do
  for fmt in json bin; do
    f="$out/run-$rate-$fmt.json"
    "$cli" run --device sim --rate "$rate" --duration "$((seconds + 2))" --enable-force \
      --command "$fmt:127.0.0.1:$port_cmd" >"$f" &
    wait_bound "$port_cmd"
    "$cli" send-wrench --to "$fmt:127.0.0.1:$port_cmd" --force 0.5,0,0.5 --rate "$rate" \
      --duration "$seconds" >"$out/send-$rate-$fmt.json"
    wait
    row "$((rate / 1000)) kHz, $fmt, send-wrench" "$f"
  done
  f="$out/run-$rate-sphere.json"
  "$sphere" --state-port "$port_state" --command-port "$port_cmd" --relative \
    --center 0,0,0.046 --radius 0.05 --stiffness 300 --duration "$((seconds + 4))" --stamp-sample \
    >"$out/sphere-$rate.json" &
  wait_bound "$port_state"
  "$cli" run --device sim --rate "$rate" --duration "$seconds" --enable-force \
    --stream "bin:127.0.0.1:$port_state" --command "bin:127.0.0.1:$port_cmd" >"$f"
  wait
  row "$((rate / 1000)) kHz, bin, sphere_client round trip" "$f"
done
