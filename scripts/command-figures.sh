#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The command figures of docs/streams.md ("Commands in"): latency from a command's send
# (t_send, CLOCK_MONOTONIC) to the write of the first torque that carried it, p50/p99/max, for
# JSON and binary commands at 1 and 4 kHz (run --command + send-wrench at the loop rate on this
# machine, 127.0.0.1), and the sphere example's round trip (run --stream bin + --command bin +
# examples/sphere_client --stamp-sample: from the cycle's device read, through the state packet,
# the client and its command, to the torque written that carries the force).
#
# Each cell runs REPEATS times, the cells interleaved (repeat 1 of every cell, then repeat 2, ...)
# so that the machine's load falls on all of them alike, and beside them, in the same session, a
# baseline: the same run without a command port or a client. The table gives, per cell, the
# median of the repeats and their range [min–max] for p50, p99 and max, and the engine's
# deadline misses summed over the repeats, the baseline's on its own row.
#
#   scripts/command-figures.sh [BUILD_DIR] [SECONDS] [REPEATS]    (default build/test, 5, 3)
#
# Needs jq and ss. Prints a Markdown table; the raw JSON reports stay in $OUT (default a new
# temporary directory).
set -euo pipefail
build=${1:-build/test}
seconds=${2:-5}
repeats=${3:-3}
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

# Every run lasts SECONDS + 2 s, so the deadline misses compare over the same number of cycles.
baseline() {  # rate file
  "$cli" run --device sim --rate "$1" --duration "$((seconds + 2))" --enable-force >"$2"
}
send_cell() {  # rate fmt file
  "$cli" run --device sim --rate "$1" --duration "$((seconds + 2))" --enable-force \
    --command "$2:127.0.0.1:$port_cmd" >"$3" &
  wait_bound "$port_cmd"
  "$cli" send-wrench --to "$2:127.0.0.1:$port_cmd" --force 0.5,0,0.5 --rate "$1" \
    --duration "$seconds" >"${3%.json}-send.json"
  wait
}
sphere_cell() {  # rate file
  "$sphere" --state-port "$port_state" --command-port "$port_cmd" --relative \
    --center 0,0,0.046 --radius 0.05 --stiffness 300 --duration "$((seconds + 6))" --stamp-sample \
    >"${2%.json}-sphere.json" &
  wait_bound "$port_state"
  "$cli" run --device sim --rate "$1" --duration "$((seconds + 2))" --enable-force \
    --stream "bin:127.0.0.1:$port_state" --command "bin:127.0.0.1:$port_cmd" >"$2"
  wait
}

cells="base json bin sphere"
for r in $(seq "$repeats"); do
  for rate in 1000 4000; do
    for cell in $cells; do
      f="$out/$rate-$cell-$r.json"
      case $cell in
        base) baseline "$rate" "$f" ;;
        json | bin) send_cell "$rate" "$cell" "$f" ;;
        sphere) sphere_cell "$rate" "$f" ;;
      esac
    done
  done
done

# "median [min–max]" of the numbers on stdin (one a line).
stats() {
  sort -g | awk '{ v[NR] = $1 } END {
    if (NR == 0) { print "–"; exit }
    m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
    printf "%.0f [%.0f–%.0f]", m, v[1], v[NR] }'
}
field() {  # rate cell jq-filter
  for r in $(seq "$repeats"); do jq -r "$3" "$out/$1-$2-$r.json"; done
}
sum() { awk '{ s += $1 } END { print s + 0 }'; }

label() {
  case $1 in
    base) echo "baseline (no command port)" ;;
    json) echo "JSON, send-wrench" ;;
    bin) echo "binary, send-wrench" ;;
    sphere) echo "binary, sphere_client round trip" ;;
  esac
}

echo "| rate | format, client | received | taken by the engine | p50 [µs] | p99 [µs] | max [µs] | deadline misses (of cycles) | compute p50 [µs] |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for rate in 1000 4000; do
  for cell in $cells; do
    misses=$(field "$rate" "$cell" '.missed_deadlines' | sum)
    cycles=$(field "$rate" "$cell" '.cycles' | sum)
    compute=$(field "$rate" "$cell" '.compute_us.p50' | stats)
    if [ "$cell" = base ]; then
      echo "| $((rate / 1000)) kHz | $(label "$cell") | – | – | – | – | – | $misses of $cycles | $compute |"
      continue
    fi
    received=$(field "$rate" "$cell" '.command.accepted' | stats)
    taken=$(field "$rate" "$cell" '.command.latency_us.count' | stats)
    p50=$(field "$rate" "$cell" '.command.latency_us.p50' | stats)
    p99=$(field "$rate" "$cell" '.command.latency_us.p99' | stats)
    max=$(field "$rate" "$cell" '.command.latency_us.max' | stats)
    echo "| $((rate / 1000)) kHz | $(label "$cell") | $received | $taken | $p50 | $p99 | $max | $misses of $cycles | $compute |"
  done
done
dropped=0
for rate in 1000 4000; do
  for cell in json bin sphere; do
    dropped=$((dropped + $(field "$rate" "$cell" '.command.dropped.total' | sum)))
  done
done
echo
echo "$repeats repeats of $seconds s per cell, interleaved; commands dropped by the receivers in all runs: $dropped; raw reports in $out"
