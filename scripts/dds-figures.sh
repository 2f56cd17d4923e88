#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The DDS figures of docs/dds.md, each beside a UDP binary baseline measured in the
# same session (the machine is shared: compare the ratios, not the absolute numbers):
#   1. state: latency from the cycle's device read (t_mono) to the subscriber's receipt, p50/p99/
#      max, and samples lost, at 1 and 4 kHz: run --stream bin + stream-echo --listen bin, then
#      run --stream dds + stream-echo --listen dds (the five topics joined per sample);
#   2. commands: latency from a command's send (UDP t_send; DDS header.stamp, on
#      CLOCK_MONOTONIC) to the torque written that carried it, at 1 and 4 kHz: run --command bin
#      + send-wrench --to bin, then run --command dds + send-wrench --to dds, at the loop rate;
#   3. the engine's deadline misses without streams and with the DDS topics (--stream dds), in
#      alternating runs.
# Everything on this machine: UDP on 127.0.0.1, DDS on the loopback configuration, domain 210.
#
#   scripts/dds-figures.sh [BUILD_DIR] [SECONDS] [REPEATS] [PARTS]
#     (default build/test, 10, 3, "state commands misses": PARTS picks the tables)
#
# Environment: LOAD=N runs N CPU-bound busy loops (`yes > /dev/null`) beside everything for the
# whole script (default 0: a quiet machine); PRIO=P gives the runs with a stream
# --stream-priority P (SCHED_FIFO P for the publisher, below the engine's 80; default 0: normal
# scheduling); ECHO_PRIO=P runs the subscribers (stream-echo) under `chrt -f P` (default 0:
# normal scheduling); RATES picks the loop rates (default "1000 4000"). The state table then also gives
# the DDS publisher's latest-wins counters (superseded, stale) and run's realtime_factor.
#
# Needs jq and ss. Prints Markdown tables; the raw JSON reports stay in $OUT (default a new
# temporary directory).
set -euo pipefail
build=${1:-build/test}
seconds=${2:-10}
repeats=${3:-3}
parts=${4:-state commands misses}
cli="$build/app/hapticon-cli"
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
port_state=39891
port_cmd=39892
domain=210
load=${LOAD:-0}
prio=${PRIO:-0}
echo_prio=${ECHO_PRIO:-0}
echo_cmd=("$cli")
[[ "$echo_prio" -gt 0 ]] && echo_cmd=(chrt -f "$echo_prio" "$cli")

busy=()
stop_busy() {
  for pid in "${busy[@]}"; do kill "$pid" 2>/dev/null || true; done
}
trap stop_busy EXIT
for _ in $(seq "$load"); do
  yes >/dev/null &
  busy+=("$!")
done
[[ "$load" -gt 0 ]] && echo "load: $load busy loops beside the runs (pids ${busy[*]})" >&2

wait_bound() {  # port: until something has bound it
  for _ in $(seq 500); do
    if ss -uln | grep -q "127.0.0.1:$1 "; then return 0; fi
    sleep 0.02
  done
  echo "nothing bound port $1" >&2
  return 1
}
ratio() {  # a b: a / b with two decimals
  jq -n --argjson a "$1" --argjson b "$2" '($a / $b * 100 | round) / 100'
}

if [[ " $parts " == *" state "* ]]; then
echo "| rate | transport | received | lost | latency p50 [µs] | p99 [µs] | max [µs] | misses | realtime_factor | superseded, stale | p50, p99 vs bin |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for rate in ${RATES:-1000 4000}; do
  n=$((rate * seconds))
  f="$out/state_${rate}_bin"
  "${echo_cmd[@]}" stream-echo --listen "bin:127.0.0.1:$port_state" --count "$n" \
    --duration "$((seconds + 10))" >"$f.echo.json" &
  bg=$!
  wait_bound "$port_state"
  "$cli" run --device sim --rate "$rate" --duration "$seconds" \
    --stream "bin:127.0.0.1:$port_state" --stream-priority "$prio" >"$f.run.json"
  wait "$bg"  # not the busy loops
  g="$out/state_${rate}_dds"
  # Latest wins may leave samples out: the echo ends by its duration (2 s before, 3 s after).
  "${echo_cmd[@]}" stream-echo --listen dds --dds-domain "$domain" --count "$n" \
    --duration "$((seconds + 5))" >"$g.echo.json" &
  bg=$!
  sleep 2  # the subscriber's participant and readers discovered before the run starts
  "$cli" run --device sim --rate "$rate" --duration "$seconds" \
    --stream dds --dds-domain "$domain" --stream-priority "$prio" >"$g.run.json"
  wait "$bg"  # not the busy loops
  b50=$(jq .latency_us.p50 "$f.echo.json")
  b99=$(jq .latency_us.p99 "$f.echo.json")
  d50=$(jq .latency_us.p50 "$g.echo.json")
  d99=$(jq .latency_us.p99 "$g.echo.json")
  jq -r --arg rate "$rate" --slurpfile run "$f.run.json" \
    '"| \($rate) | bin (UDP) | \(.received) of \($run[0].streams[0].sent) | \(.lost) | " +
     "\(.latency_us.p50 | floor) | \(.latency_us.p99 | floor) | \(.latency_us.max | floor) | " +
     "\($run[0].missed_deadlines) of \($run[0].cycles) | \($run[0].realtime_factor * 1000 | round / 1000) | | 1, 1 |"' "$f.echo.json"
  jq -r --arg rate "$rate" --slurpfile run "$g.run.json" \
    --arg r "$(ratio "$d50" "$b50"), $(ratio "$d99" "$b99")" \
    '"| \($rate) | dds | \(.received) of \($run[0].dds.published) | \(.lost) (+\(.incomplete) incomplete) | " +
     "\(.latency_us.p50 | floor) | \(.latency_us.p99 | floor) | \(.latency_us.max | floor) | " +
     "\($run[0].missed_deadlines) of \($run[0].cycles) | \($run[0].realtime_factor * 1000 | round / 1000) | " +
     "\($run[0].dds.superseded), \($run[0].dds.stale) | \($r) |"' "$g.echo.json"
