#!/usr/bin/env bash
# Short fuzz run of the command layer (make fuzz-short): ~40 s of firmware/fuzz/fuzz_line from
# the golden-vector seeds. Fails on any finding; writes RESULTS_DIR/fuzz.xml (JUnit) and prints
# "fuzz: N passed, N failed". FUZZ_SECONDS changes the length.
set -uo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
RESULTS="${1:-$ROOT/build/test-results}"
mkdir -p "$RESULTS"
SECONDS_RUN="${FUZZ_SECONDS:-40}"
xml="$RESULTS/fuzz.xml"
write_xml() {  # $1 = failed (0/1), $2 = message
  local fail=""
  [ "$1" = 1 ] && fail="<failure message=\"$(echo "$2" | sed 's/[<>&"]/_/g')\"/>"
  cat >"$xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="fuzz" tests="1" failures="$1" errors="0" skipped="0">
  <testcase classname="fuzz" name="fuzz_line ${SECONDS_RUN}s">$fail</testcase>
</testsuite>
XML
}
if ! bin="$("$ROOT/tools/fuzz_build.sh" 2>"$RESULTS/fuzz-build.log" | tail -1)"; then
  write_xml 1 "fuzz target did not build (see fuzz-build.log)"
  echo "fuzz: 0 passed, 1 failed (build)"; exit 1
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/corpus" "$work/artifacts"
log="$RESULTS/fuzz.log"
"$bin" -max_total_time="$SECONDS_RUN" -timeout=10 -rss_limit_mb=2048 -seed=1 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" "$ROOT/build/fuzz/seeds" >"$log" 2>&1
rc=$?
execs=$(grep -o 'number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
if [ $rc -ne 0 ] || ls "$work/artifacts/"* >/dev/null 2>&1; then
  mkdir -p "$ROOT/build/fuzz/findings" && cp "$work/artifacts/"* "$ROOT/build/fuzz/findings/" 2>/dev/null
  write_xml 1 "finding after ${execs:-?} execs (input in build/fuzz/findings, log in fuzz.log)"
  grep -m3 -E 'INVARIANT|ERROR|SUMMARY' "$log"
  echo "fuzz: 0 passed, 1 failed (${execs:-?} execs)"; exit 1
fi
write_xml 0 ""
echo "fuzz: 1 passed, 0 failed (${execs:-0} execs in ${SECONDS_RUN} s)"
