# SPDX-License-Identifier: MIT
"""Builds the extension ipend._ipend with CMake (the project's own python/CMakeLists.txt, target
ipend_python) for the interpreter running pip, and puts it into the package. Metadata:
pyproject.toml. Environment: IPEND_CMAKE_ARGS (extra configure arguments), IPEND_JOBS."""

import glob
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.path.abspath(os.path.join(self.build_temp, "cmake"))
        configure = [
            "cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
            f"-DPython3_EXECUTABLE={sys.executable}", "-DIPEND_BUILD_PYTHON=ON",
            "-DIPEND_PYTHON_REQUIRED=ON", "-DIPEND_BUILD_TESTS=OFF", "-DIPEND_BUILD_CLI=OFF",
            "-DIPEND_BUILD_EXAMPLES=OFF", "-DIPEND_INSTALL=OFF",
        ] + os.environ.get("IPEND_CMAKE_ARGS", "").split()
        subprocess.run(configure, check=True)
        jobs = os.environ.get("IPEND_JOBS", str(os.cpu_count() or 2))
        subprocess.run(["cmake", "--build", build, "--target", "ipend_python", "-j", jobs], check=True)
        built = glob.glob(os.path.join(build, "python", "ipend", "_ipend*"))
        if len(built) != 1:
            raise RuntimeError(f"expected one built extension in {build}/python/ipend, found {built}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)


setup(ext_modules=[Extension("ipend._ipend", sources=[])], cmdclass={"build_ext": CMakeBuild})
