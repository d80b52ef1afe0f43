#!/usr/bin/python3
"""Count test cases in catkin's JUnit XML results and print 'N passed, N failed' as the last line.

Exits 1 when any case failed or errored, or when no case ran at all."""
import pathlib
import sys
import xml.etree.ElementTree as ElementTree


def main(results_dir: str) -> int:
    passed = failed = skipped = 0
    for path in sorted(pathlib.Path(results_dir).rglob("*.xml")):
        try:
            root = ElementTree.parse(path).getroot()
        except ElementTree.ParseError as error:
            print(f"unreadable result file {path}: {error}", file=sys.stderr)
            failed += 1
            continue
        for case in root.iter("testcase"):
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                print(f"FAILED: {path.parent.name}/{path.name}: {case.get('classname')}.{case.get('name')}")
            elif case.find("skipped") is not None or case.get("status") == "notrun":
                skipped += 1
            else:
                passed += 1
    line = f"{passed} passed, {failed} failed"
    if skipped:
        line += f", {skipped} skipped"
    print(line)
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/test_results"))
