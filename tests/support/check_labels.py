#!/usr/bin/env python3
"""check_labels.py BUILD_DIR TEST LABEL: exit 0 when the discovered test TEST gets LABEL.

Reads what ctest reads (the *_tests.cmake lists gtest discovery writes and the
*_labels.cmake files of uvms_discover_tests) instead of running ctest, which would
overwrite Testing/Temporary/LastTest.log of the ctest run this check is part of."""
import pathlib
import re
import sys

build, test, label = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
lists = {}  # list variable -> test names
for f in build.rglob("*_tests.cmake"):
    for m in re.finditer(r"^set\(\s*(\w+)\s+([^)]*)\)", f.read_text(), re.M):
        lists.setdefault(m.group(1), []).extend(m.group(2).split())
labels = set()
for f in build.rglob("*_labels.cmake"):
    for m in re.finditer(r"set_tests_properties\(\$\{(\w+)\} PROPERTIES LABELS \"([^\"]*)\"\)", f.read_text()):
        if test in lists.get(m.group(1), []):
            labels.update(m.group(2).split(";"))
if label not in labels:
    print(f"{test}: labels {sorted(labels) or 'none'}, not {label!r}")
    sys.exit(1)
print(f"{test}: labels {sorted(labels)}")
