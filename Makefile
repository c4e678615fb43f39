# Two commands for users: `make demo` and `make test`. Both install what is missing first.
SHELL := /bin/bash
VENV  := .venv
PY    := $(VENV)/bin/python
export PLATFORMIO_CORE_DIR := $(CURDIR)/.pio-core
export PLATFORMIO_DISABLE_UPGRADE_CHECK := true
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
RESULTS := build/test-results

.PHONY: setup demo test typecheck host-test fw-test fuzz-short hil-test test-summary clean bench-ik qemu-run

setup:
	@tools/setup.sh

demo: setup
	$(PY) -m miura demo --out demo-out

# Every suite writes JUnit XML to $(RESULTS); the summary sums them into one closing line.
test: setup
	@rm -rf $(RESULTS); mkdir -p $(RESULTS)
	@status=0; \
	for t in typecheck host-test fw-test fuzz-short hil-test; do \
	  $(MAKE) --no-print-directory $$t || status=1; \
	done; \
	$(PY) tools/test_summary.py $(RESULTS) || status=1; \
	exit $$status

# The host package is typed: mypy --strict (pyproject) over it is one more test case.
typecheck:
	cd host && ../$(PY) -m mypy src --junit-xml ../$(RESULTS)/mypy.xml

host-test:
	$(PY) -m pytest -q host/tests --junitxml=$(RESULTS)/host.xml

fw-test:
	@if [ -x tools/fw_test.sh ]; then tools/fw_test.sh $(RESULTS); else echo "fw-test: not yet wired"; fi

fuzz-short:
	@if [ -x tools/fuzz_short.sh ]; then tools/fuzz_short.sh $(RESULTS); else echo "fuzz-short: not yet wired"; fi

hil-test:
	@if [ -d hil_tests ] && ls hil_tests/test_*.py >/dev/null 2>&1; then \
	  $(PY) -m pytest -q hil_tests --junitxml=$(RESULTS)/hil.xml; \
	else echo "hil-test: no tests yet"; fi

# IK cost on the emulated Cortex-M3 (fixed point against double); last line is the headline.
bench-ik: setup
	$(PY) tools/bench/ik_cost

# The qemu_m3 image (the controller firmware) in QEMU (mps2-an385), its command link (UART0) on
# this terminal; the servo bus (UART1) has no peer here: `miura sim --target qemu` gives it one.
qemu-run: setup
	cd firmware && $(CURDIR)/$(VENV)/bin/pio run -e qemu_m3 -t exec

clean:
	rm -rf build firmware/.pio demo-out
