#!/usr/bin/env python3
"""Every relative link and image in README.md and docs/*.md resolves.

    python3 scripts/doc-links.py            # exit 1 and a line per broken link

A link's file must exist (relative to the Markdown file that holds it) and, if it has a
`#fragment` into a Markdown file, that file must have a heading with that anchor (GitHub's
rule: lower case, punctuation but `-` and `_` dropped, spaces to `-`, `-1`, `-2` for repeats).
Links inside code blocks and code spans are not links and are skipped; http(s) and mailto
links are not checked (no network).
"""
import glob
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(([^()\s]+)(?:\s+\"[^\"]*\")?\)")


def prose(text):
    """The file's lines outside fenced code blocks, with code spans blanked, numbered from 1."""
    fence = False
    for number, line in enumerate(text.split("\n"), 1):
        if line.lstrip().startswith("```"):
            fence = not fence
            continue
        if not fence:
            yield number, re.sub(r"`[^`]*`", "``", line)


def anchors(path):
    seen, out = {}, set()
    with open(path, encoding="utf-8") as f:
        fence = False
        for line in f.read().split("\n"):
            if line.lstrip().startswith("```"):
                fence = not fence
                continue
            m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
            if fence or not m:
                continue
            slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def main():
    files = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    broken, checked = [], 0
    for md in files:
        with open(md, encoding="utf-8") as f:
            text = f.read()
        for number, line in prose(text):
            for target in LINK.findall(line):
                if re.match(r"[a-z][a-z0-9+.-]*:", target):
                    continue
                checked += 1
                path, _, fragment = target.partition("#")
                dest = os.path.normpath(os.path.join(os.path.dirname(md), path)) if path else md
                where = f"{os.path.relpath(md, ROOT)}:{number}: {target}"
                if not os.path.exists(dest):
                    broken.append(f"{where}: no such file")
                elif fragment and dest.endswith(".md") and fragment not in anchors(dest):
                    broken.append(f"{where}: no heading with that anchor")
    for b in broken:
        print(b, file=sys.stderr)
    print(f"{checked} relative links in {len(files)} files, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
