#!/usr/bin/python3
"""The layer test's own rules on synthetic trees (a temporary folder per case): a clean tree passes and one
violation of each rule is caught, with its file and line. Standard library only.

Usage: test_check_layers.py [--junit FILE]   (FILE: JUnit XML of the cases, for catkin's test results)"""
import contextlib
import io
import pathlib
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ElementTree

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import check_layers  # noqa: E402

DOC = """# Architecture
| package | layer | kind | folders | may include |
| --- | --- | --- | --- | --- |
| pkg_top | nodes | program | `nodes/` | `ros`, `core` |
| pkg_top | ros | ros | `include/pkg_top/ros/`, `src/ros/` | `core` |
| pkg_top | bench | program | `bench/` | `core` |
| pkg_top | core | library | `include/pkg_top/`, `src/` | |
| pkg_low | core | library | `include/pkg_low/`, `src/` | |
"""

CMAKE = """project(pkg_top)
# a comment naming add_library(not_a_library src/nowhere.cpp)
set(CORE_SOURCES
  src/core.cpp
)
add_library(pkg_top_core ${CORE_SOURCES})
add_library(pkg_top_ros src/ros/wrapper.cpp)
add_executable(bench_top bench/bench.cpp)
"""

CLEAN = {
    "pkg_top/package.xml": "<package format=\"2\"><name>pkg_top</name></package>",
    "pkg_top/CMakeLists.txt": CMAKE,
    "pkg_top/include/pkg_top/core.h": '#pragma once\n#include "pkg_low/low.h"\n#include <vector>\n',
    "pkg_top/src/core.cpp": '#include "pkg_top/core.h"\n',
    "pkg_top/include/pkg_top/ros/wrapper.h": '#include <ros/node_handle.h>\n#include "pkg_top/core.h"\n',
    "pkg_top/src/ros/wrapper.cpp": '#include "pkg_top/ros/wrapper.h"\n#include <std_msgs/UInt64.h>\n',
    "pkg_top/nodes/top_node.cpp": '#include <ros/ros.h>\n#include "pkg_top/ros/wrapper.h"\nint main() {}\n',
    "pkg_top/bench/bench.cpp": '#include "pkg_top/core.h"\nint main(int, char**) { return 0; }\n',
    # tests are outside the layers: ROS, a main and an include of anything
    "pkg_top/test/test_core.cpp": '#include <ros/ros.h>\n#include "pkg_top/ros/wrapper.h"\nint main() {}\n',
    "src/pkg_low/package.xml": "<package format=\"2\"><name>pkg_low</name></package>",
    "src/pkg_low/CMakeLists.txt": "add_library(pkg_low src/low.cpp)\n",
    "src/pkg_low/include/pkg_low/low.h": "#pragma once\n",
    "src/pkg_low/src/low.cpp": '#include "pkg_low/low.h"\n',
}


