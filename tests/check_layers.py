#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks the layer rule of docs/ARCHITECTURE.md: a header in include/ipend/<layer>/ includes only
headers of its own layer or of the layers below it (core < model < algorithm < integration <
control < io), every header of the library sits in a layer folder (the files directly in
include/ipend/ are ipend.hpp and one-line forwarding headers), and src/ calls no detail::
function. Prints one line per violation; exit 1 if any."""

import pathlib
import re
import sys

LAYERS = ["core", "model", "algorithm", "integration", "estimation", "control", "io"]
root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent.parent)
inc = root / "include" / "ipend"
problems = []
include_re = re.compile(r'^\s*#\s*include\s*[<"]ipend/([a-z_]+)/([a-z_/]+\.hpp)[>"]', re.M)

for header in sorted(inc.rglob("*.hpp")):
    rel = header.relative_to(inc)
    text = header.read_text(encoding="utf-8")
    if len(rel.parts) == 1:
        if rel.name == "ipend.hpp":
            continue
        body = [l for l in text.splitlines() if l.strip() and not l.startswith("//")]
        if body[0] != "#pragma once" or len(body) < 2 or not all(l.startswith("#include \"ipend/") for l in body[1:]):
            problems.append(f"include/ipend/{rel}: a header outside the layer folders must only forward")
        continue
    layer = rel.parts[0]
    if layer not in LAYERS:
        problems.append(f"include/ipend/{rel}: '{layer}' is not a layer ({', '.join(LAYERS)})")
        continue
    for m in include_re.finditer(text):
        target = m.group(1)
        if target not in LAYERS:
            problems.append(f"include/ipend/{rel}: includes ipend/{target}/{m.group(2)}, not a layer")
        elif LAYERS.index(target) > LAYERS.index(layer):
            problems.append(f"include/ipend/{rel}: includes ipend/{target}/{m.group(2)}, "
                            f"a layer above {layer}")
    for m in re.finditer(r'^\s*#\s*include\s*"ipend/([a-z_]+)\.hpp"', text, re.M):
        problems.append(f"include/ipend/{rel}: includes the deprecated path ipend/{m.group(1)}.hpp")

for source in sorted((root / "src").glob("*.[ch]pp")):
    for number, line in enumerate(source.read_text(encoding="utf-8").splitlines(), 1):
        code = line.split("//")[0]
        if re.search(r"\bdetail::", code):
            problems.append(f"src/{source.name}:{number}: calls the library's detail:: ({code.strip()})")

for p in problems:
    print(p)
print(f"{len(problems)} layer violations")
sys.exit(1 if problems else 0)
