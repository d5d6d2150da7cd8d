#!/usr/bin/env bash
# Times the explorer's views: starts `dec serve --port 0` (DEC, default the release build),
# requests each view RUNS times (default 20) after one warm-up, and prints the median and
# the largest of the server's compute time (Server-Timing) and of the whole request (curl).
# PARAMS=FILE serves that file (a chain file: the chain's views, the FRF by the period map
# with RUNS_FRF runs, default 3). At the end, UPDATE (default `delay=0.15&kd=-600`, for a
# chain `kd.hip=-30`) times whole updates: stability and chart requested at once, as the
# page does, wall time over RUNS of them.
# Usage: cargo build --release -p dec-cli && scripts/explorer_timing.sh
#        PARAMS=params/two-link.json RUNS=5 scripts/explorer_timing.sh
set -euo pipefail
cd "$(dirname "$0")/.."
dec="${DEC:-target/release/dec}"
runs="${RUNS:-20}"
params="${PARAMS:-}"
out="$(mktemp)"
if [ -n "$params" ]; then
  "$dec" serve --port 0 --params "$params" > "$out" &
  targets=("api/stability?" "api/chart?" "api/chart?joint=ankle" "api/response?" \
    "api/frf?dead_band.hip=0" "api/frf?sequence=prts80&state_duration=0.05" "api/frf?" \
    "?kd.hip=-30")
  update="${UPDATE:-kd.hip=-30}"
else
  "$dec" serve --port 0 > "$out" &
  targets=("api/stability?" "api/stability?delay=0.15" \
    "api/chart?" "api/chart?delay=0.15" "api/chart?delay=0.15&chart_n=100" "api/chart?delay=0.15&chart_n=50" \
    "api/response?" "api/response?delay=0.15" \
    "api/frf?" "api/frf?delay=0.1" \
    "?delay=0.15")
  update="${UPDATE:-delay=0.15&kd=-600}"
fi
server=$!
trap 'kill $server 2>/dev/null; rm -f "$out"' EXIT
for _ in $(seq 100); do grep -q http "$out" && break; sleep 0.1; done
base="$(grep -o 'http://[0-9.:]*/' "$out")"
printf '%-44s %12s %12s %12s %12s\n' "request" "compute med" "compute max" "total med" "total max"
for target in "${targets[@]}"; do
  curl -s -o /dev/null "$base$target"
  compute=(); total=()
  n="$runs"
  # A period-map FRF takes seconds: fewer runs.
  if [ -n "$params" ] && [[ "$target" == api/frf* ]] && [[ "$target" != *dead_band.hip=0* ]]; then
    n="${RUNS_FRF:-3}"
  fi
  for _ in $(seq "$n"); do
    line="$(curl -s -o /dev/null -D - -w 'total=%{time_total}\n' "$base$target" | tr -d '\r')"
    compute+=("$(sed -n 's/^server-timing: compute;dur=//p' <<< "$line")")
    total+=("$(sed -n 's/^total=//p' <<< "$line" | awk '{printf "%.1f", $1 * 1000}')")
  done
  stats() { printf '%s\n' "$@" | grep . | sort -g | awk '{a[NR]=$1} END {if (NR) printf "%.1f %.1f", a[int((NR+1)/2)], a[NR]; else printf "- -"}'; }
  read -r cm cx <<< "$(stats "${compute[@]}")"
  read -r tm tx <<< "$(stats "${total[@]}")"
  printf '%-44s %9s ms %9s ms %9s ms %9s ms\n' "/$target" "$cm" "$cx" "$tm" "$tx"
done
walls=()
for _ in $(seq "$runs"); do
  start="$(date +%s%N)"
  curl -s -o /dev/null "${base}api/stability?$update" & a=$!
  curl -s -o /dev/null "${base}api/chart?$update" & b=$!
  wait "$a" "$b"
  walls+=("$(( ($(date +%s%N) - start) / 100000 ))")
done
printf '%s\n' "${walls[@]}" | sort -g | awk -v q="$update" '{a[NR]=$1/10} END {printf "update (stability + chart at once) ?%s: median %.1f ms, max %.1f ms\n", q, a[int((NR+1)/2)], a[NR]}'
