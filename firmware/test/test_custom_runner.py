"""PlatformIO test runner for `test_framework = custom`: doctest from Debian's doctest-dev.

PlatformIO's own DoctestTestRunner would download doctest from its registry; with
EXTRA_LIB_DEPS = None it uses the system header (#include <doctest/doctest.h>) instead.

How a suite runs: its binary runs once with doctest's JUnit reporter into an XML file, and the
test cases PlatformIO reports are read from that file. PlatformIO's own doctest parser needs
--success output, one line per assertion, and takes quadratic time on it: minutes for a suite that
checks thousands of reference vectors. When a case fails, the binary runs again with the console
reporter, which prints only the failed assertions, so the details are on screen.

When MIURA_TEST_RESULTS names a folder (tools/fw_test.sh sets it), the XML is kept there as
fw_<suite>.xml, rewritten to count test cases (doctest's JUnit counts assertions in "tests"):
tools/test_summary.py sums those files. A suite that does not build, crashes or times out gets one
errored case, so that it cannot drop out of the summary.
"""

import os
import subprocess
import tempfile
import xml.etree.ElementTree as ET

import click
from platformio.test.exception import UnitTestError
from platformio.test.result import TestCase, TestStatus
from platformio.test.runners.doctest import DoctestTestRunner
from platformio.test.runners.readers.native import NativeTestOutputReader

SUITE_TIMEOUT_S = int(os.environ.get("MIURA_TEST_TIMEOUT", "600"))


class CustomTestRunner(DoctestTestRunner):
    EXTRA_LIB_DEPS = None

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._junit_done = False

    # -- PlatformIO stages ---------------------------------------------------------------

    def stage_testing(self):
        if self.options.without_testing:
            return None
        click.secho("Testing...", bold=True)
        keep = self._results_dir()
        with tempfile.TemporaryDirectory() as tmp:
            out = self._out_path() if keep else os.path.join(tmp, "junit.xml")
            self._run_suite(out)
        return None

    def teardown(self):
        super().teardown()
        if self._results_dir() and not self._junit_done and not self.options.without_testing:
            self._write_error_junit(f"suite did not run to the end ({self.test_suite.status.name})")

    # -- running -------------------------------------------------------------------------

    def _command(self):
        return list(NativeTestOutputReader(self).get_testing_command())

    def _run_suite(self, out):
        cmd = self._command() + ["--reporters=junit", f"--out={out}", "--no-version"]
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=SUITE_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired as exc:
            raise UnitTestError(f"suite timed out after {SUITE_TIMEOUT_S} s") from exc
        # The program's own output (and any sanitizer report) is shown, not swallowed.
        for stream in (proc.stdout, proc.stderr):
            text = stream.decode("utf-8", "replace").strip()
            if text and (self.options.verbose or proc.returncode != 0):
                click.echo(text)
        try:
            tree = ET.parse(out)
        except (OSError, ET.ParseError) as exc:
            raise UnitTestError(f"no JUnit report (exit status {proc.returncode})") from exc
        failed = self._report_cases(tree)
        self._count_test_cases(tree, self._suite_label())
        if self._results_dir():
            tree.write(out, encoding="utf-8", xml_declaration=True)
            self._junit_done = True
        if failed:
            self._show_failures()
        if proc.returncode < 0 or (proc.returncode != 0 and not failed):
            raise UnitTestError(f"test program exited with status {proc.returncode}")

    def _report_cases(self, tree):
        failed = 0
        for case in tree.getroot().iter("testcase"):
            problem = case.find("failure")
            if problem is None:
                problem = case.find("error")
            status = TestStatus.PASSED if problem is None else TestStatus.FAILED
            if case.get("skipped") == "true" or case.find("skipped") is not None:
                status = TestStatus.SKIPPED
            failed += status == TestStatus.FAILED
            message = None if problem is None else (problem.get("message") or "").strip() or None
            tc = TestCase(name=case.get("name", "?"), status=status, message=message)
            self.test_suite.add_case(tc)
            click.echo(tc.humanize())
        return failed

    def _show_failures(self):
        # Console reporter without --success: only failing assertions are printed.
        try:
            proc = subprocess.run(
                self._command() + ["--no-version"],
                capture_output=True,
                timeout=SUITE_TIMEOUT_S,
                check=False,
            )
            click.echo(proc.stdout.decode("utf-8", "replace"))
        except (OSError, subprocess.TimeoutExpired) as exc:
            click.secho(f"could not re-run for the failure details: {exc}", fg="red", err=True)

    # -- JUnit files ---------------------------------------------------------------------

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
