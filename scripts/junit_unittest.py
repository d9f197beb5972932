"""Runs a Python rostest node's unittest.TestCase and writes its JUnit file, like rostest.rosrun, but
truthfully: rosunit's writer records a skipTest as a pass and a failing setUpClass as a suite-level
error with no test case. Here a skip is a <testcase> with <skipped/>, and an error outside any test
(setUpClass, tearDownClass, module fixtures) is a <testcase> of its own with <error/>, so that
scripts/summarize_tests.py counts both.

    import junit_unittest
    junit_unittest.rosrun("pf_tracker", "exp1_static", ExperimentTest, sys.argv)

Also the runner of the plain Python tests (pf_add_python_test() in CMakeLists.txt):
    junit_unittest.py <test file.py> <result.xml>
"""
import sys
import time
import traceback
import unittest
import xml.etree.ElementTree as ET

XML_OUTPUT_FLAG = "--gtest_output=xml:"


class JUnitResult(unittest.TestResult):
    """Collects (classname, name, seconds, kind, text) per test; kind is pass/failure/error/skipped."""

    def __init__(self):
        super().__init__()
        self.cases = []
        self._started = {}

    def startTest(self, test):
        super().startTest(test)
        self._started[test.id()] = time.time()

    def _record(self, test, kind, text=""):
        started = self._started.pop(test.id(), None)
        seconds = time.time() - started if started is not None else 0.0
        if isinstance(test, unittest.TestCase):
            classname, _, name = test.id().rpartition(".")
        else:  # an error outside any test: "setUpClass (module.Class)"
            classname, name = "fixture", str(test)
        self.cases.append((classname, name, seconds, kind, text))

    def addSuccess(self, test):
        super().addSuccess(test)
        self._record(test, "pass")

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self._record(test, "failure", "".join(traceback.format_exception(*err)))

    def addError(self, test, err):
        # setUpClass errors arrive here with a _ErrorHolder (no startTest): still one test case.
        super().addError(test, err)
        self._record(test, "error", "".join(traceback.format_exception(*err)))

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self._record(test, "skipped", reason)


def write_junit(path, suite_name, result, seconds):
    failures = sum(1 for c in result.cases if c[3] == "failure")
    errors = sum(1 for c in result.cases if c[3] == "error")
    skipped = sum(1 for c in result.cases if c[3] == "skipped")
    root = ET.Element("testsuite", name=suite_name, tests=str(len(result.cases)), failures=str(failures),
                      errors=str(errors), skipped=str(skipped), time="%.3f" % seconds)
    for classname, name, case_seconds, kind, text in result.cases:
        case = ET.SubElement(root, "testcase", classname=classname, name=name, time="%.4f" % case_seconds)
        if kind != "pass":
            child = ET.SubElement(case, kind, message=text.strip().splitlines()[-1][:200] if text else kind)
            child.text = text
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def run_suite(suite, result_file, suite_name):
    result = JUnitResult()
    started = time.time()
    suite.run(result)
    if result_file:
        write_junit(result_file, suite_name, result, time.time() - started)
    for classname, name, _, kind, text in result.cases:
        print("[%s] %s.%s%s" % (kind.upper(), classname, name, (": " + text) if kind != "pass" else ""))
    return result


def rosrun(package, test_name, test_case, argv):
    """Runs every test of test_case, writes the JUnit file rostest asked for, exits 1 on any failure."""
    result_file = None
    for arg in argv:
        if arg.startswith(XML_OUTPUT_FLAG):
            result_file = arg[len(XML_OUTPUT_FLAG):]
    suite = unittest.TestLoader().loadTestsFromTestCase(test_case)
    result = run_suite(suite, result_file, "%s.%s" % (package, test_name))
    try:
        import rospy
        rospy.signal_shutdown("test complete")
    except ImportError:
        pass
    sys.exit(0 if result.wasSuccessful() else 1)


def main(argv):
    if len(argv) != 2:
        print("usage: junit_unittest.py <test file.py> <result.xml>", file=sys.stderr)
        return 2
    import importlib.util
    import os
    path, result_file = argv
    sys.path.insert(0, os.path.dirname(os.path.abspath(path)))
    spec = importlib.util.spec_from_file_location(os.path.splitext(os.path.basename(path))[0], path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    suite = unittest.TestLoader().loadTestsFromModule(module)
    if suite.countTestCases() == 0:
        print("junit_unittest: %s has no test cases" % path, file=sys.stderr)
        return 1
    os.makedirs(os.path.dirname(os.path.abspath(result_file)), exist_ok=True)
    result = run_suite(suite, result_file, spec.name)
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
