#!/usr/bin/env bash
# Firmware tests, offline: every doctest suite under firmware/test/ (pio test -e native) and
# the Cortex-M3 image (pio run -e qemu_m3, build only). JUnit XML goes to RESULTS_DIR:
# fw_<suite>.xml per suite (written by firmware/test/test_custom_runner.py) and fw_build.xml
# for the cross build. Prints "fw: N passed, N failed"; exits non-zero on any failure.
set -uo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
RESULTS="$(mkdir -p "${1:-$ROOT/build/test-results}" && cd "${1:-$ROOT/build/test-results}" && pwd)"
export PLATFORMIO_CORE_DIR="$ROOT/.pio-core"
export PLATFORMIO_DISABLE_UPGRADE_CHECK=true
export PATH="$ROOT/.venv/bin:$PATH"
export MIURA_TEST_RESULTS="$RESULTS"
PIO="$ROOT/.venv/bin/pio"
JOBS="${FW_JOBS:-2}"

[ -x "$PIO" ] || { echo "fw_test: $PIO missing; run tools/setup.sh" >&2; exit 1; }
"$ROOT/tools/pio_setup.sh" >/dev/null || exit 1
rm -f "$RESULTS"/fw_*.xml
# A build folder of its own: PlatformIO cleans and rewrites its build folder per test suite, so a
# `pio test` running at the same time in firmware/.pio would delete this run's objects. It stays
# at one path because the object cache (build_cache_dir) keys on the output paths; a lock
# serialises two fw_test runs on it.
mkdir -p "$ROOT/build/pio-fw"
export PLATFORMIO_BUILD_DIR="$ROOT/build/pio-fw"
exec 9>"$ROOT/build/pio-fw.lock"
if ! flock -n 9; then
  echo "fw_test: waiting for another fw_test run to finish"
  flock 9
fi
cd "$ROOT/firmware"

status=0
"$PIO" test -e native || status=1

build_start=$(date +%s)
build_log="$(mktemp)"
if "$PIO" run -e qemu_m3 -j "$JOBS" >"$build_log" 2>&1; then
  build_ok=1
else
  build_ok=0; status=1
fi
cat "$build_log"
build_secs=$(( $(date +%s) - build_start ))

"$ROOT/.venv/bin/python" - "$RESULTS" "$build_ok" "$build_secs" "$build_log" <<'PY' || status=1
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import escape

results, build_ok, secs, log = Path(sys.argv[1]), sys.argv[2] == "1", sys.argv[3], sys.argv[4]
failure = "" if build_ok else (
    '<failure message="pio run -e qemu_m3 failed">%s</failure>'
    % escape(Path(log).read_text(errors="replace")[-4000:])
)
(results / "fw_build.xml").write_text(
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    f'<testsuites><testsuite name="fw_build" tests="1" failures="{0 if build_ok else 1}" '
    f'errors="0" skipped="0" time="{secs}"><testcase classname="fw_build" name="qemu_m3" '
    f'time="{secs}">{failure}</testcase></testsuite></testsuites>\n'
)

passed = failed = 0
files = sorted(results.glob("fw_*.xml"))
for f in files:
    for ts in ET.parse(f).getroot().iter("testsuite"):
        n, bad = int(ts.get("tests", 0)), int(ts.get("failures", 0)) + int(ts.get("errors", 0))
        skipped = int(ts.get("skipped", 0))
        passed, failed = passed + n - bad - skipped, failed + bad
print(f"fw: {passed} passed, {failed} failed")
sys.exit(1 if failed or passed == 0 else 0)
PY
rm -f "$build_log"
exit $status
