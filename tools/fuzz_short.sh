#!/usr/bin/env bash
# Short fuzz run of the command layer (make fuzz-short): the line targets from the golden-vector
# seeds for FUZZ_SECONDS (default 40 s: 5/8 the deep fuzz_line, 3/8 the fast fuzz_line_fast),
# then the CAN targets for a quarter of that (half each). Fails on any finding; writes RESULTS_DIR/fuzz.xml (JUnit, one case per target) and prints
# "fuzz: N passed, N failed". Findings are kept in build/fuzz/findings/.
set -uo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
RESULTS="${1:-$ROOT/build/test-results}"
mkdir -p "$RESULTS"
LINE_S="${FUZZ_SECONDS:-40}"
CAN_S=$(( LINE_S / 4 > 5 ? LINE_S / 4 : 5 ))
xml="$RESULTS/fuzz.xml"
cases=""
passed=0
failed=0
add_case() {  # name, failure message ("" = passed)
  if [ -z "$2" ]; then
    cases+="  <testcase classname=\"fuzz\" name=\"$1\"/>"$'\n'; passed=$((passed + 1))
  else
    cases+="  <testcase classname=\"fuzz\" name=\"$1\"><failure message=\"$(echo "$2" | sed 's/[<>&"]/_/g')\"/></testcase>"$'\n'
    failed=$((failed + 1))
  fi
}
finish() {
  printf '<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="fuzz" tests="%d" failures="%d" errors="0" skipped="0">\n%s</testsuite>\n' \
    $((passed + failed)) "$failed" "$cases" >"$xml"
  echo "fuzz: $passed passed, $failed failed"
  [ "$failed" = 0 ]
  exit $?
}
if ! "$ROOT/tools/fuzz_build.sh" >"$RESULTS/fuzz-build.log" 2>&1; then
  add_case "build" "fuzz targets did not build (see fuzz-build.log)"
  finish
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
run() {  # target, seconds, seed dir or "", dictionary
  local t="$1" secs="$2" seeds="$3" dict="$4" log="$RESULTS/$1.log"
  mkdir -p "$work/$t/corpus" "$work/$t/artifacts"
  # shellcheck disable=SC2086
  ASAN_OPTIONS=malloc_context_size=0:quarantine_size_mb=16 "$ROOT/build/fuzz/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
    -seed=1 -print_final_stats=1 -dict="$ROOT/firmware/fuzz/$dict.dict" \
    -artifact_prefix="$work/$t/artifacts/" "$work/$t/corpus" $seeds >"$log" 2>&1
  local rc=$?
  local execs
  execs=$(grep -ao 'number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  if [ $rc -ne 0 ] || ls "$work/$t/artifacts/"* >/dev/null 2>&1; then
    mkdir -p "$ROOT/build/fuzz/findings" && cp "$work/$t/artifacts/"* "$ROOT/build/fuzz/findings/" 2>/dev/null
    grep -a -m3 -E 'INVARIANT|ERROR|SUMMARY' "$log"
    add_case "$t ${secs}s" "finding after ${execs:-?} execs (input in build/fuzz/findings, log in $t.log)"
  else
    echo "fuzz: $t ${execs:-0} execs in $secs s, no finding"
    add_case "$t ${secs}s" ""
  fi
}
run fuzz_line $(( LINE_S * 5 / 8 )) "$ROOT/build/fuzz/seeds" line
run fuzz_line_fast $(( LINE_S - LINE_S * 5 / 8 )) "$ROOT/build/fuzz/seeds_fast" line
run fuzz_can $(( CAN_S / 2 > 1 ? CAN_S / 2 : 1 )) "" can
run fuzz_can_fast $(( CAN_S - CAN_S / 2 > 1 ? CAN_S - CAN_S / 2 : 1 )) "" can
finish
