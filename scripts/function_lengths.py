#!/usr/bin/env python3
"""Lists the longest function bodies in C++ sources formatted by clang-format.

A definition is a line at column 0 (or indented inside a class) that opens a brace and is
not a namespace, class, struct, enum or initialiser; its length is the count of lines up to
the matching closing brace at the same indentation. Usage:
  scripts/function_lengths.py [--over N] DIR...   (default: print the 20 longest)
"""
import re
import sys
from pathlib import Path

SKIP = re.compile(r"^\s*(namespace|class|struct|enum|union|extern)\b|=\s*\{$|^\s*(if|for|while|switch|do|else)\b")


def functions(path):
    lines = path.read_text(errors="replace").splitlines()
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        indent = len(line) - len(line.lstrip())
        text = line.strip()
        starts = (indent <= 2 and text and (text[0].isalpha() or text[0] in "~_")
                  and not SKIP.search(line) and not text.startswith(("public:", "private:", "protected:")))
        if not starts:
            i += 1
            continue
        # The signature runs to the first line ending in "{" (a definition) or ";" (not one).
        j = i
        while j < len(lines) and j < i + 10 and not lines[j].rstrip().endswith(("{", ";", "}")):
            j += 1
        if j >= len(lines) or not lines[j].rstrip().endswith("{") or "(" not in " ".join(lines[i:j + 1]) \
                or SKIP.search(lines[j]):
            i += 1
            continue
        close = " " * indent + "}"
        k = j + 1
        while k < len(lines) and not (lines[k].startswith(close) and lines[k][len(close):].strip() in ("", ";")):
            k += 1
        name = " ".join(l.strip() for l in lines[i:j + 1])[:110]
        out.append((k - i + 1, f"{path}:{i + 1}", name))
        i = k + 1
    return out


def main(argv):
    over = None
    dirs = []
    k = 0
    while k < len(argv):
        if argv[k] == "--over":
            over = int(argv[k + 1])
            k += 2
        else:
            dirs.append(argv[k])
            k += 1
    if not dirs:
        print("usage: function_lengths.py [--over N] DIR...", file=sys.stderr)
        return 2
    found = []
    for d in dirs:
        for p in sorted(Path(d).rglob("*.cpp")) + sorted(Path(d).rglob("*.hpp")):
            found += functions(p)
    found.sort(reverse=True)
    shown = [f for f in found if over is None or f[0] > over] if over is not None else found[:20]
    for n, where, name in shown:
        print(f"{n:5d}  {where}  {name}")
    return 1 if over is not None and shown else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
