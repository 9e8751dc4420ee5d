# SPDX-License-Identifier: MIT
"""Builds the extension ipend._ipend with CMake (the project's own python/CMakeLists.txt, target
ipend_python) for the interpreter running pip, and puts it into the package, with the example
model files as package data (ipend/model_files/, read by ipend.models). Metadata: pyproject.toml.

Environment (docs/PYTHON.md, "pip"):
  IPEND_JOBS        parallel compile jobs (default: the number of cores; each job needs up to
                    about 1.1 GB of memory, and one job takes about 2.5 times as long as two)
  IPEND_BUILD_DIR   the CMake build folder (default: build-pip/ in the source folder, kept, so
                    that a second install rebuilds only what changed; never the main job's build/)
  IPEND_CMAKE_ARGS  extra configure arguments

Progress: each stage is printed with the seconds since the start, and the compiler's progress
lines ([3/7] Building …) go to the build folder's pip-build.log as they come (`tail -f
build-pip/pip-build.log` in another terminal); `pip install -v` shows both as well."""

import glob
import os
import shutil
import subprocess
import sys
import time

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

ROOT = os.path.dirname(os.path.abspath(__file__))
MODELS = os.path.join(ROOT, "examples", "models")


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.path.abspath(os.environ.get("IPEND_BUILD_DIR") or os.path.join(ROOT, "build-pip"))
        os.makedirs(build, exist_ok=True)
        log_path = os.path.join(build, "pip-build.log")
        start = time.monotonic()
        jobs = os.environ.get("IPEND_JOBS", str(os.cpu_count() or 2))
        if not jobs.isdigit() or int(jobs) < 1:
            raise RuntimeError(f"IPEND_JOBS: expected a whole number >= 1, got {jobs!r}")

        with open(log_path, "w", encoding="utf-8") as log:

            def say(text):
                line = f"ipend: [{time.monotonic() - start:.0f} s] {text}"
                print(line, flush=True)
                log.write(line + "\n")
                log.flush()

            def run(command, what):
                say(what)
                p = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                for line in p.stdout:  # as it comes: the log shows the compiler's progress
                    log.write(line)
                    log.flush()
                    sys.stdout.write(line)
                    sys.stdout.flush()
                if p.wait() != 0:
                    raise RuntimeError(f"{what} failed (exit code {p.returncode}); the whole output is in {log_path}")

            configure = [
                "cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                f"-DPython3_EXECUTABLE={sys.executable}", "-DIPEND_BUILD_PYTHON=ON",
                "-DIPEND_PYTHON_REQUIRED=ON", "-DIPEND_BUILD_TESTS=OFF", "-DIPEND_BUILD_CLI=OFF",
                "-DIPEND_BUILD_EXAMPLES=OFF", "-DIPEND_BUILD_BENCHMARKS=OFF", "-DIPEND_INSTALL=OFF",
            ] + os.environ.get("IPEND_CMAKE_ARGS", "").split()
            run(configure, f"configuring in {build} (log: {log_path})")
            run(["cmake", "--build", build, "--target", "ipend_python", "-j", jobs],
                f"compiling the extension with {jobs} job(s) (IPEND_JOBS; about 5 min at 2 jobs on a 2-core VM)")
            built = glob.glob(os.path.join(build, "python", "ipend", "_ipend*"))
            if len(built) != 1:
                raise RuntimeError(f"expected one built extension in {build}/python/ipend, found {built}")
            target = self.get_ext_fullpath(ext.name)
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copyfile(built[0], target)
            say(f"built {os.path.basename(built[0])}")


class BuildPyWithModels(build_py):
    """The package's Python files and the example model files (ipend/model_files/*.json)."""

    def run(self):
        super().run()
        folder = os.path.join(self.build_lib, "ipend", "model_files")
        os.makedirs(folder, exist_ok=True)
        for f in sorted(glob.glob(os.path.join(MODELS, "*.json"))):
            shutil.copyfile(f, os.path.join(folder, os.path.basename(f)))


setup(ext_modules=[Extension("ipend._ipend", sources=[])],
      cmdclass={"build_ext": CMakeBuild, "build_py": BuildPyWithModels})
