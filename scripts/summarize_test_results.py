#!/usr/bin/env python3
"""Counts the JUnit XML results under a folder and prints one line per suite plus 'N passed, N failed'.

Exits 1 when a test failed or errored, or when no test ran at all (a run of nothing is not a pass)."""
import pathlib
import sys
import xml.etree.ElementTree as ET


def main(folder):
    passed = failed = skipped = 0
    rows = []
    for path in sorted(pathlib.Path(folder).rglob("*.xml")):
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as e:
            rows.append(f"  {path.name}: unreadable ({e})")
            failed += 1
            continue
        suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
        for s in suites:
            for case in s.iter("testcase"):
                if case.find("failure") is not None or case.find("error") is not None:
                    failed += 1
                    rows.append(f"  FAIL {path.name}: {case.get('classname')}.{case.get('name')}")
                elif case.find("skipped") is not None:
                    skipped += 1
                else:
                    passed += 1
    print("\n".join(rows) if rows else "  (no failures)")
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/test_results"))
