#!/usr/bin/env bash
# Times the explorer's views: starts `dec serve --port 0` (DEC, default the release build),
# requests each view RUNS times (default 20) after one warm-up, and prints the median and
# the largest of the server's compute time (Server-Timing) and of the whole request (curl).
# Usage: cargo build --release -p dec-cli && scripts/explorer_timing.sh
set -euo pipefail
cd "$(dirname "$0")/.."
dec="${DEC:-target/release/dec}"
runs="${RUNS:-20}"
out="$(mktemp)"
"$dec" serve --port 0 > "$out" &
server=$!
trap 'kill $server 2>/dev/null; rm -f "$out"' EXIT
for _ in $(seq 100); do grep -q http "$out" && break; sleep 0.1; done
base="$(grep -o 'http://[0-9.:]*/' "$out")"
printf '%-44s %12s %12s %12s %12s\n' "request" "compute med" "compute max" "total med" "total max"
for target in \
  "api/stability?" "api/stability?delay=0.15" \
  "api/chart?" "api/chart?delay=0.15" "api/chart?delay=0.15&chart_n=100" "api/chart?delay=0.15&chart_n=50" \
  "api/response?" "api/response?delay=0.15" \
  "api/frf?" "api/frf?delay=0.1" \
  "?delay=0.15"; do
  curl -s -o /dev/null "$base$target"
  compute=(); total=()
  for _ in $(seq "$runs"); do
    line="$(curl -s -o /dev/null -D - -w 'total=%{time_total}\n' "$base$target" | tr -d '\r')"
    compute+=("$(sed -n 's/^server-timing: compute;dur=//p' <<< "$line")")
    total+=("$(sed -n 's/^total=//p' <<< "$line" | awk '{printf "%.1f", $1 * 1000}')")
  done
  stats() { printf '%s\n' "$@" | grep . | sort -g | awk '{a[NR]=$1} END {if (NR) printf "%.1f %.1f", a[int((NR+1)/2)], a[NR]; else printf "- -"}'; }
  read -r cm cx <<< "$(stats "${compute[@]}")"
  read -r tm tx <<< "$(stats "${total[@]}")"
  printf '%-44s %9s ms %9s ms %9s ms %9s ms\n' "/$target" "$cm" "$cx" "$tm" "$tx"
done
