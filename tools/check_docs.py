#!/usr/bin/env python3
"""The repository's text checks, run by .ci/run (plain python3, no torch).

  language  no tracked file tells history by numbered development rounds (the word for a
            round followed by its number, in the text or a file name) or by tracker numbers (the
            word for a tracker entry followed by its number); history is told by commit hash
            and date. `Catch::Session` and unnumbered uses of either word are fine.
  links     every relative link in README.md and docs/**/*.md resolves to a file (anchors are not
            checked), and every file under docs/results/ and docs/notebook/ is reachable by links
            from docs/README.md.

tools/check_docs.py [language|links]... (default: both). Exit 1 with one line per problem.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# the round word with a number after a space, dash, underscore or nothing; the tracker word likewise
ROUND = re.compile(r"\bsessions?[ _-]?(?:#\s*)?\d", re.IGNORECASE)
TRACKER = re.compile(r"\bissues?[ _-]?#?\s?\d", re.IGNORECASE)
BINARY = (".png", ".pt", ".bin", ".gz", ".weights", ".pdf", ".jpg")


def tracked():
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
    # tracked, and present in the work tree (a deletion not yet committed is not a file)
    return [p for p in out.stdout.decode().split("\0") if p and os.path.isfile(os.path.join(ROOT, p))]


def check_language(files):
    bad = []
    for path in files:
        if ROUND.search(path):
            bad.append(f"{path}: the file name numbers a development round")
        if path.endswith(BINARY):
            continue
        try:
            with open(os.path.join(ROOT, path), encoding="utf-8") as f:
                lines = f.read().splitlines()
        except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
            continue
        for i, line in enumerate(lines, 1):
            for rx, what in ((ROUND, "a numbered development round"), (TRACKER, "a tracker issue number")):
                m = rx.search(line)
                if m:
                    bad.append(f"{path}:{i}: {what} ({m.group(0)!r}); tell history by commit hash and date")
    return bad


LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def md_links(path):
    """The relative link targets of one Markdown file, as repository paths."""
    with open(os.path.join(ROOT, path), encoding="utf-8") as f:
        text = f.read()
    text = re.sub(r"```.*?```", "", text, flags=re.DOTALL)  # links inside code blocks are examples
    base = os.path.dirname(path)
    for target in LINK.findall(text):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue
        target = target.split("#", 1)[0]
        yield os.path.normpath(os.path.join(base, target))


def check_links(files):
    bad = []
    present = set(files)
    mds = [p for p in files if p == "README.md" or (p.startswith("docs/") and p.endswith(".md"))]
    for md in mds:
        for target in md_links(md):
            if target not in present and not os.path.isdir(os.path.join(ROOT, target)):
                bad.append(f"{md}: link to {target}, which is not a tracked file")
    # reachability from the docs index
    index = "docs/README.md"
    if index not in present:
        return bad + [f"{index} is missing"]
    seen, todo = set(), [index]
    while todo:
        md = todo.pop()
        if md in seen:
            continue
        seen.add(md)
        if md.endswith(".md") and md in present:
            todo.extend(t for t in md_links(md) if t in present)
    for p in files:
        if (p.startswith("docs/results/") or p.startswith("docs/notebook/")) and p not in seen:
            bad.append(f"{p}: not linked from docs/README.md or a page it links")
    return bad


def main(argv):
    what = argv or ["language", "links"]
    files = tracked()
    bad = []
    for w in what:
        if w == "language":
            bad += check_language(files)
        elif w == "links":
            bad += check_links(files)
        else:
            print(f"check_docs: unknown check {w!r} (language, links)", file=sys.stderr)
            return 2
    for line in bad:
        print(line)
    if bad:
        print(f"check_docs: {len(bad)} problem(s)", file=sys.stderr)
        return 1
    print(f"check_docs: {', '.join(what)}: clean ({len(files)} tracked files)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
