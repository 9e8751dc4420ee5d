#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The repository stands on its own: every relative Markdown link in a tracked .md file resolves
inside the repository, nothing points outside it (../shared/…), and every "MODEL.md §N" cited in
the code and docs names a section docs/MODEL.md has. Prints one line per problem, exits 1 if any."""
import pathlib, re, subprocess, sys

root = pathlib.Path(sys.argv[1]).resolve()
files = subprocess.run(["git", "-C", str(root), "ls-files"], capture_output=True, text=True,
                       check=True).stdout.split()
problems = []
model = root / "docs" / "MODEL.md"
sections = set(re.findall(r"^## (\d+)\.", model.read_text(), re.M)) if model.exists() else set()
if not sections:
    problems.append("docs/MODEL.md: missing or without numbered sections")
link = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
cite = re.compile(r"MODEL\.md\)?((?:\s*(?:§|section )\d+(?:\.\d+)?,?)+)")
for name in files:
    path = root / name
    if path.suffix not in {".md", ".hpp", ".cpp", ".sh", ".txt", ".py", ".cmake", ".gp"}:
        continue
    if not path.exists():
        continue
    text = path.read_text(errors="replace")
    for lineno, line in enumerate(text.splitlines(), 1):
        if "../shared" in line and name != "tests/check_docs.py":
            problems.append(f"{name}:{lineno}: points outside the repository: {line.strip()}")
        for m in cite.finditer(line):
            for sec in re.findall(r"(\d+)(?:\.\d+)?", m.group(1)):
                if sec not in sections:
                    problems.append(f"{name}:{lineno}: cites MODEL.md §{sec}, which docs/MODEL.md lacks")
        if path.suffix == ".md":
            for target in link.findall(line):
                if re.match(r"[a-z]+:", target):
                    continue
                resolved = (path.parent / target).resolve()
                if not resolved.exists():
                    problems.append(f"{name}:{lineno}: broken link {target}")
                elif root not in resolved.parents and resolved != root:
                    problems.append(f"{name}:{lineno}: link leaves the repository: {target}")
for p in problems:
    print(p)
print(f"check_docs: {len(files)} files, {len(problems)} problems")
sys.exit(1 if problems else 0)
