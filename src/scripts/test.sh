#!/usr/bin/env bash
# The test command: install, build, run every unit test (GoogleTest) and system test (rostest).
# Exits non-zero when any test fails; ends with ctest's summary and a plain "N passed, N failed" line.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_dependencies
build_workspace
build_workspace tests
source_workspace

log "catkin_lint (errors fail the test command; warnings and notices are printed)"
lint_status=0
catkin_lint -W1 --ignore missing_directory "${XYSTAGE_ROOT}" > "${XYSTAGE_BUILD}/catkin_lint.txt" 2>&1 || lint_status=$?
grep -v rosdep "${XYSTAGE_BUILD}/catkin_lint.txt" >&2 || true
if [ "${lint_status}" -ne 0 ]; then log "catkin_lint reported errors"; exit 1; fi

cd "${XYSTAGE_BUILD}"
rm -rf "${XYSTAGE_BUILD}/test_results"
ctest_status=0
# Each catkin test (gtest or rostest) is a ctest test; rostest starts its own roscore.
ctest --output-on-failure "$@" || ctest_status=$?

log "per-test results (catkin_test_results):"
results_status=0
catkin_test_results --verbose "${XYSTAGE_BUILD}/test_results" > "${XYSTAGE_BUILD}/test_results_summary.txt" 2>&1 || results_status=$?
grep -v '^$' "${XYSTAGE_BUILD}/test_results_summary.txt" | tail -n 40 >&2 || true
# The reliability suite's per-class tallies, each reliability case and test case that failed, and the last
# line "N passed, N failed": read from the JUnit XML with python's xml.etree (count_results.py).
/usr/bin/python3 "${XYSTAGE_ROOT}/src/scripts/count_results.py" "${XYSTAGE_BUILD}/test_results" || results_status=1

if [ "${ctest_status}" -ne 0 ] || [ "${results_status}" -ne 0 ]; then
  exit 1
fi
