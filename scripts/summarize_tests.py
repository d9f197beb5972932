#!/usr/bin/env python3
"""Count test cases in catkin's JUnit result files; print `N passed, N failed`.

Exits non-zero when any test failed or errored, or when no test result was found at all
(a build that silently registered no tests must not look green)."""
import glob
import os
import sys
import xml.etree.ElementTree as ET


def main(results_dir):
    files = sorted(glob.glob(os.path.join(results_dir, "**", "*.xml"), recursive=True))
    passed, failed, failures = 0, 0, []
    for path in files:
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as err:
            failed += 1
            failures.append("%s: unreadable result file (%s)" % (os.path.basename(path), err))
            continue
        for case in root.iter("testcase"):
            name = "%s.%s" % (case.get("classname", "?"), case.get("name", "?"))
            if case.find("skipped") is not None:
                continue
            bad = case.find("failure") is not None or case.find("error") is not None
            if bad:
                failed += 1
                failures.append("%s: %s" % (os.path.basename(path), name))
            else:
                passed += 1
    for f in failures:
        print("FAILED " + f)
    print("%d passed, %d failed" % (passed, failed))
    if passed + failed == 0:
        print("no test results found in %s" % results_dir, file=sys.stderr)
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
