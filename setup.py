"""The build of `pip install .`: CMake builds the extension (target modloco_python) in build-pip/ with the running
interpreter, and the package it lays out there (build-pip/python/modloco) is what gets installed."""
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


def project_version():
    with open(os.path.join(HERE, "CMakeLists.txt")) as f:
        return re.search(r"project\(modloco VERSION ([0-9.]+)", f.read()).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.environ.get("MODLOCO_PIP_BUILD_DIR", os.path.join(HERE, "build-pip"))
        jobs = os.environ.get("MODLOCO_PIP_JOBS", "2")
        configure = ["cmake", "-S", HERE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                     f"-DPython3_EXECUTABLE={sys.executable}", "-DMODLOCO_PYTHON=ON", "-DMODLOCO_BUILD_TESTS=OFF",
                     "-DMODLOCO_BUILD_BENCH=OFF", "-DMODLOCO_BUILD_VIEWER=OFF"]
        if shutil.which("ninja"):
            configure += ["-G", "Ninja"]
        if shutil.which("ccache"):
            configure += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DCMAKE_C_COMPILER_LAUNCHER=ccache"]
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", build, "--target", "modloco_python", "-j", jobs], check=True)
        # the whole package folder: the extension, the Python files and the shipped presets
        target = os.path.join(self.build_lib, "modloco")
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(os.path.join(build, "python", "modloco"), target)


# setuptools' own folders go under build-pip too, not into the CMake build folder build/
os.makedirs(os.path.join(HERE, "build-pip"), exist_ok=True)
setup(version=project_version(), packages=[], ext_modules=[Extension("modloco._core", sources=[])],
      cmdclass={"build_ext": CMakeBuild}, zip_safe=False,
      options={"build": {"build_base": "build-pip/setuptools"}, "egg_info": {"egg_base": "build-pip"}})
