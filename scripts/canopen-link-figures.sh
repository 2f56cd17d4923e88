#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The figures of docs/canopen-results.md, "The link under a real machine's timing": missed TPDOs
# per 10 000 cycles and the longest gap, quiet and loaded, at 1 and 2 kHz, and faults per 100
# connections, for one or more builds of hapticon-cli + hapticon-devsim (e.g. before and after a
# change), run in the same session so they see the same machine.
#
#   scripts/canopen-link-figures.sh LABEL=BINDIR [LABEL=BINDIR...]
#     BINDIR holds hapticon-cli and hapticon-devsim (e.g. build/test/app/cli and .../devsim are
#     both looked for under BINDIR/app/cli and BINDIR/app/devsim when BINDIR is a build dir).
#   Environment: DURATION (s per run, default 10), RUNS (runs per cell, default 2),
#   CONNECTIONS (default 100), OUT (directory for the JSON reports, default /tmp/canlink-fig).
# Default options everywhere, as a new user runs them (no --can-lockstep): unix: endpoints
# under /tmp. "loaded": one CPU hog (`sh -c 'while :; do :; done'` at nice 0) for the run.
# Prints one table row per cell, tab-separated (with the 1-minute load average before the cell:
# the machine may be shared), and leaves the reports in $OUT.
set -euo pipefail

DURATION=${DURATION:-10}
RUNS=${RUNS:-2}
CONNECTIONS=${CONNECTIONS:-100}
OUT=${OUT:-/tmp/canlink-fig}
mkdir -p "$OUT"
ENDS="unix:/tmp/canlink_fig_a,unix:/tmp/canlink_fig_b"
# 2 kHz: the reference layout's classic CAN bus (3 drives) is over its load limit there, so both
# buses run CAN FD (5 Mbit/s data phase) and the limit is 100 % (the FD bus with 4 drives is at
# 92 % worst case) in a copy of its "can" section (the unix: transport does not care; the load
# check does).
here=$(cd "$(dirname "$0")/.." && pwd)
FD_MAPPING="$OUT/can-fd-both.json"
python3 - "$here/resources/devices/reference-canopen.json" "$FD_MAPPING" <<'PY'
import json, sys
can = json.load(open(sys.argv[1]))["can"]
for b in can["buses"]:
    b["data_bitrate"] = 5000000
can["load_limit_percent"] = 100
json.dump(can, open(sys.argv[2], "w"), indent=1)
PY
mapping_args() { [[ $1 == 2000 ]] && echo "--can-mapping $FD_MAPPING"; true; }

find_bin() {  # dir name
  for p in "$1/$2" "$1/app/cli/$2" "$1/app/devsim/$2"; do
    [[ -x "$p" ]] && { echo "$p"; return; }
  done
  echo "no $2 under $1" >&2
  exit 2
}

hog_pid=""
start_hog() { nice -n 0 sh -c 'while :; do :; done' & hog_pid=$!; }
stop_hog() {
  [[ -n "$hog_pid" ]] && { kill "$hog_pid" 2>/dev/null; wait "$hog_pid" 2>/dev/null || true; }
  hog_pid=""
}
devsim_pid=""
start_devsim() {  # devsim-binary log [mapping args...]
  local bin=$1 log=$2
  shift 2
  "$bin" --listen "$ENDS" "$@" >"$log" 2>&1 & devsim_pid=$!
  sleep 0.5
}
stop_devsim() {
  [[ -n "$devsim_pid" ]] && { kill "$devsim_pid" 2>/dev/null; wait "$devsim_pid" 2>/dev/null || true; }
  devsim_pid=""
}
trap 'stop_hog; stop_devsim' EXIT

summarise() {  # label load rate files...
  python3 - "$@" <<'EOF'
import json, sys
label, load, rate, loadavg, files = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
cycles = late = faults = 0
gap = None
first_fault = []
for f in files:
    try:
        d = json.load(open(f))
    except ValueError:
        print("%s: no report (see %s.err)" % (f, f), file=sys.stderr)
        continue
    cycles += d["cycles"]
    late += d["can"]["protocol"]["late_cycles"]
    faults += 1 if d["faults"] else 0
    if d["faults"]:
        first_fault.append("%s@%d" % (d["faults"][0]["text"].replace("canopen: ", "")[:24],
                                      d["faults"][0]["cycle"]))
    if "missed_samples" in d:
        g = d["missed_samples"]["longest_gap_cycles"]
        gap = g if gap is None else max(gap, g)
print("\t".join([label, load, rate, str(len(files)), str(cycles),
                 "%.1f" % (1e4 * late / cycles if cycles else 0.0),
                 "n/a" if gap is None else "%d (%.1f ms)" % (gap, 1e3 * gap / float(rate)),
                 "%d/%d" % (faults, len(files)), loadavg, "; ".join(first_fault)]))
EOF
}

echo -e "build\tload\trate_hz\truns\tcycles\tmissed_per_10k\tlongest_gap\truns_faulted\tloadavg_1min\tfirst_faults"
for spec in "$@"; do
  label=${spec%%=*}
  dir=${spec#*=}
  cli=$(find_bin "$dir" hapticon-cli)
  devsim=$(find_bin "$dir" hapticon-devsim)
  for load in quiet loaded; do
    for rate in 1000 2000; do
      files=()
      loadavg=$(cut -d' ' -f1 /proc/loadavg)
      [[ $load == loaded ]] && start_hog
      for r in $(seq 1 "$RUNS"); do
        f="$OUT/${label}_${load}_${rate}_$r.json"
        # shellcheck disable=SC2046
        start_devsim "$devsim" "$OUT/${label}_devsim.log" $(mapping_args "$rate")
        # shellcheck disable=SC2046
        "$cli" run --device canopen --can "$ENDS" --rate "$rate" --duration "$DURATION" \
          $(mapping_args "$rate") >"$f" 2>"$f.err" || true
        stop_devsim
        files+=("$f")
      done
      stop_hog
      summarise "$label" "$load" "$rate" "$loadavg" "${files[@]}"
    done
  done
done

# Faults per connection: one emulator, CONNECTIONS short runs in a row (quiet machine).
echo -e "build\tconnections\tconnect_failed\truns_faulted\tfirst_faults"
for spec in "$@"; do
  label=${spec%%=*}
  dir=${spec#*=}
  cli=$(find_bin "$dir" hapticon-cli)
  devsim=$(find_bin "$dir" hapticon-devsim)
  start_devsim "$devsim" "$OUT/${label}_devsim_conn.log"
  failed=0
  faulted=0
  reasons=""
  for i in $(seq 1 "$CONNECTIONS"); do
    f="$OUT/${label}_conn_$i.json"
    if ! "$cli" run --device canopen --can "$ENDS" --duration 0.2 >"$f" 2>"$f.err"; then
      failed=$((failed + 1))
      continue
    fi
    if python3 -c 'import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))["faults"] else 1)' "$f"; then
      faulted=$((faulted + 1))
      reasons+=$(python3 -c 'import json,sys; f=json.load(open(sys.argv[1]))["faults"][0]; print("%s@%d; " % (f["text"].replace("canopen: ","")[:24], f["cycle"]))' "$f")
    fi
  done
  stop_devsim
  echo -e "$label\t$CONNECTIONS\t$failed\t$faulted\t$reasons"
done
