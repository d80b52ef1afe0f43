#!/usr/bin/python3
"""Unit test of the test command's own tally (src/scripts/count_results.py, tests/count_results.test): its last
line and exit status must say a run failed whenever any result file says so."""
import os
import subprocess
import tempfile
import unittest

import roslib.packages

COUNT_RESULTS = os.path.join(roslib.packages.get_pkg_dir("xystage_bringup"), "..", "scripts", "count_results.py")

PASSED_CASE = '<testcase classname="t.T" name="test_{}" time="0.1" />'
FAILED_CASE = '<testcase classname="t.T" name="test_{}" time="0.1"><failure message="boom">x</failure></testcase>'


def suite(cases, failures=0, errors=0):
    return (f'<?xml version="1.0" encoding="utf-8"?>\n<testsuite errors="{errors}" failures="{failures}" '
            f'name="s" tests="{len(cases)}">{"".join(cases)}</testsuite>')


def tally(files):
    """Exit status and last stdout line of count_results.py over `files` ({name: xml text})."""
    with tempfile.TemporaryDirectory() as directory:
        os.makedirs(os.path.join(directory, "pkg"))
        for name, text in files.items():
            with open(os.path.join(directory, "pkg", name), "w") as f:
                f.write(text)
        done = subprocess.run(["/usr/bin/python3", COUNT_RESULTS, directory], capture_output=True, text=True)
    return done.returncode, done.stdout.strip().splitlines()[-1], done.stdout


class CountResultsTest(unittest.TestCase):
    def test_passing_cases_are_counted_and_exit_zero(self):
        status, last, _ = tally({"a.xml": suite([PASSED_CASE.format(1), PASSED_CASE.format(2)])})
        self.assertEqual((status, last), (0, "2 passed, 0 failed"))

    def test_a_failed_case_is_named_and_exits_one(self):
        status, last, out = tally({"a.xml": suite([PASSED_CASE.format(1), FAILED_CASE.format(2)], failures=1)})
        self.assertEqual((status, last), (1, "1 passed, 1 failed"))
        self.assertIn("FAILED: pkg/a.xml: t.T.test_2", out)

    def test_a_failure_the_suite_counts_but_no_case_carries_fails_the_run(self):
        # rosunit's writer after a failed subTest: failures="1", every testcase element without a failure
        status, last, out = tally({"a.xml": suite([PASSED_CASE.format(1), PASSED_CASE.format(2)], failures=1)})
        self.assertEqual((status, last), (1, "1 passed, 1 failed"))
        self.assertIn("1 failure(s) the suite counts but no test case carries", out)

    def test_an_unreadable_file_and_an_empty_run_fail(self):
        self.assertEqual(tally({"a.xml": "<testsuite"})[0], 1)
        self.assertEqual(tally({"a.xml": suite([])})[:2], (1, "0 passed, 0 failed"))


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "count_results", CountResultsTest)
