#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks that the output the docs show is what the built CLI prints today (and --update
rewrites it). Blocks are marked by an HTML comment on the line before them:

<!-- ipend-file: examples/models/double.json -->
    the fenced block after it equals that file of the repository.
<!-- ipend-output: eval examples/models/double.json --q 0,0.1,-0.05 -->
    the fenced block after it is the standard output of `ipend eval …`.
<!-- ipend-session -->
    a fenced block of commands `$ ipend ARGS` (also `$ build/src/ipend ARGS`; a trailing
    `# comment` is not passed), each followed by what it prints (standard output, then error).
<!-- ipend-write: states.json -->
    the fenced block after it is written to the scratch folder the commands run in (a file the
    following commands of that document read); `<!-- ipend-write: bad.json {…} -->` writes the
    text after the name without showing it.
<!-- ipend-table: simulate ARGS
     stepper | settings | more ARGS
     … -->
    the Markdown table after it has one row per line of the comment: the first two columns as
    given, then the steps, right-hand-side evaluations and largest relative energy change that
    `ipend simulate ARGS more-ARGS --report` prints (energy to 2 significant digits).

Every fenced block that shows a transcript (a `$ ipend …` line) must be marked
`<!-- ipend-session -->`: an unmarked one is an error, so no transcript can go stale.

Commands run in a scratch folder holding links to the repository's examples/, tests/ and docs/,
with LC_ALL=C and standard input from /dev/null. Without --update a difference is printed as a
unified diff and the exit code is 1.

    python3 tests/check_doc_outputs.py --cli build/src/ipend            # check
    python3 tests/check_doc_outputs.py --cli build/src/ipend --update   # rewrite the blocks
"""

import argparse
import difflib
import os
import re
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

MARKER = re.compile(r"^<!-- ipend-(file|output|session|write|table)(?::\s*(.*?))?\s*(-->)?$")
PROMPT = re.compile(r"^\$ (?:\S*/)?ipend(?: (.*))?$")
LINKED = ("examples", "tests", "docs")


class DocError(Exception):
    pass


def run(cli, args, cwd):
    """stdout, stderr, exit code of `cli args` in cwd."""
    env = dict(os.environ, LC_ALL="C")
    p = subprocess.run([cli] + args, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=600)
    return p.stdout, p.stderr, p.returncode


def fenced(lines, i, where):
    """(first content line, closing fence line) of the fenced block starting at or after line i."""
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines) or not lines[i].startswith("```"):
        raise DocError(f"{where}: expected a fenced block (```) after the marker")
    end = i + 1
    while end < len(lines) and not lines[end].startswith("```"):
        end += 1
    if end >= len(lines):
        raise DocError(f"{where}: the fenced block is not closed")
    return i + 1, end


def body(text):
    """Text as block lines (no trailing newline)."""
    return text.rstrip("\n").split("\n") if text.rstrip("\n") else []


def session(cli, block, cwd, where):
    out = []
    for line in block:
        m = PROMPT.match(line)
        if not m:
            continue
        out.append(line)
        args = shlex.split(m.group(1) or "", comments=True)
        stdout, stderr, _ = run(cli, args, cwd)
        out += body(stdout) + body(stderr)
    if not out:
        raise DocError(f"{where}: an ipend-session block without a `$ ipend …` line")
    return out


def report_value(stderr, key, where):
    m = re.search(key, stderr)
    if not m:
        raise DocError(f"{where}: `--report` printed no {key!r}: {stderr.strip()}")
    return m.group(1)


def grouped(n):
    """12345 -> '12 345' (thin grouping as the docs write it)."""
    return f"{int(n):,}".replace(",", " ")


def two_digits(x):
    """0.0000001234 -> '1.2e-7' (two significant digits, exponent without padding)."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def table(cli, spec, cwd, where):
    base, *rows = [s.strip() for s in spec.split("\n") if s.strip()]
    out = ["| stepper | settings | max \\|ΔE\\|/E₀ | steps | RHS evaluations |",
           "|---|---|---|---:|---:|"]
    for row in rows:
        stepper, settings, more = [c.strip() for c in row.split("|")]
        stdout, stderr, code = run(cli, shlex.split(base) + shlex.split(more) + ["--report"], cwd)
        if code != 0:
            raise DocError(f"{where}: ipend {base} {more} failed: {stderr.strip()}")
        steps = report_value(stderr, r"(\d+) steps", where)
        rhs = report_value(stderr, r"(\d+) evaluations", where)
        drift = float(report_value(stderr, r"\(([-+0-9.eE]+) of \|E0\|\)", where))
        out.append(f"| {stepper} | {settings} | {two_digits(drift)} | {grouped(steps)} | {grouped(rhs)} |")
    return out


