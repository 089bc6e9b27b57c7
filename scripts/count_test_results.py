#!/usr/bin/env python3
"""Counts gtest/rostest results (JUnit XML) under a directory and prints the closing line.

Every test case counts once: a failure, an error, or a missing result (catkin writes a
failing XML when a test binary crashed before writing its own) counts as failed.
Exit status: 0 when something ran and nothing failed, 1 otherwise.
"""
import os
import sys
import xml.etree.ElementTree as ElementTree


def excerpt(problem, limit=600):
    """The first lines of a failure's message: CI shows only the summary, so say why."""
    text = problem.text if (problem.text or "").strip() else (problem.get("message") or "")
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    joined = " | ".join(lines)
    if not joined:
        return ""
    return "\n    " + (joined[:limit] + " ..." if len(joined) > limit else joined)


def count(directory):
    passed, failed, skipped, failures = 0, 0, 0, []
    for root, _, files in os.walk(directory):
        for name in sorted(files):
            if not name.endswith(".xml"):
                continue
            # rostest writes the test node's own cases (rosunit-*.xml) and a run-level case
            # per <test> (rostest-*.xml) that passes whenever the node ran, even if its cases
            # failed: the run-level case counts only when it fails (no result, time limit).
            run_level = name.startswith("rostest-")
            path = os.path.join(root, name)
            try:
                tree = ElementTree.parse(path)
            except ElementTree.ParseError as error:
                failed += 1
                failures.append("%s: unreadable result (%s)" % (name, error))
                continue
            cases = list(tree.getroot().iter("testcase"))
            if not cases and not run_level:
                # A suite with no case is a binary that ran nothing: that is a failure.
                failed += 1
                failures.append("%s: no test case" % name)
                continue
            for case in cases:
                label = "%s.%s" % (case.get("classname", "?"), case.get("name", "?"))
                problem = case.find("failure")
                if problem is None:
                    problem = case.find("error")
                if problem is not None:
                    failed += 1
                    failures.append("%s (%s)%s" % (label, name, excerpt(problem)))
                elif run_level:
                    continue
                elif case.find("skipped") is not None or case.get("status") == "notrun":
                    skipped += 1
                else:
                    passed += 1
    return passed, failed, skipped, failures


def main():
    directory = sys.argv[1] if len(sys.argv) > 1 else "build/test_results"
    passed, failed, skipped, failures = count(directory)
    for failure in failures:
        print("FAILED: " + failure)
    line = "%d passed, %d failed" % (passed, failed)
    if skipped:
        line += ", %d skipped" % skipped
    print(line)
    return 0 if passed > 0 and failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
