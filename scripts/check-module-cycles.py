#!/usr/bin/env python3
"""Fails when two modules of the crate import each other.

Usage: scripts/check-module-cycles.py [--exclude crate::api ...] [--longer] [--verbose]

The module tree is read from src/lib.rs and src/main.rs (each its own crate) through their
`mod` declarations, `#[path]` included. Every `use`, and every path in code that starts
with `crate`, `super`, `self` or a child module's name (comments and literals removed),
is a dependency of the file it is written in; a name re-exported by a `pub use` is
followed to the module that defines it.

For each module, the dependencies between its children (a dependency of a file counts for
every child on its way) are checked for pairs that import each other, the module's own
items (those its file defines) counting as one more child. A module's `pub use` of its
descendants' items (a facade) is not a dependency. `--longer` also lists the longer
cycles, which do not fail the check; `--exclude` drops a module and everything under it,
as importer and as imported.
"""

import argparse
import re
import sys
from collections import defaultdict
from pathlib import Path

IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
CHAR_LITERAL = re.compile(r"'(?:\\(?:u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^\\'\n])'")
START = re.compile(r"//|/\*|\bb?r#*\"|b?\"|'")
NOT_NEWLINE = re.compile(r"[^\n]")


def strip(text):
    """The text with comments, string and char literals blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while m := START.search(text, i):
        start, token = m.start(), m.group(0)
        out.append(text[i:start])
        if token == "//":
            end = text.find("\n", start)
            end = n if end < 0 else end
        elif token == "/*":
            depth, end = 1, start + 2
            while end < n and depth:
                if text.startswith("/*", end):
                    depth, end = depth + 1, end + 2
                elif text.startswith("*/", end):
                    depth, end = depth - 1, end + 2
                else:
                    end += 1
        elif token == "'":
            literal = CHAR_LITERAL.match(text, start)
            if not literal:  # a lifetime or a label
                out.append(token)
                i = start + 1
                continue
            end = literal.end()
        elif "r" in token:  # a raw string: ends at the quote and as many hashes
            close = '"' + "#" * token.count("#")
            end = text.find(close, m.end())
            end = n if end < 0 else end + len(close)
        else:
            end = m.end()
            while end < n and text[end] != '"':
                end += 2 if text[end] == "\\" else 1
            end += 1
        out.append(NOT_NEWLINE.sub(" ", text[start:end]))
        i = end
    out.append(text[i:])
    return "".join(out)


def split_top(s, sep=","):
    parts, depth, start = [], 0, 0
    for k, c in enumerate(s):
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == sep and depth == 0:
            parts.append(s[start:k])
            start = k + 1
    parts.append(s[start:])
    return [p.strip() for p in parts if p.strip()]


def use_paths(tree, prefix=()):
    """(path segments, bound name) of every leaf of a use tree; `*` leaves bind nothing."""
    tree = re.sub(r"\s+", " ", tree).strip().removeprefix("::").strip()
    if tree.startswith("{"):
        return [p for part in split_top(tree[1:-1]) for p in use_paths(part, prefix)]
    head, _, rest = tree.partition("::{")
    if rest:
        segments = tuple(s.strip() for s in head.split("::"))
        return [p for part in split_top(rest[:-1]) for p in use_paths(part, prefix + segments)]
    alias = None
    if " as " in tree:
        tree, alias = (s.strip() for s in tree.split(" as "))
    segments = prefix + tuple(s.strip() for s in tree.split("::"))
    if segments[-1] == "self":
        segments = segments[:-1]
    if segments[-1] == "*":
        return [(segments[:-1], None)]
    return [(segments, alias or segments[-1])]


class Crate:
    def __init__(self, root_file, name):
        self.files = {}  # module path (tuple) -> file
        self.inline = set()  # inline module paths
        self.reexports = defaultdict(dict)  # module -> name -> target path
        self.uses = []  # (file module, absolute path, line, whether a `pub use`)
        self.load(root_file, (name,), root_file.parent)

    def load(self, file, module, child_dir):
        self.files[module] = file
        raw = file.read_text()
        text = strip(raw)
        # Inline modules: the module in scope at each offset.
        scopes = [(0, len(text), module)]
        for m in re.finditer(r"\bmod\s+(" + IDENT + r")\s*([;{])", text):
            # `#[path]` holds a string, blanked in `text`: read it from `raw`.
            path_attr = re.search(r'#\[path\s*=\s*"([^"]*)"\]\s*$', raw[: m.start()])
            if m.group(2) == ";":
                parent = self.scope_at(scopes, m.start())
                if parent != module:
                    continue  # `mod x;` inside an inline module: not used here
                name = m.group(1)
                if path_attr:
                    child = child_dir / path_attr.group(1)
                    sub_dir = child.parent / child.stem
                else:
                    child = child_dir / (name + ".rs")
                    if not child.exists():
                        child = child_dir / name / "mod.rs"
                    sub_dir = child_dir / name
                if child.exists():
                    self.load(child, module + (name,), sub_dir)
            else:
                depth, j = 1, m.end()
                while j < len(text) and depth:
                    depth += {"{": 1, "}": -1}.get(text[j], 0)
                    j += 1
                inner = self.scope_at(scopes, m.start()) + (m.group(1),)
                self.inline.add(inner)
                scopes.append((m.end(), j, inner))
        used = []
        for m in re.finditer(r"\b(pub(?:\s*\([^)]*\))?\s+)?use\s+([^;]*);", text):
            scope = self.scope_at(scopes, m.start())
            line = text.count("\n", 0, m.start()) + 1
            for segments, alias in use_paths(m.group(2)):
                absolute = self.absolute(scope, segments)
                if absolute is None:
                    continue
                if m.group(1) and alias:
                    self.reexports[scope][alias] = absolute
                self.uses.append((module, absolute, line, bool(m.group(1))))
            used.append((m.start(), m.end()))
        code = list(text)
        for start, end in used:
            code[start:end] = " " * (end - start)
        code = "".join(code)
        # Paths from `crate`, `super` or `self`, or from a child module's name.
        pattern = r"(?<![A-Za-z0-9_:$.])\$?" + IDENT + r"(?:\s*::\s*" + IDENT + r")+"
        for m in re.finditer(pattern, code):
            segments = tuple(s.strip() for s in m.group(0).removeprefix("$").split("::"))
            absolute = self.absolute(self.scope_at(scopes, m.start()), segments)
            if absolute is not None:
                line = code.count("\n", 0, m.start()) + 1
                self.uses.append((module, absolute, line, False))

    @staticmethod
    def scope_at(scopes, offset):
        best = scopes[0]
        for scope in scopes:
            if scope[0] <= offset < scope[1] and len(scope[2]) > len(best[2]):
                best = scope
        return best[2]

    def absolute(self, scope, segments):
        root = scope[:1]
        first = segments[0]
        if first in ("crate", "$crate"):
            base, rest = root, segments[1:]
        elif first in ("self", "super"):
            base, rest = scope, segments
            while rest and rest[0] in ("self", "super"):
                if rest[0] == "super":
                    base = base[:-1]
                rest = rest[1:]
        elif scope + (first,) in self.files or scope + (first,) in self.inline:
            base, rest = scope, segments  # a child module, named relative to its parent
        else:
            return None  # another crate (or a name in scope)
        return base + tuple(rest)

    def file_of(self, module):
        while module not in self.files:
            module = module[:-1]
        return module

    def resolve(self, path, seen=()):
        """The file module that defines what `path` names."""
        k = len(path)
        while path[:k] not in self.files and path[:k] not in self.inline and k > 1:
            k -= 1
        module, rest = path[:k], path[k:]
        if rest and rest[0] in self.reexports.get(module, {}) and path not in seen:
            return self.resolve(self.reexports[module][rest[0]] + rest[1:], seen + (path,))
        return self.file_of(module)


def cycles(graph):
    """Strongly connected components with more than one node (Tarjan)."""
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
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exclude", action="append", default=[], help="e.g. crate::api")
    parser.add_argument("--verbose", action="store_true", help="print every dependency")
    parser.add_argument(
        "--longer", action="store_true", help="also list longer cycles (not a failure)"
    )
    args = parser.parse_args()
    src = Path(__file__).resolve().parent.parent / "src"
    excluded = [tuple(e.split("::")) for e in args.exclude]
    found = 0
    for root_file, name in [(src / "lib.rs", "crate"), (src / "main.rs", "crate")]:
        crate = Crate(root_file, name)
        # parent module -> child -> child -> [(file, line)]
        edges = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
        for importer, path, line, reexport in crate.uses:
            target = crate.resolve(path)
            if any(m[: len(e)] == e for e in excluded for m in (importer, target)):
                continue
            common = 0
            while common < min(len(importer), len(target)) and importer[common] == target[common]:
                common += 1
            if importer == target or (reexport and common == len(importer)):
                continue  # itself, or a module re-exporting a descendant's item
            parent = importer[:common]
            # A module's own items (those its file defines) stand beside its children.
            own = parent + (f"<{parent[-1]}>",)
            a = importer[: common + 1] if common < len(importer) else own
            b = target[: common + 1] if common < len(target) else own
            where = f"{crate.files[importer].relative_to(src.parent)}:{line}"
            edges[parent][a][b].append((where, "::".join(path)))
            if args.verbose:
                print(f"{'::'.join(importer)} -> {'::'.join(target)}  ({where})")
        for parent in sorted(edges):
            graph = edges[parent]
            for a in sorted(graph):
                for b in sorted(graph[a]):
                    if not (a < b and a in graph.get(b, {})):
                        continue
                    found += 1
                    print(f"{'::'.join(parent)} ({root_file.name}): {a[-1]} <-> {b[-1]}")
                    for x, y in [(a, b), (b, a)]:
                        for where, path in graph[x][y][:3]:
                            print(f"  {x[-1]} -> {y[-1]}: {where} uses {path}")
            if args.longer:
                for component in cycles({a: set(bs) for a, bs in graph.items()}):
                    if len(component) > 2:
                        names = ", ".join(c[-1] for c in component)
                        print(f"longer cycle in {'::'.join(parent)}: {names}")
    if found:
        print(f"{found} pair(s) of modules import each other")
        return 1
    print("no module imports another that imports it back")
    return 0


if __name__ == "__main__":
    sys.exit(main())
