#!/usr/bin/env bash
# Firmware tests, offline: every doctest suite under firmware/test/ (pio test -e native), and
# the Cortex-M3 image (pio run -e qemu_m3) built and smoke-run in QEMU. JUnit XML goes to RESULTS_DIR:
# fw_<suite>.xml per suite (written by firmware/test/test_custom_runner.py) and fw_build.xml
# for the cross build, fw_avr.xml for the Mega 2560 compile check (tools/avr_compile_check.sh).
# Prints "fw: N passed, N failed"; exits non-zero on any failure.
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

# Smoke run of the image in QEMU: start-up, UART0 both ways, SysTick, the controller answering
# hello on its command link (UART1, the servo bus, has no peer here; host/tests/test_sim_qemu.py
# runs it against the servo simulator). The firmware never exits, so QEMU is stopped once the
# reply is there (or after 20 s).
smoke_log="$(mktemp)"
smoke_ok=0
if [ "$build_ok" = 1 ]; then
  elf="$PLATFORMIO_BUILD_DIR/qemu_m3/program.elf"
  qemu-system-arm -M mps2-an385 -nographic -monitor none -serial stdio \
    -semihosting-config enable=on,target=native -kernel "$elf" \
    <<<'{"id":1,"cmd":"hello"}' >"$smoke_log" 2>&1 &
  qemu_pid=$!
  for _ in $(seq 200); do
    if grep -q '"id":1,"ok":true,"proto"' "$smoke_log"; then smoke_ok=1; break; fi
    kill -0 "$qemu_pid" 2>/dev/null || break
    sleep 0.1
  done
  kill "$qemu_pid" 2>/dev/null; wait "$qemu_pid" 2>/dev/null
  cat "$smoke_log"; echo
fi
[ "$smoke_ok" = 1 ] || status=1

# The Arduino layer for the Mega 2560 against Debian's AVR core (tools/avr_compile_check.sh):
# compiles, links and checks that static RAM leaves the stack its room; a few seconds. A missing
# gcc-avr or arduino-core-avr fails this case loudly, never skips it: tools/apt-packages.txt
# installs both. Its own JUnit file (fw_avr.xml), counted by the summary below.
avr_start=$(date +%s)
avr_log="$(mktemp)"
if "$ROOT/tools/avr_compile_check.sh" "$ROOT/build/avr-mega2560" >"$avr_log" 2>&1; then avr_ok=1; else avr_ok=0; status=1; fi
cat "$avr_log"
"$ROOT/.venv/bin/python" - "$RESULTS" "$avr_ok" "$(( $(date +%s) - avr_start ))" "$avr_log" <<'PY' || status=1
import sys
from pathlib import Path
from xml.sax.saxutils import escape

results, ok, secs = Path(sys.argv[1]), sys.argv[2] == "1", sys.argv[3]
log = escape(Path(sys.argv[4]).read_text(errors="replace")[-4000:])
failure = "" if ok else f'<failure message="tools/avr_compile_check.sh failed">{log}</failure>'
(results / "fw_avr.xml").write_text(
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    f'<testsuites><testsuite name="fw_avr" tests="1" failures="{0 if ok else 1}" errors="0" skipped="0" '
    f'time="{secs}"><testcase classname="fw_build" name="avr_mega2560_build" time="{secs}">{failure}'
    f'<system-out>{log}</system-out></testcase></testsuite></testsuites>\n'
)
PY
rm -f "$avr_log"

"$ROOT/.venv/bin/python" - "$RESULTS" "$build_ok" "$build_secs" "$build_log" "$smoke_ok" "$smoke_log" "$ROOT/tools" <<'PY' || status=1
import sys
from pathlib import Path
from xml.sax.saxutils import escape

sys.path.insert(0, sys.argv[7])
from test_summary import count  # noqa: E402  the one JUnit counter

results, build_ok, secs, log = Path(sys.argv[1]), sys.argv[2] == "1", sys.argv[3], sys.argv[4]
smoke_ok, smoke_log = sys.argv[5] == "1", sys.argv[6]


def case(name: str, ok: bool, what: str, log_path: str) -> str:
    failure = "" if ok else '<failure message="%s">%s</failure>' % (
        escape(what), escape(Path(log_path).read_text(errors="replace")[-4000:]))
    return f'<testcase classname="fw_build" name="{name}">{failure}</testcase>'


cases = [case("qemu_m3_build", build_ok, "pio run -e qemu_m3 failed", log),
         case("qemu_m3_smoke", smoke_ok, "qemu_m3 image did not answer hello", smoke_log)]
bad = sum("<failure" in c for c in cases)
(results / "fw_build.xml").write_text(
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    f'<testsuites><testsuite name="fw_build" tests="{len(cases)}" failures="{bad}" '
    f'errors="0" skipped="0" time="{secs}">{"".join(cases)}</testsuite></testsuites>\n'
)

passed = failed = 0
for f in sorted(results.glob("fw_*.xml")):
    p, fl, _ = count(f)
    passed, failed = passed + p, failed + fl
print(f"fw: {passed} passed, {failed} failed")
sys.exit(1 if failed or passed == 0 else 0)
PY
rm -f "$build_log" "$smoke_log"
exit $status
