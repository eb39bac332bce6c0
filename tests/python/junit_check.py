"""Reads a JUnit XML file with Python's XML parser and checks that its counts agree
with its elements; prints the totals and every failed or erroring test case."""
import sys
import xml.etree.ElementTree as ET

root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
suites = root.findall("testsuite")
totals = {"tests": 0, "failures": 0, "errors": 0}
lines = []
for suite in suites:
    cases = suite.findall("testcase")
    failures = [c for c in cases if c.find("failure") is not None]
    errors = [c for c in cases if c.find("error") is not None]
    assert int(suite.get("tests")) == len(cases), suite.get("name")
    assert int(suite.get("failures")) == len(failures), suite.get("name")
    assert int(suite.get("errors")) == len(errors), suite.get("name")
    # No wall times: the XML is the same from one machine and from merged shards.
    assert suite.get("time") is None, suite.get("name")
    for c in failures:
        lines.append(f"failed: {suite.get('name')}: {c.get('name')}")
    for c in errors:
        lines.append(f"error: {suite.get('name')}: {c.get('name')}: {c.find('error').get('message')}")
    totals["tests"] += len(cases)
    totals["failures"] += len(failures)
    totals["errors"] += len(errors)
for key, value in totals.items():
    assert int(root.get(key)) == value, (key, root.get(key), value)
print(f"suites={len(suites)} tests={totals['tests']} failures={totals['failures']} errors={totals['errors']}")
for line in lines:
    print(line)
