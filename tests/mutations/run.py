#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The mutation check (not part of the test command): each plant of plants.txt, one at a time, in
a scratch copy of the working tree; builds only what the plant's check needs and runs that check.
A plant is *caught* when its check fails, *missed* when it passes; a plant whose text is not found
exactly once, that does not compile, or whose check fails unplanted is reported as such.

Usage: python3 tests/mutations/run.py [--work DIR] [--only ID ...] [--list]
The plants file, its format and how to add a plant: tests/mutations/README.md.
"""

import argparse
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
KINDS = ("doctest", "cli", "pytest", "ctest")


def parse_plants(path):
    """Blocks of 'key: value' lines separated by blank lines; '#' starts a comment line."""
    plants, block = [], {}
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for number, line in enumerate(lines + [""], 1):
        if line.startswith("#"):
            continue
        if not line.strip():
            if block:
                for key in ("id", "file", "old", "new", "check"):
                    if key not in block:
                        sys.exit(f"{path}:{number}: plant {block.get('id', '?')}: no '{key}:' line")
                kind = block["check"].split()[0]
                if kind not in KINDS:
                    sys.exit(f"{path}:{number}: plant {block['id']}: check kind '{kind}' is not one of {KINDS}")
                plants.append(block)
                block = {}
            continue
        key, sep, value = line.partition(": ")
        if not sep or key not in ("id", "file", "old", "new", "check", "why"):
            sys.exit(f"{path}:{number}: expected 'id|file|old|new|check|why: value', got {line!r}")
        block[key] = value
    ids = [p["id"] for p in plants]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        sys.exit(f"{path}: plant ids used twice: {sorted(dup)}")
    return plants


def run(cmd, cwd=None, env=None, timeout=1800):
    """(exit code, the output's last lines); a timeout counts as a failure (code 124)."""
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True, errors="replace", timeout=timeout)
        return p.returncode, p.stdout[-3000:]
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        return 124, out[-3000:] + "\n(timed out)"


