#!/usr/bin/env bash
# Checks that two builds of dec give byte-identical results for `dec frf --measured`:
# the same stdout, stderr and exit status on the 63 MB, 9-column recording of
# docs/performance.md and on variants of it that take every route of the reader (the
# 3-column cut, \r\n ends, a byte-order mark, ';' fields with a decimal comma, metadata
# lines, --rate without a time column, the CSV output, a quoted field, a ragged row, a
# bad number, a gap with and without --fill-gaps, the file through a pipe).
# Usage: scripts/frf_measured_parity.sh OLD_DEC NEW_DEC [WORK_DIR]
# (e.g. a release build of main copied to /tmp/dec-main, and target/release/dec).
set -euo pipefail
cd "$(dirname "$0")/.."
old="$1"
new="$2"
dir="${3:-$(mktemp -d)}"
mkdir -p "$dir"
cat > "$dir/rec.json" <<'EOF'
{"x0":[0,0,0,0],"input":{"kind":"prts","sequence":"peterka242","state_duration":0.25,"peak_to_peak":0.0349},"t_end":363,"dt":0.001}
EOF
rec="$dir/rec.csv"
[ -s "$rec" ] || "$new" simulate --params params/human.json --scenario "$dir/rec.json" --periodic-start --out "$rec"
lines=$(wc -l < "$rec")
cut -d, -f1,3,6 "$rec" > "$dir/rec3.csv"
sed 's/$/\r/' "$rec" > "$dir/crlf.csv"
{ printf '\xef\xbb\xbf'; cat "$rec"; } > "$dir/bom.csv"
tr ',.' ';,' < "$rec" > "$dir/semicolon.csv"
{ printf 'subject: 7\ndate: 2026-12-24\n# exported by a lab\n'; cat "$rec"; } > "$dir/meta.csv"
sed "\$ s/^\\([^,]*\\),/\"\\1\",/" "$rec" > "$dir/quoted.csv"
sed '200000 s/,[^,]*$//' "$rec" > "$dir/ragged.csv"
sed '200000 s/^\([^,]*\),\([^,]*\),[^,]*,/\1,\2,x,/' "$rec" > "$dir/badnum.csv"
sed '200000 s/^\([^,]*\),\([^,]*\),[^,]*,/\1,\2,,/' "$rec" > "$dir/gap.csv"
cut -d, -f2- "$rec" > "$dir/notime.csv"

stim=(--stimulus prts:peterka242:0.25)
cols=(--columns t,alpha_fs,alpha_bs)
cases=(
  "rec.csv|${cols[*]} ${stim[*]}"
  "rec.csv|${cols[*]} ${stim[*]} --format csv"
  "rec.csv|${cols[*]} --stimulus auto"
  "rec3.csv|${cols[*]} ${stim[*]}"
  "crlf.csv|${cols[*]} ${stim[*]}"
  "bom.csv|${cols[*]} ${stim[*]}"
  "semicolon.csv|${cols[*]} ${stim[*]} --decimal ,"
  "meta.csv|${cols[*]} ${stim[*]} --skip-lines 2"
  "notime.csv|--columns ,alpha_fs,alpha_bs --rate 1000 ${stim[*]}"
  "rec.csv|${cols[*]} --rate 1000 ${stim[*]}"
  "quoted.csv|${cols[*]} ${stim[*]}"
  "ragged.csv|${cols[*]} ${stim[*]}"
  "badnum.csv|${cols[*]} ${stim[*]}"
  "gap.csv|${cols[*]} ${stim[*]}"
  "gap.csv|${cols[*]} ${stim[*]} --fill-gaps"
)
failed=0
run() { # BIN FILE ARGS... -> prints status; stdout and stderr to files
  local bin="$1" tag="$2" file="$3"
  shift 3
  set +e
  # shellcheck disable=SC2068
  "$bin" frf --measured "$file" $@ > "$dir/$tag.out" 2> "$dir/$tag.err"
  echo $? > "$dir/$tag.status"
  set -e
}
for case in "${cases[@]}"; do
  file="${case%%|*}"
  args="${case#*|}"
  # shellcheck disable=SC2086
  run "$old" old "$dir/$file" $args
  # shellcheck disable=SC2086
  run "$new" new "$dir/$file" $args
  if cmp -s "$dir/old.out" "$dir/new.out" && cmp -s "$dir/old.err" "$dir/new.err" \
    && cmp -s "$dir/old.status" "$dir/new.status"; then
    printf 'same    exit %s  %6s bytes  %s %s\n' "$(cat "$dir/new.status")" "$(wc -c < "$dir/new.out")" "$file" "$args"
  else
    printf 'DIFFER  %s %s\n' "$file" "$args"
    failed=1
  fi
done
# The new build through a pipe (the whole-text route) against the file (the stream),
# the file's name put back in the report.
# shellcheck disable=SC2086
"$new" frf --measured /dev/stdin ${cols[*]} ${stim[*]} < <(cat "$rec") | sed "s#\"/dev/stdin\"#\"$rec\"#" > "$dir/pipe.out"
"$new" frf --measured "$rec" "${cols[@]}" "${stim[@]}" > "$dir/file.out"
if cmp -s "$dir/pipe.out" "$dir/file.out"; then
  echo "same    the recording through a pipe and as a file ($lines lines)"
else
  echo "DIFFER  the recording through a pipe and as a file"
  failed=1
fi
exit $failed
