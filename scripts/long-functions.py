#!/usr/bin/env python3
"""Lists the workspace's non-test functions longer than a limit (default 120 lines).

A function is counted from its `fn` line to its closing brace, found by brace depth (strings,
chars and comments stripped). Test code is left out: files under `tests/`, `benches/`,
`examples/`, `fuzz/`, and `#[cfg(test)]` modules. A function whose body is a long table literal
may be allowed by a `// long-function: <reason>` comment on the line before its `fn`.

    python3 scripts/long-functions.py            # report, exit 1 if any
    python3 scripts/long-functions.py --limit 100
    python3 scripts/long-functions.py --allow scripts/long-functions.allow   # CI: a ratchet

`--allow` names a file of `path fn` lines still to be split: those are reported but do not fail,
and a listed function that is no longer long fails until its line is removed (the list only
shrinks).
"""
import os, re, sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
SKIP_DIRS = {"target", "tests", "benches", "examples", "fuzz", ".git"}


def strip(line, state):
    """The line without strings, chars and comments; `state` carries a block comment."""
    out, i = [], 0
    while i < len(line):
        if state["block"]:
            j = line.find("*/", i)
            if j < 0:
                return "".join(out)
            state["block"] = False
            i = j + 2
            continue
        c = line[i]
        if line.startswith("//", i):
            break
        if line.startswith("/*", i):
            state["block"] = True
            i += 2
            continue
        if c == '"':
            j = i + 1
            while j < len(line) and line[j] != '"':
                j += 2 if line[j] == "\\" else 1
            i = j + 1
            out.append('""')
            continue
        if c == "'" and re.match(r"'(\\.|[^\\'])'", line[i:]):
            i += len(re.match(r"'(\\.|[^\\'])'", line[i:]).group(0))
            continue
        out.append(c)
        i += 1
    return "".join(out)


def functions(path):
    lines = open(path, encoding="utf-8").read().split("\n")
    state = {"block": False}
    depth = 0
    test_depth = None  # depth at which a #[cfg(test)] module opened
    pending_test = False
    stack = []  # (name, start line, depth at open, allowed)
    found = []
    for n, raw in enumerate(lines, 1):
        if "#[cfg(test)]" in raw:
            pending_test = True
        code = strip(raw, state)
        m = re.search(r"\bfn\s+(\w+)", code)
        if m and test_depth is None:
            allowed = n >= 2 and "long-function:" in lines[n - 2]
            stack.append([m.group(1), n, None, allowed])
        for c in code:
            if c == "{":
                if pending_test and test_depth is None:
                    test_depth = depth
                    pending_test = False
                depth += 1
                if stack and stack[-1][2] is None:
                    stack[-1][2] = depth
            elif c == "}":
                if stack and stack[-1][2] == depth:
                    name, start, _, allowed = stack.pop()
                    found.append((name, start, n - start + 1, allowed))
                depth -= 1
                if test_depth is not None and depth == test_depth:
                    test_depth = None
        if code.strip().endswith(";") and stack and stack[-1][2] is None:
            stack.pop()  # a declaration without a body (a trait's method)
        if pending_test and code.strip() and "#[" not in code and "{" not in code:
            if not code.strip().startswith("mod"):
                pending_test = False
    return found


def main():
    limit = 120
    if "--limit" in sys.argv:
        limit = int(sys.argv[sys.argv.index("--limit") + 1])
    to_split = set()
    if "--allow" in sys.argv:
        for line in open(sys.argv[sys.argv.index("--allow") + 1]):
            line = line.split("#")[0].strip()
            if line:
                to_split.add(tuple(line.split()))
    long = []
    for dirpath, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith(".")]
        for f in files:
            if f.endswith(".rs"):
                path = os.path.join(dirpath, f)
                for name, start, length, allowed in functions(path):
                    if length > limit and not allowed:
                        long.append((length, os.path.relpath(path, ROOT), start, name))
    failed = False
    for length, path, start, name in sorted(long, reverse=True):
        listed = (path, name) in to_split
        failed |= not listed
        note = " (listed, still to split)" if listed else ""
        print(f"{path}:{start}: fn {name} is {length} lines{note}")
    for path, name in sorted(to_split - {(p, n) for _, p, _, n in long}):
        print(f"{path}: fn {name} is listed but no longer over {limit} lines: remove its line")
        failed = True
    if long:
        print(f"{len(long)} non-test functions over {limit} lines", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
