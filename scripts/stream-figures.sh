#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The figures of docs/streams.md: latency from the cycle's device read to the client's receipt
# (p50/p99/max) and datagrams lost, for JSON and binary streams at 1 and 4 kHz (run +
# stream-echo on this machine, 127.0.0.1), with the streamer and the client at normal
# scheduling and at SCHED_FIFO 10; and the engine's deadline misses without and with streams,
# alternating runs in the same session.
#
#   scripts/stream-figures.sh [BUILD_DIR] [SECONDS] [REPEATS]    (default build/test, 10, 3)
#
# Needs jq, ss and chrt (util-linux); SCHED_FIFO needs the permission (root or
# CAP_SYS_NICE), as for the engine itself. Prints Markdown tables; the raw JSON reports stay in
# $OUT (default a new temporary directory).
set -euo pipefail
build=${1:-build/test}
seconds=${2:-10}
repeats=${3:-3}
cli="$build/app/hapticon-cli"
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
port_json=39871
port_bin=39872

echo_for() {  # sched format port count file: stream-echo in the background, until count packets
  local prio=()
  [[ $1 == fifo ]] && prio=(chrt -f 10)
  "${prio[@]}" "$cli" stream-echo --listen "$2:127.0.0.1:$3" --count "$4" \
    --duration "$((seconds + 10))" >"$5" &
}
wait_bound() {  # port: until stream-echo has bound it
  for _ in $(seq 200); do
    if ss -uln | grep -q "127.0.0.1:$1 "; then return 0; fi
    sleep 0.02
  done
  echo "stream-echo did not bind port $1" >&2
  return 1
}
priority() {  # sched: the run's --stream-priority
  [[ $1 == fifo ]] && echo 10 || echo 0
}

echo "| rate | format | streamer, client | received | lost | latency p50 [µs] | p99 [µs] | max [µs] | misses |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for rate in 1000 4000; do
  for fmt in json bin; do
    for sched in normal fifo; do
      port=$port_json
      [[ $fmt == bin ]] && port=$port_bin
      f="$out/latency_${rate}_${fmt}_${sched}"
      echo_for "$sched" "$fmt" "$port" "$((rate * seconds))" "$f.echo.json"
      wait_bound "$port"
      "$cli" run --device sim --rate "$rate" --duration "$seconds" \
        --stream "$fmt:127.0.0.1:$port" --stream-priority "$(priority "$sched")" >"$f.run.json"
      wait
      jq -r --arg rate "$rate" --arg fmt "$fmt" --slurpfile run "$f.run.json" \
        '"| \($rate) | \($fmt) | \($run[0].streams[0].scheduler) | " +
         "\(.received) of \($run[0].streams[0].sent) | \(.lost) | " +
         "\(.latency_us.p50 | floor) | \(.latency_us.p99 | floor) | \(.latency_us.max | floor) | " +
         "\($run[0].missed_deadlines) of \($run[0].cycles) |"' "$f.echo.json"
    done
  done
done

echo
echo "| rate | run | misses without streams | with json + bin streams | with them at SCHED_FIFO 10 |"
echo "| --- | --- | --- | --- | --- |"
for rate in 1000 4000; do
  for i in $(seq "$repeats"); do
    f="$out/misses_${rate}_${i}"
    "$cli" run --device sim --rate "$rate" --duration "$seconds" >"$f.none.json"
    for sched in normal fifo; do
      echo_for "$sched" json "$port_json" "$((rate * seconds))" "$f.echo_json_$sched.json"
      echo_for "$sched" bin "$port_bin" "$((rate * seconds))" "$f.echo_bin_$sched.json"
      wait_bound "$port_json"
      wait_bound "$port_bin"
      "$cli" run --device sim --rate "$rate" --duration "$seconds" \
        --stream "json:127.0.0.1:$port_json" --stream "bin:127.0.0.1:$port_bin" \
        --stream-priority "$(priority "$sched")" >"$f.$sched.json"
      wait
    done
    echo "| $rate | $i | $(jq .missed_deadlines "$f.none.json") of $(jq .cycles "$f.none.json")" \
      "| $(jq .missed_deadlines "$f.normal.json") of $(jq .cycles "$f.normal.json")" \
      "| $(jq .missed_deadlines "$f.fifo.json") of $(jq .cycles "$f.fifo.json") |"
  done
done
echo "raw reports: $out" >&2