class Scratch:
    """The copy of the tree (work/src), its CMake build for the CLI and the Python module
    (work/build) and the standalone doctest executables (work/bin)."""

    def __init__(self, work):
        self.work = os.path.abspath(work)
        self.src = os.path.join(self.work, "src")
        self.build = os.path.join(self.work, "build")
        self.bin = os.path.join(self.work, "bin")

    def prepare(self):
        files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                               cwd=ROOT, stdout=subprocess.PIPE, check=True).stdout.decode().split("\0")
        if os.path.isdir(self.src):
            shutil.rmtree(self.src)
        for rel in filter(None, files):
            if not os.path.isfile(os.path.join(ROOT, rel)):
                continue  # deleted in the working tree
            dst = os.path.join(self.src, rel)
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copy(os.path.join(ROOT, rel), dst)  # new times: the scratch build sees them
        os.makedirs(self.bin, exist_ok=True)
        code, out = run(["cmake", "-G", "Ninja", "-S", self.src, "-B", self.build,
                         "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG",
                         "-DIPEND_BUILD_EXAMPLES=OFF"])
        if code:
            sys.exit("configure failed:\n" + out)
        code, out = run(["g++", "-std=c++17", "-O1", "-c", os.path.join(self.src, "tests", "main.cpp"),
                         "-o", os.path.join(self.bin, "main.o")])
        if code:
            sys.exit("tests/main.cpp does not compile:\n" + out)

    def build_targets(self, targets):
        return run(["cmake", "--build", self.build, "-j", str(os.cpu_count() or 2), "--target", *targets])

    def python(self):
        """The interpreter CMake chose for the Python package (the one with numpy and pytest)."""
        with open(os.path.join(self.build, "CMakeCache.txt"), encoding="utf-8") as f:
            for line in f:
                if line.startswith("Python3_EXECUTABLE:"):
                    return line.split("=", 1)[1].strip()
        return sys.executable

    def doctest(self, files, cli):
        """Builds the test files (and tests/main.cpp) as one executable against the scratch tree and
        runs it: (code, output). Without `cli` the files' CLI cases are left out (IPEND_CLI
        undefined: they skip), so the CLI binary is rebuilt only for the checks that name it."""
        exe = os.path.join(self.bin, "t_" + "_".join(os.path.splitext(f)[0] for f in files))
        cmd = ["g++", "-std=c++17", "-O1", "-w", "-I" + os.path.join(self.src, "include"),
               "-isystem", "/usr/include/eigen3",
               "-include", "Eigen/Dense", "-include", "unsupported/Eigen/AutoDiff",
               "-include", "doctest/doctest.h", "-include", "nlohmann/json.hpp",
               "-include", os.path.join(self.src, "tests", "support.hpp"),
               f'-DIPEND_SOURCE_DIR="{self.src}"', os.path.join(self.bin, "main.o")]
        if cli:
            cmd.append(f'-DIPEND_CLI="{os.path.join(self.build, "src", "ipend")}"')
        cmd += [os.path.join(self.src, "tests", f) for f in files]
        if os.path.exists("/usr/include/mujoco/mujoco.h"):  # test_mjcf.cpp's peer
            cmd += ["-DIPEND_HAVE_MUJOCO=1", "-lmujoco"]
        cmd += ["-o", exe, "-lpthread"]
        code, out = run(cmd)
        if code:
            return "build", out
        code, out = run([exe], cwd=self.bin)
        # Without the CLI its cases end as skipped (exit 77): the rest decides.
        if code == 77 and not cli and "[doctest] Status: SUCCESS!" in out:
            code = 0
        return code, out

    def pytest(self, files):
        env = dict(os.environ, PYTHONPATH=os.path.join(self.build, "python"), IPEND_SOURCE_DIR=self.src,
                   IPEND_PY_REFERENCE=os.path.join(self.build, "python", "ipend_py_reference"))
        return run([self.python(), "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                    *[os.path.join(self.src, "tests", "python", f) for f in files]],
                   cwd=os.path.join(self.src, "tests", "python"), env=env)

    def check(self, kind, args):
        """The plant's check: (result, output) with result 'pass', 'fail', 'skip' or 'build'."""
        if kind in ("cli", "ctest"):
            code, out = self.build_targets(["ipend"])
            if code:
                return "build", out
        if kind == "pytest":
            code, out = self.build_targets(["ipend_python", "ipend_py_reference"])
            if code:
                return "build", out
            code, out = self.pytest(args)
        elif kind == "ctest":
            if not os.path.exists(os.path.join(self.build, "tests")):
                return "build", "no tests folder in the scratch build"
            code, out = run(["ctest", "--test-dir", self.build, "-R", args[0], "--output-on-failure"])
            if "No tests were found" in out:
                return "build", out
        else:
            code, out = self.doctest(args, kind == "cli")
            if code == "build":
                return "build", out
        if code == 77:
            return "skip", out
        return ("pass" if code == 0 else "fail"), out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default=os.path.join(ROOT, "build-mutations"))
    ap.add_argument("--plants", default=os.path.join(HERE, "plants.txt"))
    ap.add_argument("--only", nargs="*", default=None, help="plant ids to run")
    ap.add_argument("--list", action="store_true", help="list the plants and exit")
    a = ap.parse_args()
    plants = parse_plants(a.plants)
    if a.only:
        unknown = set(a.only) - {p["id"] for p in plants}
        if unknown:
            sys.exit(f"--only: no plant {sorted(unknown)}")
        plants = [p for p in plants if p["id"] in a.only]
    if a.list:
        for p in plants:
            print(f"{p['id']:32} {p['file']}  [{p['check']}]")
        return 0
    s = Scratch(a.work)
    start = time.time()
    s.prepare()
    baseline = {}  # check -> result without a plant
    results = []
    for n, p in enumerate(plants, 1):
        kind, *args = p["check"].split()
        path = os.path.join(s.src, p["file"])
        with open(path, encoding="utf-8") as f:
            original = f.read()
        count = original.count(p["old"])
        t0 = time.time()
        if count != 1:
            result, out = f"bad plant (old text found {count} times)", ""
        else:
            if p["check"] not in baseline:
                baseline[p["check"]] = s.check(kind, args)
            base, base_out = baseline[p["check"]]
            if base != "pass":
                result, out = f"check does not pass unplanted ({base})", base_out
            else:
                try:
                    with open(path, "w", encoding="utf-8") as f:
                        f.write(original.replace(p["old"], p["new"]))
                    verdict, out = s.check(kind, args)
                finally:
                    with open(path, "w", encoding="utf-8") as f:
                        f.write(original)
                result = {"fail": "caught", "pass": "MISSED", "skip": "MISSED (check skipped)",
                          "build": "does not compile"}[verdict]
        results.append((p, result))
        print(f"[{n}/{len(plants)}] {p['id']}: {result} ({time.time() - t0:.0f} s)", flush=True)
        if result.startswith("MISSED") or result.startswith("check") or result == "does not compile":
            print("    " + out.strip().replace("\n", "\n    ")[-1500:], flush=True)
    caught = sum(r == "caught" for _, r in results)
    valid = sum(r in ("caught",) or r.startswith("MISSED") for _, r in results)
    print(f"\n{caught} of {valid} plants caught ({len(results) - valid} invalid), "
          f"{time.time() - start:.0f} s")
    for p, r in results:
        if r != "caught":
            print(f"  {p['id']}: {r}")
    return 0 if caught == valid == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
