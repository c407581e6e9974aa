#!/usr/bin/env python3
"""Lists the functions of the crates' library code (crates/*/src, generated modules aside) that
are longer than 80 lines, and whether a comment above them says why they are kept whole
(ARCHITECTURE.md's convention: a comment "// Over 80 lines: …" above it).

    python3 scripts/long-functions.py [--check] [LIMIT]

With --check (CI) it fails when one of them gives no reason.
"""
import glob
import re
import sys

CHECK = "--check" in sys.argv
ARGS = [a for a in sys.argv[1:] if a != "--check"]
LIMIT = int(ARGS[0]) if ARGS else 80
FN = re.compile(r"^[ \t]*(pub(\([^)]*\))?[ \t]+)?(const[ \t]+)?(async[ \t]+)?(unsafe[ \t]+)?fn[ \t]+(\w+)", re.M)


def blank(text):
    """The text with string and char literals and comments replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    keep = lambda s: re.sub(r"[^\n]", " ", s)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(keep(text[i:j])); i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 8]) and (i == 0 or not text[i - 1].isalnum()):
            m = re.match(r'r(#*)"', text[i:]); end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append(keep(text[i:j])); i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(keep(text[i:j + 1])); i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]):
            m = re.match(r"'(\\.|[^\\'])'", text[i:]); out.append(keep(m.group(0))); i += len(m.group(0))
        else:
            out.append(c); i += 1
    return "".join(out)


rows = []
for path in sorted(glob.glob("crates/*/src/**/*.rs", recursive=True)):
    if "/generated/" in path:
        continue
    raw = open(path).read()
    text = blank(raw)
    lines = raw.split("\n")
    for m in FN.finditer(text):
        start = text.count("\n", 0, m.start())
        i, depth = m.end(), 0
        while i < len(text) and text[i] not in "{;":
            i += 1
        if i >= len(text) or text[i] == ";":
            continue
        while i < len(text):
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            if depth == 0:
                break
            i += 1
        length = text.count("\n", m.start(), i) + 1
        if length <= LIMIT:
            continue
        k, reason = start - 1, False
        while k >= 0 and re.match(r"\s*(//|#\[|\)\]|[a-z_:]+,?$|reason =)", lines[k]):
            reason |= "Over 80 lines" in lines[k]
            k -= 1
        rows.append((length, path, m.group(6), start + 1, reason))
rows.sort(reverse=True)
for length, path, name, line, reason in rows:
    print(f"{length:4} {path}:{line} {name}{'' if reason else '  (no reason given)'}")
print(f"{len(rows)} functions over {LIMIT} lines; {sum(r[4] for r in rows)} say why they are kept whole")
if CHECK and not all(r[4] for r in rows):
    sys.exit("functions over the limit without a reason (split them, or say why above them)")
