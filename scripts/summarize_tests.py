#!/usr/bin/env python3
"""Counts the test cases in catkin's JUnit result files; prints `N passed, N failed, N skipped`.

    summarize_tests.py <results dir> [--floor test/expected_tests.txt]

Fails (exit 1) when
- a test case failed or errored;
- a suite reports more errors or failures than its test cases show (a Python setUpClass that raises
  writes errors="1" on the suite and no test case at all);
- a result file cannot be parsed;
- a result file listed in the floor file is missing, or holds fewer test cases than its floor (a gtest
  binary dropped from CMake, a rostest that never ran), or a result file is not listed there;
- there is no result at all.
Skipped cases (gtest GTEST_SKIP, Python skipTest through scripts/junit_unittest.py) are counted apart
and named; they count towards the floor, because the data tests skip where ../shared/data is absent.
"""
import argparse
import glob
import os
import sys
import xml.etree.ElementTree as ET


def read_floor(path):
    """{result file name: minimum number of test cases} from lines `name count` (# comments)."""
    floor = {}
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2 or not parts[1].isdigit():
                raise ValueError("%s:%d: expected `<result file> <minimum count>`, got %r" % (path, number, line))
            floor[parts[0]] = int(parts[1])
    return floor


def suites_of(root):
    """Every testsuite element, the root included when it is one."""
    return [root] if root.tag == "testsuite" and root.find("testsuite") is None else list(root.iter("testsuite"))


def failure_excerpt(element, max_lines=12):
    """The failure's message and text, indented and cut to its last lines (CI shows only the log's tail,
    so the summary must say why a case failed, not just which)."""
    text = "\n".join(t for t in (element.get("message", ""), element.text or "") if t.strip())
    lines = [l for l in text.splitlines() if l.strip()]
    if not lines:
        return ""
    if len(lines) > max_lines:
        lines = ["..."] + lines[-max_lines:]
    return "\n" + "\n".join("    | " + l[:300] for l in lines)


def count_file(path):
    """(cases, passed, failed names, skipped names) of one result file."""
    root = ET.parse(path).getroot()
    base = os.path.basename(path)
    passed, failed, skipped, cases = 0, [], [], 0
    for suite in suites_of(root):
        bad_here = 0
        for case in suite.findall("testcase"):
            cases += 1
            name = "%s: %s.%s" % (base, case.get("classname", "?"), case.get("name", "?"))
            bad = case.find("failure") if case.find("failure") is not None else case.find("error")
            if bad is not None:
                failed.append(name + failure_excerpt(bad))
                bad_here += 1
            elif case.find("skipped") is not None or case.get("result") == "skipped":
                skipped.append(name)
            else:
                passed += 1
        declared = sum(int(suite.get(k, "0") or 0) for k in ("errors", "failures"))
        if declared > bad_here:
            failed.append("%s: suite %s declares %d error(s)/failure(s) outside any test case"
                          % (base, suite.get("name", "?"), declared - bad_here))
    return cases, passed, failed, skipped


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("results_dir")
    parser.add_argument("--floor", help="file of `<result file> <minimum test cases>` lines")
    args = parser.parse_args(argv)

    files = sorted(glob.glob(os.path.join(args.results_dir, "**", "*.xml"), recursive=True))
    passed, failed, skipped = 0, [], []
    cases_per_file = {}
    for path in files:
        try:
            cases, p, f, s = count_file(path)
        except ET.ParseError as err:
            failed.append("%s: unreadable result file (%s)" % (os.path.basename(path), err))
            continue
        cases_per_file[os.path.basename(path)] = cases
        passed += p
        failed += f
        skipped += s

    problems = []
    if args.floor:
        floor = read_floor(args.floor)
        for name, minimum in sorted(floor.items()):
            if name not in cases_per_file:
                problems.append("MISSING %s: no result file (expected >= %d test cases; was its test "
                                "removed from CMake or did it not run?)" % (name, minimum))
            elif cases_per_file[name] < minimum:
                problems.append("TOO FEW %s: %d test cases, floor %d (%s)" %
                                (name, cases_per_file[name], minimum, args.floor))
        for name in sorted(set(cases_per_file) - set(floor)):
            problems.append("UNLISTED %s: %d test cases; add it to %s" % (name, cases_per_file[name], args.floor))

    for s in skipped:
        print("SKIPPED " + s)
    for f in failed:
        print("FAILED " + f)
    for p in problems:
        print(p)
    print("%d passed, %d failed, %d skipped" % (passed, len(failed), len(skipped)))
    if passed + len(failed) + len(skipped) == 0:
        print("no test results found in %s" % args.results_dir, file=sys.stderr)
        return 1
    return 1 if failed or problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
