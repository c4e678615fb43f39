#!/usr/bin/env bash
# Firmware tests, offline: every doctest suite under firmware/test/ (pio test -e native), and
# the Cortex-M3 image (pio run -e qemu_m3) built and smoke-run in QEMU. JUnit XML goes to RESULTS_DIR:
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

# Smoke run of the image in QEMU: start-up, UART0 both ways, SysTick, semihosting exit.
smoke_log="$(mktemp)"
smoke_ok=0
if [ "$build_ok" = 1 ]; then
  elf="$PLATFORMIO_BUILD_DIR/qemu_m3/program.elf"
  if printf 'ping\nexit\n' | timeout 60 qemu-system-arm -M mps2-an385 -nographic -monitor none \
       -serial stdio -semihosting-config enable=on,target=native -icount shift=5 \
       -kernel "$elf" >"$smoke_log" 2>&1 && grep -q "echo: ping" "$smoke_log" && grep -q "bye" "$smoke_log"; then
    smoke_ok=1
  fi
  cat "$smoke_log"
fi
[ "$smoke_ok" = 1 ] || status=1

"$ROOT/.venv/bin/python" - "$RESULTS" "$build_ok" "$build_secs" "$build_log" "$smoke_ok" "$smoke_log" <<'PY' || status=1
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import escape

results, build_ok, secs, log = Path(sys.argv[1]), sys.argv[2] == "1", sys.argv[3], sys.argv[4]
smoke_ok, smoke_log = sys.argv[5] == "1", sys.argv[6]


def case(name: str, ok: bool, what: str, log_path: str) -> str:
    failure = "" if ok else '<failure message="%s">%s</failure>' % (
        escape(what), escape(Path(log_path).read_text(errors="replace")[-4000:]))
    return f'<testcase classname="fw_build" name="{name}">{failure}</testcase>'


cases = [case("qemu_m3_build", build_ok, "pio run -e qemu_m3 failed", log),
         case("qemu_m3_smoke", smoke_ok, "qemu_m3 image did not echo and exit", smoke_log)]
bad = sum("<failure" in c for c in cases)
(results / "fw_build.xml").write_text(
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    f'<testsuites><testsuite name="fw_build" tests="{len(cases)}" failures="{bad}" '
    f'errors="0" skipped="0" time="{secs}">{"".join(cases)}</testsuite></testsuites>\n'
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
rm -f "$build_log" "$smoke_log"
exit $status