def check(path, cli, update, root):
    text = path.read_text(encoding="utf-8")
    shown = path.relative_to(root) if path.is_relative_to(root) else path
    lines = text.split("\n")
    failures = 0
    with tempfile.TemporaryDirectory(prefix="ipend_doc_") as cwd:
        for name in LINKED:
            os.symlink(root / name, Path(cwd) / name)
        i = 0
        while i < len(lines):
            m = MARKER.match(lines[i])
            if not m:
                if lines[i].lstrip().startswith("```"):  # an unmarked block: no transcript in it
                    end = i + 1
                    while end < len(lines) and not lines[end].lstrip().startswith("```"):
                        end += 1
                    for k in range(i + 1, end):
                        if PROMPT.match(lines[k].strip()):
                            raise DocError(
                                f"{shown}:{k + 1}: a transcript (`$ ipend …`) without a marker: put "
                                f"<!-- ipend-session --> on the line before its block, so that "
                                f"this check keeps it what ipend prints")
                    i = end
                i += 1
                continue
            kind, arg, closed = m.group(1), m.group(2) or "", m.group(3)
            where = f"{shown}:{i + 1}"
            if not closed:  # a comment over several lines: its text up to "-->"
                i += 1
                while i < len(lines) and "-->" not in lines[i]:
                    arg += "\n" + lines[i]
                    i += 1
                if i >= len(lines):
                    raise DocError(f"{where}: the marker comment is not closed")
                arg += "\n" + lines[i].split("-->")[0]
            i += 1
            if kind == "write":
                name, _, inline = arg.partition(" ")
                if inline:
                    content = inline + "\n"
                else:
                    a, b = fenced(lines, i, where)
                    content = "\n".join(lines[a:b]) + "\n"
                    i = b + 1
                (Path(cwd) / name).write_text(content, encoding="utf-8")
                continue
            if kind == "table":
                a = i
                b = a
                while b < len(lines) and lines[b].startswith("|"):
                    b += 1
                want = table(cli, arg, cwd, where)
            else:
                a, b = fenced(lines, i, where)
                block = lines[a:b]
                if kind == "file":
                    want = body((root / arg).read_text(encoding="utf-8"))
                elif kind == "output":
                    stdout, stderr, code = run(cli, shlex.split(arg), cwd)
                    if code != 0:
                        raise DocError(f"{where}: ipend {arg} exited {code}: {stderr.strip()}")
                    want = body(stdout)
                else:
                    want = session(cli, block, cwd, where)
            have = lines[a:b]
            if have != want:
                if update:
                    lines[a:b] = want
                    b = a + len(want)
                    print(f"{where}: updated")
                else:
                    failures += 1
                    sys.stdout.writelines(difflib.unified_diff(
                        [s + "\n" for s in have], [s + "\n" for s in want],
                        f"{where} (the docs)",
                        f"{where} ({'the file' if kind == 'file' else 'ipend prints'})"))
            i = b + 1
    if update:
        new = "\n".join(lines)
        if new != text:
            path.write_text(new, encoding="utf-8")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", required=True, help="the built ipend (build/src/ipend)")
    ap.add_argument("--root", default=str(Path(__file__).resolve().parent.parent),
                    help="the repository (default: this script's)")
    ap.add_argument("--update", action="store_true", help="rewrite the blocks that differ")
    ap.add_argument("docs", nargs="*", help="Markdown files (default README.md, docs/*.md)")
    o = ap.parse_args()
    root = Path(o.root).resolve()
    cli = str(Path(o.cli).resolve())
    docs = [Path(d).resolve() for d in o.docs] or [root / "README.md"] + sorted((root / "docs").glob("*.md"))
    failures = 0
    blocks = 0
    try:
        for d in docs:
            blocks += sum(1 for line in d.read_text(encoding="utf-8").split("\n") if MARKER.match(line))
            failures += check(d, cli, o.update, root)
    except DocError as e:
        print(f"check_doc_outputs: {e}", file=sys.stderr)
        return 2
    if blocks == 0:
        print("check_doc_outputs: no marked blocks found", file=sys.stderr)
        return 2
    if failures:
        print(f"check_doc_outputs: {failures} block(s) differ from what ipend prints; rerun with "
              f"--update to rewrite them", file=sys.stderr)
        return 1
    print(f"check_doc_outputs: {blocks} marked block(s) match")
    return 0


if __name__ == "__main__":
    sys.exit(main())