done
fi

if [[ " $parts " == *" commands "* ]]; then
echo
echo "| rate | transport | sent | accepted | dropped | p50 [µs] | p99 [µs] | max [µs] | misses | p50, p99 vs bin |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for rate in ${RATES:-1000 4000}; do
  f="$out/cmd_${rate}_bin"
  "$cli" run --device sim --rate "$rate" --duration "$((seconds + 2))" --enable-force \
    --command "bin:127.0.0.1:$port_cmd" >"$f.run.json" &
  bg=$!
  wait_bound "$port_cmd"
  "$cli" send-wrench --to "bin:127.0.0.1:$port_cmd" --force 0.5,0,0.5 --rate "$rate" \
    --duration "$seconds" >"$f.send.json"
  wait "$bg"  # not the busy loops
  g="$out/cmd_${rate}_dds"
  "$cli" run --device sim --rate "$rate" --duration "$((seconds + 4))" --enable-force \
    --command dds --dds-domain "$domain" >"$g.run.json" &
  bg=$!
  sleep 1  # the run's reader created; send-wrench then waits for it to be discovered
  "$cli" send-wrench --to dds --dds-domain "$domain" --force 0.5,0,0.5 --rate "$rate" \
    --duration "$seconds" >"$g.send.json"
  wait "$bg"  # not the busy loops
  b50=$(jq .command.latency_us.p50 "$f.run.json")
  b99=$(jq .command.latency_us.p99 "$f.run.json")
  d50=$(jq .command.latency_us.p50 "$g.run.json")
  d99=$(jq .command.latency_us.p99 "$g.run.json")
  for pair in "bin (UDP)|$f|1, 1" "dds|$g|$(ratio "$d50" "$b50"), $(ratio "$d99" "$b99")"; do
    IFS='|' read -r label file r <<<"$pair"
    jq -r --arg rate "$rate" --arg what "$label" --arg r "$r" \
      --slurpfile send "$file.send.json" \
      '"| \($rate) | \($what) | \($send[0].sent) | \(.command.accepted) | " +
       "\(.command.dropped.total) | \(.command.latency_us.p50 | floor) | " +
       "\(.command.latency_us.p99 | floor) | \(.command.latency_us.max | floor) | " +
       "\(.missed_deadlines) of \(.cycles) | \($r) |"' "$file.run.json"
  done
done
fi

if [[ " $parts " == *" misses "* ]]; then
echo
echo "| rate | run | misses without streams | with --stream dds | realtime_factor without, with |"
echo "| --- | --- | --- | --- | --- |"
for rate in ${RATES:-1000 4000}; do
  for i in $(seq "$repeats"); do
    f="$out/misses_${rate}_${i}"
    "$cli" run --device sim --rate "$rate" --duration "$seconds" >"$f.none.json"
    "${echo_cmd[@]}" stream-echo --listen dds --dds-domain "$domain" --count "$((rate * seconds))" \
      --duration "$((seconds + 5))" >"$f.echo.json" &
    bg=$!
    sleep 2
    "$cli" run --device sim --rate "$rate" --duration "$seconds" \
      --stream dds --dds-domain "$domain" --stream-priority "$prio" >"$f.dds.json"
    wait "$bg"  # not the busy loops
    echo "| $rate | $i | $(jq .missed_deadlines "$f.none.json") of $(jq .cycles "$f.none.json")" \
      "| $(jq .missed_deadlines "$f.dds.json") of $(jq .cycles "$f.dds.json")" \
      "| $(jq '.realtime_factor * 1000 | round / 1000' "$f.none.json")," \
      "$(jq '.realtime_factor * 1000 | round / 1000' "$f.dds.json") |"
  done
done
fi
echo "raw reports: $out" >&2
