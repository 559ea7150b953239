#!/usr/bin/env python3
"""Finds import cycles between the modules of the workspace's crates.

A module depends on another when its file names a path into it (`crate::a::b`, `super::x`,
`self::x`, or `child::x` for a child module, in a `use` or inline); a module's own `mod`
declarations are not dependencies, but a parent that uses (or re-exports) a child's items
depends on it, so a child that uses its parent's items closes a cycle, and so do two sibling
files that use each other's items (`#[cfg(test)]` modules left out: test code may reach up).
Paths inside an inline module (`mod tests { use super::*; }`)
are read from that module, so a file's tests naming the file are no dependency. Comments,
strings and char literals are removed by one scan before paths are read. Cycles between crates
the compiler refuses; this checks the modules inside each crate. Exit 1 when a cycle exists,
with each cycle's files and the items each takes from the next.

    python3 scripts/module-cycles.py            # every crate
"""
import os, re, sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
CRATES = ["files", "plant", "controller", "simulation", "runtime", "supervisor"]


def modules(src):
    """module path (tuple) -> file"""
    out = {}
    for dirpath, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, f), src)[:-3].split(os.sep)
            if rel[-1] in ("lib", "main"):
                rel = rel[:-1]
            elif rel[-1] == "mod":
                rel = rel[:-1]
            out[tuple(rel)] = os.path.join(dirpath, f)
    return out


def strip(text):
    """The text without comments, and with every string and char literal emptied: one pass, so a
    `//` inside a string, a `"` inside a char, an escaped line end or a raw string cannot hide code
    from the scan (a regex per kind did: a string ending in `\\` at a line end swallowed the code
    up to the next quote). Line ends are kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    out.append("\n" if text[i] == "\n" else "")
                    i += 1
        elif (m := RAW.match(text, i)) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = text.find('"' + m.group(1), m.end())
            end = n if end < 0 else end + 1 + len(m.group(1))
            out.append('""' + "\n" * text.count("\n", i, end))
            i = end
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'" and (m := CHAR.match(text, i)):
            out.append("' '")
            i = m.end()
        else:
            out.append(c)
            i += 1
    return "".join(out)


RAW = re.compile(r'[bc]?r(#*)"')
CHAR = re.compile(r"'(\\(x[0-9a-fA-F]{2}|u\{[0-9a-fA-F_]*\}|.)|[^\\'\n])'")


def scopes(text, here):
    """The text of a file split by its inline modules (`mod tests { .. }`): (text, module path)
    for the file's own code and for each inline module's, so that `super::` inside
    `mod tests` of a.rs names a, not a's parent."""
    out, rest, pos = [], [], 0
    for m in re.finditer(r"\bmod\s+(\w+)\s*\{", text):
        if m.start() < pos:
            continue
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += text[j] == "{"
            depth -= text[j] == "}"
            j += 1
        rest.append(text[pos : m.start()])
        # A test module may reach into its file's parents (a command's parse test builds the
        # whole command line): test code is not part of the modules' import structure.
        if not re.search(r"#\[cfg\(test\)\]\s*$", text[pos : m.start()]):
            out += scopes(text[m.end() : j - 1], here + (m.group(1),))
        pos = j
    rest.append(text[pos:])
    return [("".join(rest), here)] + out


def expand_use(text):
    """`use a::{b, c::{d}}` -> ['a::b', 'a::c::d'] for every use statement, plus inline paths."""
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        paths += flatten(m.group(1).replace("\n", " "))
    paths += re.findall(r"(?<![\w:])((?:crate|super|self)(?:::\w+)+)", text)
    paths += re.findall(r"(?<![\w:])([a-z_][a-z0-9_]*(?:::\w+)+)", text)
    return paths


def flatten(tree, prefix=""):
    tree = tree.strip()
    if "{" not in tree:
        return [p.strip().split(" as ")[0] for p in (prefix + tree).split(",") if p.strip()]
    head, rest = tree.split("{", 1)
    body = rest[: rest.rfind("}")]
    parts, depth, cur = [], 0, ""
    for ch in body:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    parts.append(cur)
    out = []
    for p in parts:
        if p.strip():
            out += flatten(p, prefix + head.strip())
    return out


def reexports(text):
    """Names a module re-exports: name -> the path it comes from (`pub use a::b::{C, D}`)."""
    out = {}
    for m in re.finditer(r"\bpub\s+use\s+([^;]+);", text):
        for p in flatten(m.group(1).replace("\n", " ")):
            out[p.split("::")[-1]] = p
    return out


def resolve(path, here, mods, exports=None, depth=0):
    parts = path.split("::")
    if parts[0] == "crate":
        base, rest = (), parts[1:]
    elif parts[0] == "super":
        base = here
        rest = parts
        while rest and rest[0] == "super":
            base = base[:-1]
            rest = rest[1:]
    elif parts[0] == "self":
        base, rest = here, parts[1:]
    elif here + (parts[0],) in mods:
        base, rest = here, parts
    else:
        return None
    best, used = None, 0
    for n in range(len(rest) + 1):
        cand = base + tuple(rest[:n])
        if cand in mods:
            best, used = cand, n
    # `crate::X` where the module only re-exports X: the dependency is on X's own module.
    if exports and best is not None and used < len(rest) and depth < 8:
        src = exports.get(best, {}).get(rest[used])
        if src is not None:
            again = resolve(src, best, mods, exports, depth + 1)
            if again is not None:
                return again
    return best


def item(path, target):
    """What a path takes from its target module: the name after the module's own
    (`crate::tire::MagicFormula::new` -> MagicFormula), the module's name for the module itself."""
    parts = path.split("::")
    if target and target[-1] in parts:
        k = len(parts) - 1 - parts[::-1].index(target[-1])
        return parts[k + 1] if k + 1 < len(parts) and parts[k + 1] not in ("self", "*") else target[-1]
    return parts[-1]


def cycles(graph):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    return out


bad = False
for crate in CRATES:
    src = os.path.join(ROOT, crate, "src")
    mods = modules(src)
    texts = {m: strip(open(f).read()) for m, f in mods.items()}
    exports = {m: reexports(t) for m, t in texts.items()}
    graph, why = {}, {}
    for m, f in mods.items():
        deps = set()
        for text, here in scopes(texts[m], m):
            # A module's re-exports are not uses of its own.
            text = re.sub(r"\bpub\s+use\s+[^;]+;", "", text)
            for p in expand_use(text):
                t = resolve(p, here, mods, exports)
                if t is not None and t != m:
                    deps.add(t)
                    why.setdefault((m, t), set()).add(item(p, t))
        graph[m] = deps
    found = cycles(graph)
    name = lambda m: "::".join(m) or "(root)"
    if found:
        bad = True
        for comp in found:
            print(f"{crate}: cycle among " + ", ".join(sorted(name(m) for m in comp)))
            for a in sorted(comp):
                for b in sorted(graph[a] & set(comp)):
                    took = why[(a, b)] - {b[-1]} or why[(a, b)]
                    names = ", ".join(sorted(took))
                    print(f"    {mods[a][len(ROOT) + 1:]} -> {name(b)} ({names})")
    else:
        print(f"{crate}: {len(mods)} modules, no cycle")
sys.exit(1 if bad else 0)
