# SPDX-License-Identifier: MIT
"""pip's build (setup.py) without compiling anything: its own build folder (never the main job's
build/), IPEND_JOBS, progress lines in a log as they come, and the example model files as
package data (README.md, "Python"; docs/PYTHON.md, "pip")."""

import importlib.util
import os

import pytest

from conftest import MODELS, SOURCE_DIR

setuptools = pytest.importorskip("setuptools")
from setuptools import Extension  # noqa: E402
from setuptools.dist import Distribution  # noqa: E402


def load_setup(monkeypatch):
    """setup.py as a module, its setup() call made a no-op."""
    monkeypatch.setattr(setuptools, "setup", lambda **kw: None)
    spec = importlib.util.spec_from_file_location("ipend_setup", os.path.join(SOURCE_DIR, "setup.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class FakeProcess:
    """cmake as Popen sees it: a few output lines, then exit code 0; the build writes the
    extension where python/CMakeLists.txt puts it."""

    def __init__(self, command, calls, **kwargs):
        calls.append(command)
        self.returncode = 0
        if "--build" in command:
            build = command[command.index("--build") + 1]
            os.makedirs(os.path.join(build, "python", "ipend"), exist_ok=True)
            open(os.path.join(build, "python", "ipend", "_ipend.cpython-test.so"), "wb").close()
            self.stdout = iter(["[1/2] Building CXX object module.cpp.o\n", "[2/2] Linking _ipend\n"])
        else:
            self.stdout = iter(["-- Configuring done\n"])

    def wait(self):
        return 0


def build_command(module, tmp_path):
    dist = Distribution({"name": "ipend", "ext_modules": [Extension("ipend._ipend", sources=[])]})
    cmd = module.CMakeBuild(dist)
    cmd.initialize_options()
    cmd.finalize_options()
    cmd.build_lib = str(tmp_path / "lib")
    return cmd


def test_pip_builds_in_a_folder_of_its_own_with_progress(tmp_path, monkeypatch, capsys):
    module = load_setup(monkeypatch)
    monkeypatch.setattr(module, "ROOT", str(tmp_path / "src"))
    monkeypatch.delenv("IPEND_BUILD_DIR", raising=False)
    monkeypatch.setenv("IPEND_JOBS", "3")
    calls = []
    monkeypatch.setattr(module.subprocess, "Popen", lambda c, **kw: FakeProcess(c, calls, **kw))
    cmd = build_command(module, tmp_path)
    cmd.build_extension(cmd.extensions[0])
    configure, build = calls
    folder = str(tmp_path / "src" / "build-pip")
    assert configure[configure.index("-B") + 1] == folder      # not <src>/build/temp.*/cmake
    assert not os.path.exists(tmp_path / "src" / "build")
    assert build[build.index("--build") + 1] == folder and build[build.index("-j") + 1] == "3"
    log = open(os.path.join(folder, "pip-build.log"), encoding="utf-8").read()
    assert "[1/2] Building CXX object module.cpp.o" in log      # the compiler's progress, logged
    assert "compiling the extension with 3 job(s)" in log and "ipend: [" in log
    assert "[2/2] Linking _ipend" in capsys.readouterr().out     # and shown with pip -v
    assert os.path.exists(cmd.get_ext_fullpath("ipend._ipend"))


def test_ipend_jobs_and_build_dir(tmp_path, monkeypatch):
    module = load_setup(monkeypatch)
    calls = []
    monkeypatch.setattr(module.subprocess, "Popen", lambda c, **kw: FakeProcess(c, calls, **kw))
    monkeypatch.setenv("IPEND_BUILD_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("IPEND_JOBS", "0")
    cmd = build_command(module, tmp_path)
    with pytest.raises(RuntimeError, match="IPEND_JOBS: expected a whole number >= 1, got '0'"):
        cmd.build_extension(cmd.extensions[0])
    monkeypatch.setenv("IPEND_JOBS", "1")
    cmd.build_extension(cmd.extensions[0])
    assert calls[0][calls[0].index("-B") + 1] == str(tmp_path / "mine")


def test_the_package_ships_the_example_models(tmp_path, monkeypatch):
    module = load_setup(monkeypatch)
    dist = Distribution({"name": "ipend", "packages": ["ipend"],
                         "package_dir": {"": os.path.join(SOURCE_DIR, "python")}})
    dist.script_name = os.path.join(SOURCE_DIR, "setup.py")
    cmd = module.BuildPyWithModels(dist)
    cmd.initialize_options()
    cmd.build_lib = str(tmp_path / "lib")
    cmd.finalize_options()
    cmd.run()
    shipped = sorted(os.listdir(tmp_path / "lib" / "ipend" / "model_files"))
    assert shipped == sorted(f for f in os.listdir(MODELS) if f.endswith(".json"))
    assert os.path.exists(tmp_path / "lib" / "ipend" / "models.py")
