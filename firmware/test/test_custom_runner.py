"""PlatformIO test runner for `test_framework = custom`: doctest from Debian's doctest-dev.

PlatformIO's own DoctestTestRunner would download doctest from its registry; with
EXTRA_LIB_DEPS = None it uses the system header (#include <doctest/doctest.h>) instead.

When MIURA_TEST_RESULTS names a folder (tools/fw_test.sh sets it), each suite's binary runs a
second time with doctest's JUnit reporter into <folder>/fw_<suite>.xml: doctest sends every
reporter to the same stream, and PlatformIO must parse the console one from stdout. doctest's
JUnit counts assertions in "tests"; the file is rewritten to count test cases, which is what
tools/test_summary.py sums. A suite that does not build or crashes gets one errored case, so
that it cannot drop out of the summary.
"""

import os
import subprocess
import xml.etree.ElementTree as ET

import click
from platformio.test.result import TestStatus
from platformio.test.runners.doctest import DoctestTestRunner
from platformio.test.runners.readers.native import NativeTestOutputReader

JUNIT_TIMEOUT_S = 300


class CustomTestRunner(DoctestTestRunner):
    EXTRA_LIB_DEPS = None

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._junit_done = False

    def stage_testing(self):
        # PlatformIO's doctest parser sees a test case only in --success output, and decides
        # pass/fail from the parsed cases (a crash still fails through the exit status).
        own_args = list(self.options.program_args or [])
        self.options.program_args = own_args + ["--success", "--no-exitcode"]
        try:
            result = super().stage_testing()
        finally:
            self.options.program_args = own_args
        if not self.options.without_testing:
            self._write_junit()
        return result

    def teardown(self):
        super().teardown()
        if self._results_dir() and not self._junit_done and not self.options.without_testing:
            self._write_error_junit(f"suite did not run to the end ({self.test_suite.status.name})")

    @staticmethod
    def _results_dir():
        folder = os.environ.get("MIURA_TEST_RESULTS")
        if folder:
            os.makedirs(folder, exist_ok=True)
            return os.path.abspath(folder)
        return None

    def _suite_label(self):
        return "fw_" + self.test_suite.test_name.replace(os.sep, "_")

    def _out_path(self):
        return os.path.join(self._results_dir(), self._suite_label() + ".xml")

    def _write_junit(self):
        if not self._results_dir():
            return
        out = self._out_path()
        cmd = NativeTestOutputReader(self).get_testing_command()
        cmd = cmd + ["--reporters=junit", f"--out={out}", "--no-version"]
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=JUNIT_TIMEOUT_S, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            self._write_error_junit(f"JUnit run failed: {exc}")
            return
        try:
            tree = ET.parse(out)
        except (OSError, ET.ParseError):
            self._write_error_junit(f"no JUnit output (exit {proc.returncode})")
            return
        self._count_test_cases(tree, self._suite_label())
        tree.write(out, encoding="utf-8", xml_declaration=True)
        self._junit_done = True
        if proc.returncode != 0 and self.test_suite.status == TestStatus.PASSED:
            click.secho(f"{self._suite_label()}: JUnit run exited {proc.returncode}", fg="red", err=True)

    @staticmethod
    def _count_test_cases(tree, name):
        root = tree.getroot()
        suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
        for ts in suites:
            cases = ts.findall("testcase")
            failed = sum(1 for c in cases if c.find("failure") is not None)
            errored = sum(
                1 for c in cases if c.find("failure") is None and c.find("error") is not None
            )
            skipped = sum(
                1 for c in cases if c.get("skipped") == "true" or c.find("skipped") is not None
            )
            ts.set("name", name)
            ts.set("tests", str(len(cases)))
            ts.set("failures", str(failed))
            ts.set("errors", str(errored))
            ts.set("skipped", str(skipped))

    def _write_error_junit(self, why):
        label = self._suite_label()
        click.secho(f"{label}: {why}", fg="red", err=True)
        root = ET.Element("testsuites")
        ts = ET.SubElement(
            root, "testsuite", name=label, tests="1", failures="0", errors="1", skipped="0"
        )
        case = ET.SubElement(ts, "testcase", classname=label, name="suite")
        ET.SubElement(case, "error", message=why)
        ET.ElementTree(root).write(self._out_path(), encoding="utf-8", xml_declaration=True)
        self._junit_done = True
