#!/usr/bin/env python3
"""Checks that keep the tracked text a reference of the product as it is.

  narration  no line narrates who did what when (work sessions, people, task notes, private
             build folders, this machine's paths)
  docs       docs/ totals at most 80 KB; every doc opens with a title and two lines of purpose
  links      every relative link in README.md and docs/ points at a file that exists

Usage: tools/check_docs.py [--root DIR] CHECK [CHECK...]   (exit 1 naming each problem)
"""
import argparse
import os
import re
import subprocess
import sys

# Each pattern names one way a line narrates history instead of describing the product.
NARRATION = [
    (r"\bsessions? [0-9]+\b", "a numbered work session"),
    (r"\b(work )?periods? [0-9]+-[0-9]+\b", "numbered work periods"),
    (r"\bengineer [A-Z]\b", "a person"),
    # One letter in brackets: the same match, but a pattern's own line is not one.
    (r"\b(the|this|our|your) brie[f]\b|\bbrie[f]s\b|\bbrie[f]'s\b", "a brief"),
    (r"\bthe lea[d]'s\b|\blead enginee[r]\b", "a person"),
    (r"\bhelper-?[0-9]+\b", "a person"),
    (r"\bphase-[0-9]+\b", "a work phase"),
    (r"\bbuild-h[0-9]+\b", "a private build folder"),
    (r"\(ci[0-9]+\)", "a numbered CI run"),
    (r"(^|[\s'\"`(=:])/work/|/tmp/bash_job[s]|shared/seed[s]", "a path of a development machine"),
]
DOCS_LIMIT = 80_000  # 80 KB


def tracked(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files"], check=True, capture_output=True,
                             text=True).stdout.split("\n")
        files = [f for f in out if f]
    except (OSError, subprocess.CalledProcessError):  # not a checkout: walk the tree
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if not x.startswith((".", "build"))]
            files += [os.path.relpath(os.path.join(d, n), root) for n in names]
    return sorted(files)


def check_narration(root):
    problems = []
    compiled = [(re.compile(p, re.I), why) for p, why in NARRATION]
    for f in tracked(root):
        path = os.path.join(root, f)
        try:
            with open(path, encoding="utf-8") as fh:
                lines = fh.readlines()
        except (UnicodeDecodeError, OSError):  # binary or unreadable: no prose in it
            continue
        for n, line in enumerate(lines, 1):
            for rx, why in compiled:
                m = rx.search(line)
                if m:
                    problems.append(f"{f}:{n}: '{m.group(0)}' ({why})")
    return problems


def docs(root):
    d = os.path.join(root, "docs")
    return sorted(os.path.join(d, f) for f in os.listdir(d) if f.endswith(".md"))


def check_docs(root):
    problems = []
    # Every file under docs/ counts (figures too): the limit is on what a reader must carry.
    total = sum(os.path.getsize(os.path.join(d, f))
                for d, _, names in os.walk(os.path.join(root, "docs")) for f in names)
    if total > DOCS_LIMIT:
        problems.append(f"docs/: {total} bytes, more than {DOCS_LIMIT} (80 KB)")
    for f in docs(root):
        with open(f, encoding="utf-8") as fh:
            head = [fh.readline().rstrip("\n") for _ in range(4)]
        body = [line for line in head[1:] if line.strip()]
        if not head[0].startswith("# ") or len(body) < 2 or any(line.startswith(("#", "|", "```"))
                                                                   for line in body[:2]):
            problems.append(f"{os.path.relpath(f, root)}: must open with '# Title' and two lines "
                            "saying what the doc is for")
    return problems


def check_links(root):
    problems = []
    link = re.compile(r"\]\(([^)#\s]+)(#[^)]*)?\)")
    for f in docs(root) + [os.path.join(root, "README.md")]:
        with open(f, encoding="utf-8") as fh:
            text = fh.read()
        for target, _ in link.findall(text):
            if re.match(r"[a-z]+:", target):
                continue
            if not os.path.exists(os.path.join(os.path.dirname(f), target)):
                problems.append(f"{os.path.relpath(f, root)}: link to missing '{target}'")
    return problems


CHECKS = {"narration": check_narration, "docs": check_docs, "links": check_links}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."))
    ap.add_argument("checks", nargs="+", choices=sorted(CHECKS))
    a = ap.parse_args()
    problems = [p for c in a.checks for p in CHECKS[c](os.path.abspath(a.root))]
    for p in problems:
        print(p)
    print(f"check_docs {' '.join(a.checks)}: {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
