"""Sum every JUnit XML file in a folder into one closing line: 'tests: N passed, N failed, N skipped'."""
from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def count(path: Path) -> tuple[int, int, int]:
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    total = failed = skipped = 0
    for s in suites:
        total += int(s.get("tests", 0))
        failed += int(s.get("failures", 0)) + int(s.get("errors", 0))
        skipped += int(s.get("skipped", 0))
    return total - failed - skipped, failed, skipped


def main() -> int:
    folder = Path(sys.argv[1])
    passed = failed = skipped = 0
    files = sorted(folder.glob("*.xml"))
    for f in files:
        p, fl, sk = count(f)
        print(f"  {f.stem:12s} {p} passed, {fl} failed, {sk} skipped")
        passed, failed, skipped = passed + p, failed + fl, skipped + sk
    print(f"tests: {passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
