"""scripts/summarize_tests.py and scripts/junit_unittest.py cannot be fooled: suite-level errors, skips,
missing, short and unlisted result files. Run by pf_add_python_test() (catkin run_tests)."""
import io
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest
import xml.etree.ElementTree as ET

SCRIPTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "scripts")
SUMMARIZE = os.path.join(SCRIPTS, "summarize_tests.py")
JUNIT = os.path.join(SCRIPTS, "junit_unittest.py")

PASSING_GTEST = """<?xml version="1.0"?>
<testsuites tests="2" failures="0" errors="0"><testsuite name="A" tests="2" failures="0" errors="0">
<testcase name="one" classname="A"/><testcase name="two" classname="A"/></testsuite></testsuites>"""
SKIPPING_GTEST = """<?xml version="1.0"?>
<testsuites tests="2"><testsuite name="B" tests="2" failures="0" errors="0">
<testcase name="runs" classname="B"/>
<testcase name="needs_data" classname="B" result="skipped"><skipped message="no data"/></testcase>
</testsuite></testsuites>"""
# What rosunit writes when setUpClass raises: an error on the suite, no test case.
SETUPCLASS_ERROR = """<?xml version="1.0"?>
<testsuite errors="1" failures="0" name="unittest.suite.TestSuite" tests="0" time="0.1"></testsuite>"""


def summarize(files, floor=None):
    """(exit code, output) of summarize_tests.py over a results dir holding files {name: xml}."""
    with tempfile.TemporaryDirectory() as d:
        for name, text in files.items():
            with open(os.path.join(d, name), "w") as f:
                f.write(text)
        args = [sys.executable, SUMMARIZE, d]
        if floor is not None:
            floor_path = os.path.join(d, "floor.txt")
            with open(floor_path, "w") as f:
                f.write(floor)
            args += ["--floor", floor_path]
        proc = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
        return proc.returncode, proc.stdout


class SummarizeTests(unittest.TestCase):
    def test_passing_files_pass(self):
        code, out = summarize({"gtest-a.xml": PASSING_GTEST}, "gtest-a.xml 2\n")
        self.assertEqual(code, 0, out)
        self.assertIn("2 passed, 0 failed, 0 skipped", out)

    def test_suite_level_error_without_test_case_fails(self):
        code, out = summarize({"gtest-a.xml": PASSING_GTEST, "rosunit-x.xml": SETUPCLASS_ERROR})
        self.assertEqual(code, 1, out)
        self.assertIn("2 passed, 1 failed", out)
        self.assertIn("outside any test case", out)

    def test_skips_are_counted_not_passed(self):
        code, out = summarize({"gtest-b.xml": SKIPPING_GTEST})
        self.assertEqual(code, 0, out)
        self.assertIn("1 passed, 0 failed, 1 skipped", out)
        self.assertIn("SKIPPED gtest-b.xml: B.needs_data", out)

    def test_missing_result_file_fails_naming_it(self):
        code, out = summarize({"gtest-a.xml": PASSING_GTEST}, "gtest-a.xml 2\ngtest-test_gone.xml 5\n")
        self.assertEqual(code, 1, out)
        self.assertIn("MISSING gtest-test_gone.xml", out)

    def test_fewer_cases_than_the_floor_fails(self):
        code, out = summarize({"gtest-a.xml": PASSING_GTEST}, "gtest-a.xml 3\n")
        self.assertEqual(code, 1, out)
        self.assertIn("TOO FEW gtest-a.xml: 2 test cases, floor 3", out)

    def test_unlisted_result_file_fails(self):
        code, out = summarize({"gtest-a.xml": PASSING_GTEST, "gtest-new.xml": PASSING_GTEST}, "gtest-a.xml 2\n")
        self.assertEqual(code, 1, out)
        self.assertIn("UNLISTED gtest-new.xml", out)

    def test_no_results_at_all_fails(self):
        code, out = summarize({})
        self.assertEqual(code, 1, out)


class JunitRunnerTests(unittest.TestCase):
    def run_module(self, source):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "sample_test.py")
            with open(path, "w") as f:
                f.write(textwrap.dedent(source))
            result = os.path.join(d, "out.xml")
            proc = subprocess.run([sys.executable, JUNIT, path, result], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, universal_newlines=True)
            return proc.returncode, ET.parse(result).getroot(), proc.stdout

    def test_setupclass_error_is_a_failing_test_case(self):
        code, root, out = self.run_module("""
            import unittest
            class T(unittest.TestCase):
                @classmethod
                def setUpClass(cls):
                    raise RuntimeError("the stack did not start")
                def test_a(self):
                    pass
            """)
        self.assertEqual(code, 1, out)
        errors = [c for c in root.iter("testcase") if c.find("error") is not None]
        self.assertEqual(len(errors), 1)
        self.assertIn("the stack did not start", errors[0].find("error").text)

    def test_skip_is_written_as_skipped(self):
        code, root, out = self.run_module("""
            import unittest
            class T(unittest.TestCase):
                def test_runs(self):
                    self.assertTrue(True)
                def test_skips(self):
                    self.skipTest("needs ~other_drone")
            """)
        self.assertEqual(code, 0, out)
        kinds = {c.get("name"): ("skipped" if c.find("skipped") is not None else "pass")
                 for c in root.iter("testcase")}
        self.assertEqual(kinds, {"test_runs": "pass", "test_skips": "skipped"})

    def test_failure_fails(self):
        code, root, out = self.run_module("""
            import unittest
            class T(unittest.TestCase):
                def test_fails(self):
                    self.assertEqual(1, 2)
            """)
        self.assertEqual(code, 1, out)
        self.assertEqual(len([c for c in root.iter("testcase") if c.find("failure") is not None]), 1)


if __name__ == "__main__":
    unittest.main()