class LayerRules(unittest.TestCase):
    def check(self, changes=None, doc=DOC, packages=None):
        """Given the clean tree with `changes` (path -> text, None deletes), when the test runs on it, then its
        violations as (rule, file, line)."""
        with tempfile.TemporaryDirectory() as directory:
            root = pathlib.Path(directory)
            files = dict(CLEAN, **(changes or {}))
            for relative, text in files.items():
                if text is not None:
                    (root / relative).parent.mkdir(parents=True, exist_ok=True)
                    (root / relative).write_text(text)
            (root / "docs").mkdir()
            (root / "docs" / "architecture.md").write_text(doc)
            args = ["--root", str(root)] + [a for p in (packages or []) for a in ("--package", p)]
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                status = check_layers.main(args)
            checker = check_layers.Checker(root, root / "docs" / "architecture.md")
            found = [(v[0], v[1], v[2]) for v in checker.run(packages or sorted(checker.packages))]
        self.assertEqual(status, 1 if found else 0, out.getvalue())
        return found

    def test_clean_tree_passes(self):
        self.assertEqual(self.check(), [])

    def test_core_including_its_ros_layer_runs_up_the_layers(self):
        found = self.check({"pkg_top/src/core.cpp": '#include "pkg_top/core.h"\n#include "pkg_top/ros/wrapper.h"\n'})
        self.assertEqual(found, [(1, "pkg_top/src/core.cpp", 2)])

    def test_lower_package_including_a_higher_one_runs_up_the_package_order(self):
        found = self.check({"src/pkg_low/src/low.cpp": '#include "pkg_low/low.h"\n\n#include <pkg_top/core.h>\n'})
        self.assertEqual(found, [(1, "src/pkg_low/src/low.cpp", 3)])

    def test_library_including_a_lower_packages_program_or_ros_is_refused(self):
        doc = DOC.replace("| pkg_low | core | library | `include/pkg_low/`, `src/` | |",
                          "| pkg_low | ros | ros | `include/pkg_low/ros/` | `core` |\n"
                          "| pkg_low | core | library | `include/pkg_low/`, `src/` | |")
        found = self.check({"src/pkg_low/include/pkg_low/ros/p.h": "#include <ros/time.h>\n",
                            "pkg_top/src/core.cpp": '#include "pkg_top/core.h"\n#include "pkg_low/ros/p.h"\n'}, doc)
        self.assertEqual(found, [(1, "pkg_top/src/core.cpp", 2)])

    def test_ros_header_in_the_core_is_caught(self):
        found = self.check({"pkg_top/include/pkg_top/core.h": '#pragma once\n#include <xystage_msgs/Sample.h>\n'})
        self.assertEqual(found, [(2, "pkg_top/include/pkg_top/core.h", 2)])

    def test_generated_config_header_is_a_ros_header(self):
        found = self.check({"pkg_top/src/core.cpp": '#include "pkg_top/core.h"\n#include <pkg_top/GainsConfig.h>\n'})
        self.assertEqual(found, [(2, "pkg_top/src/core.cpp", 2)])

    def test_node_entry_point_may_include_ros_anywhere(self):
        self.assertEqual(self.check({"pkg_top/src/extra_node.cpp": "#include <ros/ros.h>\nint main() {}\n"}), [])

    def test_library_source_in_a_program_folder_is_caught(self):
        found = self.check({"pkg_top/CMakeLists.txt": CMAKE.replace("  src/core.cpp\n",
                                                                    "  src/core.cpp\n  bench/bench.cpp\n")})
        self.assertEqual(found, [(3, "pkg_top/CMakeLists.txt", 5)])

    def test_library_spread_over_two_layers_is_caught(self):
        cmake = CMAKE.replace("add_library(pkg_top_ros src/ros/wrapper.cpp)",
                              "add_library(pkg_top_ros src/ros/wrapper.cpp\n  src/core.cpp)")
        self.assertEqual(self.check({"pkg_top/CMakeLists.txt": cmake}), [(3, "pkg_top/CMakeLists.txt", 7)])

    def test_file_in_no_layer_is_caught(self):
        found = self.check({"pkg_top/src/misc/helper.cpp": '#include "pkg_top/core.h"\n'})
        self.assertEqual(found, [(3, "pkg_top/src/misc/helper.cpp", 1)])

    def test_main_in_a_library_folder_is_caught(self):
        found = self.check({"pkg_top/src/core.cpp": '#include "pkg_top/core.h"\n\nint main(int argc, char** argv) {}\n'})
        self.assertEqual(found, [(4, "pkg_top/src/core.cpp", 3)])

    def test_table_naming_a_layer_above_is_refused(self):
        doc = DOC.replace("| pkg_top | core | library | `include/pkg_top/`, `src/` | |",
                          "| pkg_top | core | library | `include/pkg_top/`, `src/` | `ros` |")
        found = self.check(doc=doc)
        self.assertEqual(found, [("table", "docs/architecture.md", 7)])

    def test_one_package_is_checked_alone(self):
        changes = {"src/pkg_low/src/low.cpp": '#include <pkg_top/core.h>\n'}
        self.assertEqual(self.check(changes, packages=["pkg_top"]), [])
        self.assertEqual(self.check(changes, packages=["pkg_low"]), [(1, "src/pkg_low/src/low.cpp", 1)])


def write_junit(path, result, count):
    suite = ElementTree.Element("testsuite", name="layer_rules", tests=str(count),
                                failures=str(len(result.failures)), errors=str(len(result.errors)))
    bad = {test.id(): (kind, text) for kind, pairs in (("failure", result.failures), ("error", result.errors))
           for test, text in pairs}
    for test in result.ran:
        case = ElementTree.SubElement(suite, "testcase", classname="layer_rules", name=test.id().split(".")[-1])
        if test.id() in bad:
            kind, text = bad[test.id()]
            ElementTree.SubElement(case, kind, message=text.splitlines()[-1]).text = text
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    ElementTree.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


class RecordingResult(unittest.TextTestResult):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.ran = []

    def startTest(self, test):
        super().startTest(test)
        self.ran.append(test)


def main():
    junit = None
    if len(sys.argv) == 3 and sys.argv[1] == "--junit":
        junit = sys.argv[2]
    elif len(sys.argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    suite = unittest.defaultTestLoader.loadTestsFromTestCase(LayerRules)
    result = unittest.TextTestRunner(verbosity=2, resultclass=RecordingResult).run(suite)
    if junit:
        write_junit(junit, result, suite.countTestCases())
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
