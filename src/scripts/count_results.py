#!/usr/bin/python3
"""Read catkin's JUnit XML results (build/test_results) with a real XML parser and report them.

Prints, in this order: the reliability suite's per-class tallies and each reliability case that failed
(the "[reliability] ..." lines a rostest keeps in its result file's system-out), every failed test case,
and as the very last line 'N passed, N failed'. Exits 1 when any case failed or errored, or when no case
ran at all.

A suite whose own failures/errors attributes count more than its failed test cases (rosunit's XML writer does
that for a failed unittest subTest: it counts it, drops its message and lists the test as passed) adds the
difference to the failures, as an unnamed case of that file."""
import pathlib
import re
import sys
import xml.etree.ElementTree as ElementTree

TALLY = re.compile(r"\[reliability\] [a-z -]+: [0-9]+ cases tried.*")
FAILED_CASE = re.compile(r"\[reliability\] [a-z -]+: FAIL .*")


def reliability_lines(root):
    """The tally and FAIL lines of every text in the result file (system-out, failure messages, ...)."""
    tallies, failures = set(), set()
    for element in root.iter():
        for text in (element.text, element.get("message")):
            for line in (text or "").splitlines():
                line = line.strip()
                if TALLY.fullmatch(line):
                    tallies.add(line)
                elif FAILED_CASE.fullmatch(line):
                    failures.add(line)
    return tallies, failures


def declared_failures(suite) -> int:
    """The suite's failures + errors attributes (0 where absent or unreadable)."""
    total = 0
    for name in ("failures", "errors"):
        try:
            total += int(suite.get(name, "0"))
        except ValueError:
            pass
    return total


def main(results_dir: str) -> int:
    passed = failed = skipped = 0
    tallies, reliability_failures, failed_cases = set(), set(), []
    for path in sorted(pathlib.Path(results_dir).rglob("*.xml")):
        try:
            root = ElementTree.parse(path).getroot()
        except ElementTree.ParseError as error:
            failed_cases.append(f"unreadable result file {path}: {error}")
            failed += 1
            continue
        t, f = reliability_lines(root)
        tallies |= t
        reliability_failures |= f
        for suite in ([root] if root.tag == "testsuite" else []) + root.findall("testsuite"):
            suite_failed = 0
            for case in suite.iter("testcase"):
                if case.find("failure") is not None or case.find("error") is not None:
                    suite_failed += 1
                    failed_cases.append(
                        f"FAILED: {path.parent.name}/{path.name}: {case.get('classname')}.{case.get('name')}")
                elif case.find("skipped") is not None or case.get("status") == "notrun":
                    skipped += 1
                else:
                    passed += 1
            unattached = declared_failures(suite) - suite_failed
            if unattached > 0:
                failed_cases.append(f"FAILED: {path.parent.name}/{path.name}: {unattached} failure(s) the suite "
                                    "counts but no test case carries (a failed subTest?)")
                passed -= min(unattached, passed)   # such a test is listed as passed; it did not pass
            failed += suite_failed + max(unattached, 0)
    for line in sorted(tallies) + sorted(reliability_failures):
        print(line, file=sys.stderr)
    for line in failed_cases:
        print(line)
    line = f"{passed} passed, {failed} failed"
    if skipped:
        line += f", {skipped} skipped"
    sys.stderr.flush()
    print(line)
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/test_results"))
