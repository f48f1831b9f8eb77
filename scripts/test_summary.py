#!/usr/bin/env python3
"""Sums the JUnit XML results of `catkin run_tests` and prints 'N passed, N failed'.

Exits 1 when any test failed or errored, when a test binary crashed or timed out without writing
results, or when no test ran at all.
"""
import argparse
import os
import sys
import xml.etree.ElementTree as ET


def suites(root):
    """The leaf <testsuite> elements of a JUnit file (rostest nests gtest's)."""
    if root.tag == "testsuites":
        for child in root:
            yield from suites(child)
    elif root.tag == "testsuite":
        nested = [c for c in root if c.tag == "testsuite"]
        if nested:
            for child in nested:
                yield from suites(child)
        else:
            yield root


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("results", help="test_results folder of the package")
    parser.add_argument("--log", help="run_tests log to show on failure")
    parser.add_argument("--expected", type=int, default=0,
                        help="number of registered gtest and rostest targets: fewer result files is a failure")
    args = parser.parse_args()

    passed = failed = skipped = 0
    failures = []
    files = []
    for dirpath, _, names in os.walk(args.results):
        files += [os.path.join(dirpath, n) for n in sorted(names) if n.endswith(".xml")]
    for path in sorted(files):
        name = os.path.basename(path)
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as e:
            failures.append(f"{name}: unreadable result file ({e})")
            failed += 1
            continue
        for suite in suites(root):
            for case in suite.iter("testcase"):
                label = f"{name}: {case.get('classname', '')}.{case.get('name', '')}"
                if case.find("failure") is not None or case.find("error") is not None:
                    failed += 1
                    node = case.find("failure") if case.find("failure") is not None else case.find("error")
                    failures.append(f"{label}\n    {(node.get('message') or node.text or '').strip()[:2000]}")
                elif case.find("skipped") is not None or case.get("status") == "notrun":
                    skipped += 1
                else:
                    passed += 1

    runs = [f for f in files if os.path.basename(f).startswith(("gtest-", "rostest-"))]
    if len(runs) < args.expected:
        failed += 1
        failures.append(f"{args.expected} test targets are registered but only {len(runs)} wrote results "
                        "(a test that did not build or crashed before writing them)")
    for f in failures:
        print("FAILED:", f)
    if failed and args.log and os.path.exists(args.log):
        print(f"(full output of the run: {args.log})")
    line = f"{passed} passed, {failed} failed"
    if skipped:
        line += f", {skipped} skipped"
    print(line)
    if failed or passed == 0:
        if passed == 0 and not failed:
            print("no test ran", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
